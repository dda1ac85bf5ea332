"""plant_node alone and smoother_node + plant_node together, as processes over real DDS."""

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


@pytest.mark.ros
def test_plant_node_publishes_state_length_pose_and_clock(ros, procs):
    """joint_states with named joints, cable_length, payload pose and /clock; hoist works."""
    procs.start('plant_node', '-p', 'model:=bridge_crane', '-p', 'cable_length_m:=4.0',
                '-p', 'publish_clock:=true', name='plant')
    js, lengths, poses, clock = [], [], [], []
    n = ros.node
    n.create_subscription(JointState, 'joint_states', js.append, RELIABLE)
    n.create_subscription(Float64, 'cable_length', lengths.append, qos_profile_sensor_data)
    n.create_subscription(PoseStamped, 'payload_pose', poses.append, RELIABLE)
    n.create_subscription(Clock, '/clock', clock.append, RELIABLE)
    cmd = n.create_publisher(Twist, 'cmd_vel_smoothed', 10)
    ros.wait_matched(cmd)
    ros.spin_until(lambda: js and lengths and poses and clock, 10.0, 'plant outputs')
    names = list(js[-1].name)
    for joint in ('trolley', 'bridge', 'swing_x', 'swing_y', 'cable'):
        assert joint in names
    assert len(js[-1].velocity) == len(names)  # rates in velocity, not in position
    assert lengths[-1].data == pytest.approx(4.0)
    assert poses[-1].pose.position.z == pytest.approx(-4.0, abs=1e-6)
    up = Twist()
    up.linear.z = 0.5  # hoist up at 0.5 m/s for 2 s
    for _ in range(100):
        cmd.publish(up)
        ros.spin_for(0.02)
    assert lengths[-1].data < 3.5
    t = [c.clock.sec + 1e-9 * c.clock.nanosec for c in clock]
    assert np.all(np.diff(t) > 0)


