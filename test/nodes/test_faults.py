"""The command path under faults, against real smoother_node processes (issue: clock jumps,
stalls, remote reconfiguration, competing publishers, diagnostic and log floods).

Each test reproduces one finding of the adversarial run and checks the fix.
"""

import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool, Float64

from test.nodes.test_smoother_node import RELIABLE, Harness

SLEW = 1.1 * 0.5 / 100  # the output's largest change per tick at max_acceleration 0.5


def statuses(h, suffix=': engine'):
    for arr in reversed(h.diag):
        for s in arr.status:
            if s.name.endswith(suffix):
                return s
    return None


def level_of(h):
    s = statuses(h)
    return None if s is None else s.level[0]


def value(h, key):
    s = statuses(h)
    return None if s is None else {kv.key: kv.value for kv in s.values}.get(key)


class SimClock:
    """A /clock the test drives; ticks advance it by one period."""

    def __init__(self, ros, start_s=100.0):
        self.pub = ros.node.create_publisher(Clock, '/clock', 10)
        self.ns = int(start_s * 1e9)
        self.ros = ros

    def publish(self):
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(self.ns, 1_000_000_000)
        self.pub.publish(c)

    def run(self, seconds, cmd=None, vx=0.0, step_ns=10_000_000, wall=0.01):
        for _ in range(int(seconds / (step_ns / 1e9))):
            self.ns += step_ns
            self.publish()
            if cmd is not None:
                m = Twist()
                m.linear.x = float(vx)
                cmd.publish(m)
            self.ros.spin_for(wall)


def sim_harness(ros, procs, extra=()):
    proc = procs.start('smoother_node', '-p', 'use_sim_time:=true', '-p', 'cable_length_m:=1.0',
                       '-p', 'length_timeout_s:=0.0', *extra, name='smoother')
    out, diag = [], []
    ros.node.create_subscription(Twist, 'cmd_vel_smoothed', out.append, RELIABLE)
    ros.node.create_subscription(DiagnosticArray, '/diagnostics', diag.append, RELIABLE)
    cmd = ros.node.create_publisher(Twist, 'cmd_vel', 10)
    clock = SimClock(ros)
    ros.wait_matched(cmd)
    ros.spin_until(lambda: (clock.run(0.05) or True) and len(out) > 0, 15.0, 'sim-time ticks')
    return proc, out, diag, cmd, clock


@pytest.mark.ros
def test_a_backwards_clock_times_out_into_a_shaped_stop(ros, procs):
    """use_sim_time, moving at 0.8 m/s, /clock jumps back 10 s: the zero commands that follow
    are accepted (not stale), the output stops shaped, a clock jump is counted and WARN."""
    _, out, diag, cmd, clock = sim_harness(ros, procs)
    clock.run(6.0, cmd, 0.8, wall=0.005)  # sim time at twice the wall's: the node ticks on it
    assert out[-1].linear.x == pytest.approx(0.8, abs=1e-3)
    n = len(out)
    clock.ns -= 10_000_000_000
    clock.run(8.0, cmd, 0.0, wall=0.005)
    x = np.array([m.linear.x for m in out[n - 1:]])
    assert x[-1] == 0.0
    assert np.abs(np.diff(x)).max() <= 10 * SLEW
    h = type('H', (), {'diag': diag})()
    ros.spin_until(lambda: value(h, 'clock_jumps') == '1', 5.0, 'clock_jumps in diagnostics')
    assert value(h, 'refused_stamps') == '0'


@pytest.mark.ros
def test_use_sim_time_cannot_be_switched_on_at_run_time(ros, procs):
    """Switching use_sim_time on at run time (no /clock) is refused with the reason; the node
    keeps ticking on its clock."""
    h = Harness(ros, procs, {})
    client = AsyncParameterClient(ros.node, 'smoother')
    ros.spin_until(client.services_are_ready, 10.0, 'parameter services')
    fut = client.set_parameters([Parameter('use_sim_time', value=True)])
    ros.spin_until(fut.done, 10.0, 'set_parameters')
    result = fut.result().results[0]
    assert not result.successful
    assert 'use_sim_time' in result.reason
    n = len(h.out)
    ros.spin_for(0.5)
    assert len(h.out) > n + 20


