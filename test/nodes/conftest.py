"""Real ROS 2 for node tests: one ROS_DOMAIN_ID per test, loopback only, processes from the
console scripts, and a private rclpy Context in the test process.  Nothing is mocked."""

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[2]
@pytest.fixture
def ros_env(domain, tmp_path):
    """Environment for child processes: loopback discovery, own domain, logs in tmp."""
    env = dict(os.environ)
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain),
               ROS_LOG_DIR=str(tmp_path / 'ros_log'), RCUTILS_COLORIZED_OUTPUT='0',
               FASTRTPS_DEFAULT_PROFILES_FILE=str(ROOT / 'config' / 'fastdds_loopback.xml'))
    return env


class Processes:
    """Start console scripts; on teardown SIGINT them, then kill anything left."""

    def __init__(self, env, tmp_path):
        self.env = env
        self.tmp = tmp_path
        self.procs = []

    def start(self, exe, *ros_args, name=None):
        log = (self.tmp / f'{name or exe}.log').open('w')
        cmd = [str(BIN / exe), '--ros-args', *ros_args]
        p = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT)
        self.procs.append(p)
        return p

    def log(self, name):
        return (self.tmp / f'{name}.log').read_text()

    def start_error(self, exe, *ros_args):
        """Start ``exe`` with bad ``ros_args``: it must exit 2 with no traceback; its log."""
        p = self.start(exe, *ros_args, name='bad')
        assert p.wait(timeout=20) == 2
        text = self.log('bad')
        assert 'Traceback' not in text
        return text

    def dump_logs(self, lines=80):
        """Print the tail of every process's log (shown with a failed test's report)."""
        for f in sorted(self.tmp.glob('*.log')):
            tail = f.read_text(errors='replace').splitlines()[-lines:]
            print(f'----- {f.name} (last {len(tail)} lines) -----', *tail, sep='\n')

    def stop_all(self):
        """SIGINT; a node still running after 0.5 s gets the second SIGINT, which cuts a shaped
        stop short (the shaped stop and the final zero on a signal have their own tests); kill
        what is left after 10 s."""
        for grace in (0.5, 10.0):
            for p in self.procs:
                if p.poll() is None:
                    p.send_signal(signal.SIGINT)
            for p in self.procs:
                with contextlib.suppress(subprocess.TimeoutExpired):
                    p.wait(timeout=grace)
        for p in self.procs:
            if p.poll() is None:
                p.kill()
                p.wait()


CALL_FAILED = pytest.StashKey[bool]()


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item, call):
    report = yield
    if report.when == 'call':
        item.stash[CALL_FAILED] = report.failed
    return report


@pytest.fixture
def procs(ros_env, tmp_path, request):
    """Node processes for this test; their logs are printed when the test fails."""
    ps = Processes(ros_env, tmp_path)
    yield ps
    ps.stop_all()
    if request.node.stash.get(CALL_FAILED, False):
        ps.dump_logs()


class Ros:
    """A test node in a private context on the test's domain, and helpers that spin it."""

    def __init__(self, domain):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node('tester', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0.0:
            self.executor.spin_once(timeout_sec=min(0.01, left))

    def spin_until(self, predicate, timeout, what='condition'):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return
            self.executor.spin_once(timeout_sec=0.02)
        if not predicate():
            raise AssertionError(f'timed out after {timeout} s waiting for {what}')

    def wait_matched(self, entity, timeout=10.0):
        """Wait for discovery with a timeout (never a fixed sleep)."""
        count = (entity.get_subscription_count if hasattr(entity, 'get_subscription_count')
                 else entity.get_publisher_count)
        self.spin_until(lambda: count() > 0, timeout, f'a match on {entity.topic_name}')

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def ros(domain):
    """The test's own rclpy context and node."""
    r = Ros(domain)
    yield r
    r.close()