def stamp_s(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def trolley_speed(msg):
    return msg.velocity[list(msg.name).index('trolley')]


def playout_plant(ros, procs, *params):
    """plant_node on stamped commands with a 0.3 s playout (and ``params``): its joint_states
    and a command publisher, matched."""
    procs.start('plant_node', '-p', 'use_stamped:=true', '-p', 'playout_delay_s:=0.3', *params,
                name='plant')
    js = []
    ros.node.create_subscription(JointState, 'joint_states', js.append, RELIABLE)
    cmd = ros.node.create_publisher(TwistStamped, 'cmd_vel_smoothed', 10)
    ros.wait_matched(cmd)
    return js, cmd


@pytest.mark.ros
@pytest.mark.parametrize(('skew_s', 'acts_after_s', 'late'), [
    (0.0, 0.3, False),  # stamped as sent: acts 0.3 s after its stamp
    (-0.2, 0.1, False),  # stamped 0.2 s before it was sent: 0.3 s after its stamp still
    (5.0, 0.6, False),  # a clock 5 s ahead: twice the delay after arrival, not 5.3 s
    (-5.0, 0.0, True),  # a clock 5 s behind: past its playout time, on arrival, counted late
])
def test_a_stamped_command_acts_at_its_stamp_plus_the_playout_delay(ros, procs, skew_s,
                                                                      acts_after_s, late):
    """playout_delay_s 0.3: one TwistStamped moves the trolley no earlier than it should act,
    and soon after (the plant's joint_states are stamped at the end of each step)."""
    js, cmd = playout_plant(ros, procs)
    diags = []
    n = ros.node
    n.create_subscription(DiagnosticArray, '/diagnostics', diags.append, RELIABLE)
    ros.spin_until(lambda: js, 10.0, 'plant outputs')

    def moving():
        return [m for m in js if trolley_speed(m) != 0.0]

    m = TwistStamped()
    m.twist.linear.x = 0.5
    sent = n.get_clock().now().nanoseconds
    m.header.stamp = Time(nanoseconds=sent + round(skew_s * 1e9)).to_msg()
    cmd.publish(m)
    ros.spin_until(moving, 3.0, 'the trolley to move')
    started = stamp_s(moving()[0]) - sent * 1e-9
    assert acts_after_s <= started < acts_after_s + 0.2

    def after_it():  # the values of a diagnostics status published after the command came
        return [d for d in ({v.key: v.value for v in s.values} for a in diags for s in a.status)
                if d.get('commands') == '1']

    ros.spin_until(after_it, 3.0, 'diagnostics counting the command')
    assert after_it()[0]['late_commands'] == str(int(late))


def residual_swing(js, t_from):
    sw = [m.position[list(m.name).index('swing_x')] for m in js
          if m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec >= t_from]
    return float(np.max(np.abs(sw)))


@pytest.mark.ros
@pytest.mark.serial  # live timing: under the parallel suite's load the trolleys ended apart
def test_smoother_and_plant_remove_the_swing_of_a_full_speed_move(ros, procs):
    """Full-speed start and stop: through the smoother < 5 % of the residual swing without it.

    Two smoother + plant pairs run side by side in namespaces /shaped and /raw (bypass), fed the
    same operator commands.  Serial: under the parallel suite on 2026-12-21 the trolleys ended
    0.16 m and 0.22 m apart (6 % and 10 %) in two of three fresh-clone runs, 0.3-0.4 s at full
    speed; most likely a plant starved for longer than MAX_STEP_PERIODS, which then integrates
    less than the wall time (plant_node).
    """
    common = ['-p', 'cable_length_m:=1.0', '-p', 'max_acceleration:=[5.0,5.0,5.0,5.0,5.0,5.0]',
              '-p', 'command_timeout_s:=1.0']
    for ns, mode in (('shaped', 'shaping'), ('raw', 'bypass')):
        procs.start('plant_node', '-r', f'__ns:=/{ns}', '-p', 'cable_length_m:=1.0',
                    name=f'plant_{ns}')
        procs.start('smoother_node', '-r', f'__ns:=/{ns}', '-p', f'mode:={mode}', *common,
                    name=f'smoother_{ns}')
    n = ros.node
    js = {'shaped': [], 'raw': []}
    pubs = {}
    for ns in js:
        n.create_subscription(JointState, f'/{ns}/joint_states', js[ns].append, RELIABLE)
        pubs[ns] = n.create_publisher(Twist, f'/{ns}/cmd_vel', 10)
    for p in pubs.values():
        ros.wait_matched(p)
    ros.spin_until(lambda: all(js.values()), 10.0, 'both plants running')
    move = Twist()
    move.linear.x = 0.5
    for k in range(int(11.0 * 50)):  # 4 s at full speed, then 7 s of zero commands
        m = move if k < 200 else Twist()
        for p in pubs.values():
            p.publish(m)
        ros.spin_for(0.02)
        if k == 200 + 5 * 50:  # the shaped stop (4 s) has finished by then
            now = ros.node.get_clock().now().nanoseconds * 1e-9
    raw, shaped = residual_swing(js['raw'], now), residual_swing(js['shaped'], now)
    assert raw > 0.02  # the unshaped stop leaves a real swing (rad)
    assert shaped < 0.05 * raw
    # smoothing moves the load as far as the operator commanded: both trolleys end together
    # (within 5 %: wall timers on a loaded 2-core machine skip a few ticks, stretching the move)
    ends = [m[-1].position[list(m[-1].name).index('trolley')] for m in (js['shaped'], js['raw'])]
    assert ends[0] == pytest.approx(ends[1], rel=0.05)
    assert ends[0] > 1.5


@pytest.mark.ros
def test_the_command_timeout_runs_from_when_the_last_command_acts(ros, procs):
    """command_timeout_s 0.2 with a 0.3 s playout: one command drives the trolley for 0.2 s
    (near 0.5 m/s through the 0.05 s drive lag) before the timeout stops it; timed from the
    arrival, the timeout would have passed before the command acted."""
    js, cmd = playout_plant(ros, procs, '-p', 'command_timeout_s:=0.2')
    ros.spin_until(lambda: js, 10.0, 'plant outputs')
    m = TwistStamped()
    m.twist.linear.x = 0.5
    m.header.stamp = ros.node.get_clock().now().to_msg()
    cmd.publish(m)
    ros.spin_for(1.5)
    speeds = [trolley_speed(m) for m in js]
    assert 0.4 < max(speeds) <= 0.5
    assert speeds[-1] == pytest.approx(0.0, abs=1e-3)  # and then it stopped


@pytest.mark.ros
def test_a_playout_without_stamps_exits_2_with_one_line(procs):
    """playout_delay_s needs use_stamped: a Twist has no stamp to play it at."""
    assert 'playout_delay_s needs use_stamped' in procs.start_error('plant_node', '-p',
                                                                  'playout_delay_s:=0.1')


@pytest.mark.ros
def test_a_clock_that_goes_back_plays_a_waiting_command_at_once(ros, procs):
    """use_sim_time: /clock jumps back 10 s while a command waits out its 0.3 s playout; it acts
    at once, not 10.3 s of the new time later."""
    js, cmd = playout_plant(ros, procs, '-p', 'use_sim_time:=true')
    clock = ros.node.create_publisher(Clock, '/clock', 10)
    ros.wait_matched(clock)
    sim = [100 * 10**9]

    def advance(seconds, until=None):
        for _ in range(round(seconds * 100)):
            sim[0] += 10**7
            clock.publish(Clock(clock=Time(nanoseconds=sim[0]).to_msg()))
            ros.spin_for(0.01)
            if until is not None and until():
                return

    def moving():
        return [m for m in js if trolley_speed(m) != 0.0]

    advance(10.0, until=lambda: len(js) > 20)
    assert len(js) > 20
    m = TwistStamped()
    m.twist.linear.x = 0.5
    m.header.stamp = Time(nanoseconds=sim[0]).to_msg()
    cmd.publish(m)
    advance(0.1)
    assert not moving()  # it waits for its stamp + 0.3 s
    sim[0] -= 10 * 10**9
    advance(1.0, until=moving)
    assert moving()


@pytest.mark.ros
def test_plant_parameters_are_read_only(ros, procs):
    """Review findings: cable_length_m was accepted at run time (successful) and ignored, the
    plant simulating 5 m on; it is refused as read-only, like rate_hz.  use_sim_time (which froze
    the plant without a /clock) and undeclared names are refused too."""
    procs.start('plant_node', '-p', 'model:=bridge_crane', name='plant')
    client = AsyncParameterClient(ros.node, 'plant')
    ros.spin_until(lambda: client.services_are_ready(), 10.0, 'parameter services')
    fut = client.set_parameters([Parameter('cable_length_m', value=3.0)])
    ros.spin_until(fut.done, 10.0, 'set_parameters')
    result = fut.result().results[0]
    assert not result.successful
    assert 'read-only' in result.reason
    fut = client.get_parameters(['cable_length_m'])
    ros.spin_until(fut.done, 10.0, 'get_parameters')
    assert fut.result().values[0].double_value == 5.0
    for p in (Parameter('use_sim_time', value=True), Parameter('foo', value='bar')):
        fut = client.set_parameters([p])  # the tick clock froze the plant; a name was accepted
        ros.spin_until(fut.done, 10.0, 'set_parameters')
        result = fut.result().results[0]
        assert not result.successful
        assert 'set at start' in result.reason


@pytest.mark.ros
def test_publish_clock_with_sim_time_exits_2_with_one_line(procs):
    """Review finding: the plant ticked on the /clock it was to publish itself (a deadlock)."""
    assert 'publish_clock with use_sim_time' in procs.start_error(
        'plant_node', '-p', 'publish_clock:=true', '-p', 'use_sim_time:=true')


@pytest.mark.ros
def test_a_diverging_model_stops_with_an_error_and_no_non_finite_reading(ros, procs):
    """The softening tank driven past its barrier (3 m/s) diverges after about 1.2 s: the node
    logs one ERROR, publishes no further state and reports ERROR in diagnostics; it published
    non-finite joint states before."""
    procs.start('plant_node', '-p', 'model:=sloshing_tank', '-p', 'slosh_model:=duffing',
                name='plant')
    js, diags = [], []
    ros.node.create_subscription(JointState, 'joint_states', js.append, RELIABLE)
    ros.node.create_subscription(DiagnosticArray, 'diagnostics', diags.append, RELIABLE)
    cmd = ros.node.create_publisher(Twist, 'cmd_vel_smoothed', 10)
    ros.wait_matched(cmd)
    fast = Twist()
    fast.linear.x = 3.0

    def failed():
        return any(s.level[0] == 2 for d in diags for s in d.status)

    for _ in range(500):  # up to 10 s
        cmd.publish(fast)
        ros.spin_for(0.02)
        if failed():
            break
    assert failed()
    assert js  # it ran until then
    assert all(np.isfinite(m.position).all() and np.isfinite(m.velocity).all() for m in js)
    error = next(s for d in diags for s in d.status if s.level[0] == 2)
    assert 'diverged' in error.message
    count = len(js)
    ros.spin_for(0.5)
    assert len(js) == count  # stopped
    assert 'diverged' in procs.log('plant')
    from lifecycle_msgs.msg import Transition

    from test.nodes.test_lifecycle import Lifecycle

    life = Lifecycle(ros, 'plant')  # review: a re-activation stepped the diverged state again
    assert life.transition(Transition.TRANSITION_DEACTIVATE)
    assert not life.transition(Transition.TRANSITION_ACTIVATE)
    assert life.state() == 'inactive'
    ros.spin_for(0.3)
    assert len(js) == count