@pytest.mark.ros
def test_resuming_after_a_stall_restarts_from_zero(ros, procs):
    """SIGSTOP for 3 s while moving, then SIGCONT: the output restarts at zero and ramps within
    the limits (the drive had stopped on its own timeout); the stall is reported, WARN.

    Stamped, so that what the node sent before it stopped is told apart by its stamp: a reliable
    repair of such a sample waits for the stopped writer and can arrive after the resume."""
    h = Harness(ros, procs, {'max_acceleration': [0.5] * 6, 'use_stamped': True}, stamped=True)
    h.send(0.6, 3.0)
    assert h.x(h.out[-1]) > 0.3
    h.proc.send_signal(signal.SIGSTOP)
    stopped = ros.node.get_clock().now().nanoseconds
    time.sleep(3.0)  # a wall-clock gap is what is under test
    h.proc.send_signal(signal.SIGCONT)
    h.send(0.6, 1.0)
    x = np.array([h.x(m) for m in h.out
                  if m.header.stamp.sec * 10**9 + m.header.stamp.nanosec > stopped])
    assert len(x) > 50
    assert x[0] <= 2 * SLEW
    assert np.abs(np.diff(x)).max() <= 10 * SLEW
    ros.spin_until(lambda: h.engine_value('stalls') == '1', 5.0, 'the stall in diagnostics')
    assert level_of(h) == 1


@pytest.mark.ros
def test_a_fast_length_stream_does_not_flood_diagnostics(ros, procs):
    """A 1 kHz stream of changing cable lengths: /diagnostics stays near 1 Hz plus rate-limited
    changes (at most 6 a second), and the node keeps its tick rate."""
    h = Harness(ros, procs, {'length_timeout_s': 2.0, 'max_length_m': 30.0})
    h.send(0.3, 0.5)
    n = len(h.diag)
    start = time.monotonic()
    k = 0
    while time.monotonic() < start + 3.0:
        h.length.publish(Float64(data=1.0 + 0.001 * (k % 50)))
        k += 1
        if k % 10 == 0:
            ros.executor.spin_once(timeout_sec=0.0)
    ros.spin_for(0.5)
    rate = (len(h.diag) - n) / (time.monotonic() - start)
    assert k > 1500
    assert 0.5 <= rate <= 6.0  # received, and not flooded (the old node sent about 80 a second)


@pytest.mark.ros
def test_changes_that_weaken_the_command_path_are_logged_and_warned(ros, procs):
    """mode=bypass, shaper=none and raised limits are logged at WARN naming the parameter and
    both values; diagnostics stay WARN while shaping is off."""
    h = Harness(ros, procs, {'max_acceleration': [0.5] * 6})
    client = AsyncParameterClient(ros.node, 'smoother')
    ros.spin_until(client.services_are_ready, 10.0, 'parameter services')

    def set_params(*params):
        fut = client.set_parameters(list(params))
        ros.spin_until(fut.done, 10.0, 'set_parameters')
        assert all(r.successful for r in fut.result().results)

    set_params(Parameter('mode', value='bypass'))
    ros.spin_until(lambda: level_of(h) == 1 and 'bypass' in statuses(h).message, 5.0,
                   'WARN for bypass')
    set_params(Parameter('mode', value='shaping'), Parameter('shaper', value='none'))
    h.send(0.2, 0.5)
    ros.spin_until(lambda: level_of(h) == 1 and 'shaper none' in statuses(h).message, 5.0,
                   'WARN for shaper none')
    # one at a time, acceleration first: 100 m/s at 0.5 m/s^2 would take 200 s to stop (refused)
    set_params(Parameter('max_acceleration', value=[50.0] * 6),
               Parameter('max_velocity', value=[100.0] * 6))
    ros.spin_for(0.3)
    log = procs.log('smoother')
    assert "mode: 'shaping' -> 'bypass'" in log
    assert "shaper: 'two-piece' -> 'none'" in log
    assert 'max_velocity: (1.0, 1.0, 1.0, 1.0, 1.0, 1.0) -> (100.0' in log
    assert 'max_acceleration' in log
    assert log.count('[WARN]') >= 4


