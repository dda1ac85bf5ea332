"""Shared test settings: hypothesis profiles and loopback-only ROS environment."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile('dev', max_examples=50, deadline=None)
settings.register_profile('ci', max_examples=200, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get('HYPOTHESIS_PROFILE', 'dev'))

# Every test run keeps DDS on loopback, whatever started pytest.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
