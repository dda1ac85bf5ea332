"""ROS-native behaviour in real processes: lifecycle transitions, diagnostic names, e-stop QoS."""

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class Lifecycle:
    """get_state / change_state clients for one node."""

    def __init__(self, ros, node):
        self.ros = ros
        self.get = ros.node.create_client(GetState, f'/{node}/get_state')
        self.change = ros.node.create_client(ChangeState, f'/{node}/change_state')
        ros.spin_until(lambda: self.get.service_is_ready() and self.change.service_is_ready(),
                       15.0, f'the lifecycle services of {node}')

    def state(self):
        fut = self.get.call_async(GetState.Request())
        self.ros.spin_until(fut.done, 10.0, 'get_state')
        return fut.result().current_state.label

    def transition(self, tid):
        req = ChangeState.Request()
        req.transition.id = tid
        fut = self.change.call_async(req)
        self.ros.spin_until(fut.done, 30.0, 'change_state')
        return fut.result().success


@pytest.mark.ros
def test_smoother_lifecycle_configure_activate_deactivate_cleanup_shutdown(ros, procs):
    """autostart false: unconfigured and silent; configure -> inactive, still silent; activate
    -> it shapes; deactivate -> a shaped stop within the limits, then silence; cleanup ->
    unconfigured; an invalid transition is refused without harm; shutdown ends the process."""
    proc = procs.start('smoother_node', '-p', 'autostart:=false', '-p', 'cable_length_m:=1.0',
                       '-p', 'max_acceleration:=[0.5,0.5,0.5,0.5,0.5,0.5]', name='smoother')
    out = []
    ros.node.create_subscription(Twist, 'cmd_vel_smoothed', out.append, RELIABLE)
    cmd = ros.node.create_publisher(Twist, 'cmd_vel', 10)
    lc = Lifecycle(ros, 'smoother')
    assert lc.state() == 'unconfigured'
    assert lc.transition(Transition.TRANSITION_CONFIGURE)
    assert lc.state() == 'inactive'
    ros.wait_matched(cmd)
    ros.spin_for(0.5)
    assert out == []
    assert lc.transition(Transition.TRANSITION_ACTIVATE)
    assert lc.state() == 'active'
    move = Twist()
    move.linear.x = 0.5
    for _ in range(150):
        cmd.publish(move)
        ros.spin_for(0.02)
    assert out[-1].linear.x > 0.1
    n = len(out)
    assert lc.transition(Transition.TRANSITION_DEACTIVATE)
    for _ in range(350):  # the operator keeps pushing: deactivated, it is not acted on
        cmd.publish(move)
        ros.spin_for(0.02)
    x = np.array([m.linear.x for m in out[n - 1:]])
    assert x[-1] == 0.0
    assert np.abs(np.diff(x)).max() <= 10 * 1.1 * 0.5 / 100
    drained = len(out)
    ros.spin_for(0.5)
    assert len(out) == drained  # then nothing
    assert not lc.transition(Transition.TRANSITION_DEACTIVATE)  # invalid now: refused
    assert proc.poll() is None
    assert lc.transition(Transition.TRANSITION_CLEANUP)
    assert lc.state() == 'unconfigured'
    assert lc.transition(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
    assert proc.wait(timeout=10) == 0


@pytest.mark.ros
def test_a_reactivation_soon_after_the_stop_drained_ramps_from_zero(ros, procs):
    """A live review: re-activated 0.3-0.7 s after its deactivate's stop had drained, with the
    operator pushing meanwhile, the node caught the silence up as late ticks, and its first
    command stepped by the acceleration limit x the silence (0.30 m/s on a limits-only axis
    after 0.71 s, a false 'overloaded' after it).  It starts its clock again: a ramp."""
    import time

    procs.start('smoother_node', '-p', 'cable_length_m:=1.0', '-p', 'drive_timeout_s:=3.0',
                '-p', 'max_acceleration:=[0.5,0.5,0.5,0.5,0.5,0.5]', name='smoother')
    out, arrived = [], []
    ros.node.create_subscription(
        Twist, 'cmd_vel_smoothed', lambda m: (out.append(m), arrived.append(time.monotonic())),
        RELIABLE)
    cmd = ros.node.create_publisher(Twist, 'cmd_vel', 10)
    lc = Lifecycle(ros, 'smoother')
    ros.spin_until(lambda: lc.state() == 'active', 15.0, 'active')
    ros.wait_matched(cmd)
    move = Twist()
    move.linear.x = move.linear.z = 0.5  # the hoist passes through, the limits only

    def push(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            cmd.publish(move)
            ros.spin_for(0.02)
    push(1.5)
    assert out[-1].linear.z > 0.4
    assert lc.transition(Transition.TRANSITION_DEACTIVATE)
    ros.spin_until(lambda: arrived and time.monotonic() - arrived[-1] > 0.1 and out[-1].linear.x
                   == 0.0, 20.0, 'the shaped stop to drain')
    drained = len(out)
    push(0.5)  # deactivated: not acted on, and nothing published
    assert len(out) == drained
    assert lc.transition(Transition.TRANSITION_ACTIVATE)
    push(0.5)
    z = np.array([0.0] + [m.linear.z for m in out[drained:]])
    assert z[-1] > 0.1
    assert np.abs(np.diff(z)).max() <= 3 * 1.1 * 0.5 / 100  # a late tick or two (0.3 before)


@pytest.mark.ros
def test_plant_node_is_a_lifecycle_node(ros, procs):
    """plant_node autostarts to active and answers get_state."""
    procs.start('plant_node', name='plant')
    assert Lifecycle(ros, 'plant').state() == 'active'


@pytest.mark.ros
def test_two_smoothers_in_two_namespaces_have_their_own_status_names(ros, procs):
    """Status names carry the fully qualified node name and the hardware_id parameter; a tick
    rate status reports expected against measured rate."""
    for ns, hw in (('a', 'crane-a'), ('b', 'crane-b')):
        procs.start('smoother_node', '-r', f'__ns:=/{ns}', '-p', f'hardware_id:={hw}',
                    name=f'smoother_{ns}')
    diag = []
    ros.node.create_subscription(DiagnosticArray, '/diagnostics', diag.append, RELIABLE)

    def names():
        return {s.name: s for arr in diag for s in arr.status}
    ros.spin_until(lambda: {'/a/smoother: engine', '/b/smoother: engine',
                            '/a/smoother: tick rate'} <= set(names()), 15.0, 'both statuses')
    got = names()
    assert got['/a/smoother: engine'].hardware_id == 'crane-a'
    assert got['/b/smoother: engine'].hardware_id == 'crane-b'
    rate = {kv.key: kv.value for kv in got['/a/smoother: tick rate'].values}
    assert float(rate['Target frequency (Hz)']) == 100.0
    values = {kv.value for kv in got['/a/smoother: engine'].values}
    assert 'True' not in values
    assert 'False' not in values
    assert 'false' in values


@pytest.mark.ros
def test_a_default_qos_estop_publisher_raises_no_qos_warning(ros, procs):
    """An e-stop publisher with default QoS (as ros2 topic pub uses) is heard, and the node logs
    no incompatible-QoS warning."""
    proc = procs.start('smoother_node', name='smoother')
    out = []
    ros.node.create_subscription(Twist, 'cmd_vel_smoothed', out.append, RELIABLE)
    estop = ros.node.create_publisher(Bool, 'estop', 10)
    ros.wait_matched(estop)
    ros.spin_until(lambda: len(out) > 5, 10.0, 'output')
    ros.spin_for(1.0)  # time for the adaptive subscription to follow the new publisher

    def latched():
        estop.publish(Bool(data=True))
        return 'e-stop: output zeroed' in procs.log('smoother')
    ros.spin_until(latched, 10.0, 'the e-stop to be heard')
    assert proc.poll() is None
    assert 'incompatible' not in procs.log('smoother').lower()


@pytest.mark.ros
def test_lifecycle_cycles_keep_one_tick_timer_end_in_zero_and_keep_the_estop_latch(ros, procs):
    """Review findings, one process: re-activated while its shaped stop drains, the node ticks
    at its rate (two timers ran at twice it); cleaned up while draining, the drive's last
    command is zero (it kept 0.8 m/s); cleanup -> configure -> activate keeps a latched e-stop
    whose volatile publisher does not repeat itself (the new driver had forgotten it)."""
    procs.start('smoother_node', '-p', 'autostart:=false', '-p', 'cable_length_m:=1.0',
                '-p', 'max_acceleration:=[0.5,0.5,0.5,0.5,0.5,0.5]', name='smoother')
    out, arrivals = [], []
    ros.node.create_subscription(
        Twist, 'cmd_vel_smoothed',
        lambda m: (out.append(m.linear.x), arrivals.append(ros.node.get_clock().now()
                                                           .nanoseconds)), RELIABLE)
    cmd = ros.node.create_publisher(Twist, 'cmd_vel', 10)
    estop = ros.node.create_publisher(Bool, 'estop', 10)
    lc = Lifecycle(ros, 'smoother')
    move = Twist()
    move.linear.x = 0.5

    def push(seconds):
        for _ in range(round(seconds / 0.02)):
            cmd.publish(move)
            ros.spin_for(0.02)

    assert lc.transition(Transition.TRANSITION_CONFIGURE)
    ros.wait_matched(cmd)
    assert lc.transition(Transition.TRANSITION_ACTIVATE)
    push(1.5)
    assert lc.transition(Transition.TRANSITION_DEACTIVATE)
    ros.spin_for(0.3)  # still draining
    assert lc.transition(Transition.TRANSITION_ACTIVATE)
    push(0.5)
    start = len(arrivals)
    push(2.0)
    span = (arrivals[-1] - arrivals[start]) / 1e9
    assert (len(arrivals) - start - 1) / span < 130.0  # 100 Hz, not 200
    assert out[-1] > 0.1
    assert lc.transition(Transition.TRANSITION_DEACTIVATE)
    assert lc.transition(Transition.TRANSITION_CLEANUP)  # while the shaped stop drains
    ros.spin_for(0.5)
    assert out[-1] == 0.0
    assert 'the final zero is a step' in procs.log('smoother')

    assert lc.transition(Transition.TRANSITION_CONFIGURE)
    assert lc.transition(Transition.TRANSITION_ACTIVATE)
    ros.wait_matched(estop)
    push(2.0)
    assert out[-1] > 0.1

    def latched():
        estop.publish(Bool(data=True))
        ros.spin_for(0.05)
        return out[-1] == 0.0 and 'e-stop: output zeroed' in procs.log('smoother')
    ros.spin_until(latched, 10.0, 'the e-stop to latch')
    assert lc.transition(Transition.TRANSITION_DEACTIVATE)
    ros.spin_for(0.3)
    assert lc.transition(Transition.TRANSITION_CLEANUP)
    assert lc.transition(Transition.TRANSITION_CONFIGURE)
    assert lc.transition(Transition.TRANSITION_ACTIVATE)
    n = len(out)
    push(1.5)  # the e-stop publisher says nothing more: the latch must hold
    assert len(out) > n + 50
    assert max(out[n:]) == 0.0


@pytest.mark.ros
def test_spin_sends_the_final_zero_when_a_callback_raises(domain):
    """Review finding: ``on_exit`` (the smoother's final zero) ran only after a clean loop, so an
    exception escaping a callback ended the node with the drive holding its last command."""
    import os
    import signal

    import rclpy
    from rclpy.node import Node

    from vib_smoother_ros.nodes.common import spin

    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = Node('spin_probe', context=ctx)

    def fail():
        raise RuntimeError('a callback failed')

    node.create_timer(0.01, fail)
    exits = []
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with pytest.raises(RuntimeError, match='a callback failed'):
            spin(node, on_exit=lambda hurried: exits.append(('final zero', hurried())))
    finally:  # spin takes the signals, as a node's main does
        for s, handler in handlers.items():
            signal.signal(s, handler)
    assert exits == [('final zero', False)]
    assert not ctx.ok()


@pytest.mark.ros
def test_a_shutdown_while_moving_stops_shaped_then_exits(ros, procs):
    """Live review: a lifecycle shutdown from active at 0.5 m/s stepped the output to zero at
    once.  It runs the shaped stop first, as a signal does: every change within the slew bound
    (a few ticks' worth for late ticks), the last command zero, then the process ends."""
    proc = procs.start('smoother_node', '-p', 'cable_length_m:=1.0',
                       '-p', 'max_acceleration:=[0.5,0.5,0.5,0.5,0.5,0.5]', name='smoother')
    out = []
    ros.node.create_subscription(Twist, 'cmd_vel_smoothed', lambda m: out.append(m.linear.x),
                                 RELIABLE)
    cmd = ros.node.create_publisher(Twist, 'cmd_vel', 10)
    lc = Lifecycle(ros, 'smoother')
    ros.wait_matched(cmd)
    move = Twist()
    move.linear.x = 0.5
    for _ in range(150):
        cmd.publish(move)
        ros.spin_for(0.02)
    assert out[-1] > 0.3
    start = len(out)
    assert lc.transition(Transition.TRANSITION_ACTIVE_SHUTDOWN)
    ros.spin_until(lambda: proc.poll() is not None, 30.0, 'the process to end')
    ros.spin_for(0.2)
    stop = np.array(out[start - 1:])
    assert stop.size > 100  # a stop of seconds, not one zero
    assert stop[-1] == 0.0
    assert np.abs(np.diff(stop)).max() <= 5 * 1.1 * 0.5 / 100
    assert proc.returncode == 0


@pytest.mark.ros
def test_a_node_configured_in_bypass_says_so(ros, procs):
    """Review finding: configured with mode bypass, the node logged 'configured: shaping
    [linear.x, linear.y] with two-piece' while it passed the commands through unshaped.  It
    warns that it is in bypass."""
    proc = procs.start('smoother_node', '-p', 'mode:=bypass', name='smoother')
    ros.spin_until(lambda: 'configured' in procs.log('smoother'), 20.0, 'the configure line')
    line = next(x for x in procs.log('smoother').splitlines() if 'configured' in x)
    assert 'WARN' in line
    assert 'configured in bypass: no shaping' in line
    assert proc.poll() is None