@pytest.mark.ros
def test_a_locked_limit_refuses_remote_changes(ros, procs):
    """locked_parameters (a site lock): a remote change of a locked limit is refused, and so is
    one of a parameter that overrides a locked one per axis or takes axes out of it (a live
    review: with shaper and mode locked, axis_shapers "linear.x=none,linear.y=none" and axes []
    were accepted at speed and turned shaping off)."""
    h = Harness(ros, procs, {'locked_parameters': ['max_velocity', 'mode', 'shaper']})
    client = AsyncParameterClient(ros.node, 'smoother')
    ros.spin_until(client.services_are_ready, 10.0, 'parameter services')
    for name, value, words in (('max_velocity', [5.0] * 6, 'locked (locked_parameters)'),
                               ('axis_shapers', 'linear.x=none,linear.y=none', 'with shaper'),
                               ('axes', [''], 'with mode')):
        fut = client.set_parameters([Parameter(name, value=value)])
        ros.spin_until(fut.done, 10.0, 'set_parameters')
        result = fut.result().results[0]
        assert not result.successful, name
        assert words in result.reason, result.reason
    fut = client.set_parameters([Parameter('damping_ratio', value=0.02)])  # not locked
    ros.spin_until(fut.done, 10.0, 'set_parameters')
    assert fut.result().results[0].successful
    assert h.proc.poll() is None


@pytest.mark.ros
def test_a_second_publisher_on_the_output_is_an_error(ros, procs):
    """Another node publishing on cmd_vel_smoothed: ERROR in diagnostics and the log."""
    h = Harness(ros, procs, {})
    rogue = ros.node.create_publisher(Twist, 'cmd_vel_smoothed', 10)

    def flagged():
        rogue.publish(Twist())
        s = statuses(h)
        return s is not None and s.level[0] == 2 and 'other publisher' in s.message
    ros.spin_until(flagged, 10.0, 'ERROR for a second publisher')
    assert '/tester' in statuses(h).message
    assert 'another publisher on /cmd_vel_smoothed' in procs.log('smoother')


@pytest.mark.ros
def test_an_overloaded_tick_is_warned(ros, procs):
    """Ticks arriving three periods at a time (late ticks far above 1 %): WARN 'overloaded'."""
    _, _out, diag, cmd, clock = sim_harness(ros, procs)
    clock.run(7.0, cmd, 0.3, step_ns=30_000_000, wall=0.03)
    h = type('H', (), {'diag': diag})()
    ros.spin_until(lambda: (clock.run(0.3, cmd, 0.3, step_ns=30_000_000, wall=0.03) or True)
                   and statuses(h) is not None and 'overloaded' in statuses(h).message,
                   10.0, 'WARN overloaded')
    assert statuses(h).level[0] == 1


@pytest.mark.ros
def test_an_estop_storm_is_logged_once_per_change(ros, procs):
    """40 e-stop messages, from a latched and a best-effort publisher: one ERROR line for the
    engage, one line for the release."""
    h = Harness(ros, procs, {})
    storm = ros.node.create_publisher(Bool, 'estop', QoSProfile(
        depth=10, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE))
    ros.wait_matched(storm)
    for _ in range(20):
        h.estop.publish(Bool(data=True))
        storm.publish(Bool(data=True))
        ros.spin_for(0.01)
    ros.spin_for(0.3)
    h.estop.publish(Bool(data=False))
    ros.spin_for(0.3)
    log = procs.log('smoother')
    assert log.count('e-stop: output zeroed and latched') == 1
    assert log.count('e-stop released') == 1


@pytest.mark.ros
def test_a_restart_is_published_in_diagnostics(ros, procs):
    """A (re)started node says so: WARN 'restarted' while the drive may hold the old command."""
    h = Harness(ros, procs, {})
    ros.spin_until(lambda: statuses(h) is not None, 5.0, 'diagnostics')
    assert statuses(h).level[0] == 1
    assert 'restarted' in statuses(h).message
