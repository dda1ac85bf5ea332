"""Shared test settings: hypothesis profiles and loopback-only ROS environment."""

import itertools
import os
import signal

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile('dev', max_examples=50, deadline=None)
settings.register_profile('ci', max_examples=200, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])  # reproducible CI;
# 'dev' (the default) draws new examples every run, so exploration goes on outside CI
settings.load_profile(os.environ.get('HYPOTHESIS_PROFILE', 'dev'))

# Every test run keeps DDS on loopback, whatever started pytest.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

# A run started in the background of a script (`make test &`) inherits SIGINT ignored, and every
# command a test starts would inherit that too, so the Ctrl-C tests could not interrupt them.  A
# handled signal is reset to the default at exec: the commands get Python's KeyboardInterrupt.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


_counter = itertools.count()


def _worker_index():
    worker = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
    return int(worker[2:]) if worker.startswith('gw') else 0


@pytest.fixture
def domain():
    """A ROS_DOMAIN_ID of this test's own: 10-49 for worker 0, 50-89 for worker 1, ..."""
    return 10 + 40 * _worker_index() + next(_counter) % 40
