"""Positioning in real processes: smoother_node with plant_node behind it, over DDS."""

import pytest
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
COMMON = ['-p', 'cable_length_m:=2.0', '-p', 'length_timeout_s:=0.0', '-p',
          'max_acceleration:=[0.5,0.5,0.5,0.5,0.5,0.5]', '-p', 'position_joints:=linear.x=trolley']


def joint(msg, name):
    return msg.position[list(msg.name).index(name)]


class Pair:
    """smoother_node + plant_node in one namespace, and the test's taps on them.

    With ``playout_s``, both speak TwistStamped and the plant plays each command at its stamp
    plus ``playout_s`` (plant_node's ``playout_delay_s``)."""

    def __init__(self, ros, procs, ns, *extra, playout_s=0.0):
        stamped = ['-p', 'use_stamped:=true'] if playout_s else []
        procs.start('plant_node', '-r', f'__ns:=/{ns}', '-p', 'cable_length_m:=2.0', '-p',
                    'planar:=true', *stamped,
                    *(['-p', f'playout_delay_s:={playout_s}'] if playout_s else []),
                    name=f'plant_{ns}')
        procs.start('smoother_node', '-r', f'__ns:=/{ns}', *COMMON, *stamped, *extra,
                    name=f'smoother_{ns}')
        n = ros.node
        self.ros = ros
        self.js, self.stops, self.out = [], [], []
        twist = TwistStamped if playout_s else Twist
        n.create_subscription(JointState, f'/{ns}/joint_states', self.js.append, RELIABLE)
        n.create_subscription(JointState, f'/{ns}/stop_distance', self.stops.append, RELIABLE)
        n.create_subscription(twist, f'/{ns}/cmd_vel_smoothed',
                              (lambda m: self.out.append(m.twist)) if playout_s
                              else self.out.append, RELIABLE)
        self.cmd = n.create_publisher(twist, f'/{ns}/cmd_vel', 10)
        self.move_by = n.create_publisher(JointState, f'/{ns}/move_by', 10)
        ros.wait_matched(self.cmd)
        ros.wait_matched(self.move_by)
        ros.spin_until(lambda: self.js and self.stops, 15.0, f'{ns} running')

    def trolley(self):
        return joint(self.js[-1], 'trolley')

    def swing_after(self, index):
        return max(abs(joint(m, 'swing_x')) for m in self.js[index:])


def send(ros, pairs, vx, seconds):
    m = Twist()
    m.linear.x = float(vx)
    for _ in range(int(seconds * 50)):
        for p in pairs:
            p.cmd.publish(m)
        ros.spin_for(0.02)


@pytest.mark.ros
def test_stop_distance_predicts_the_travel_after_release(ros, procs):
    """The stop_distance published at the release equals how far the trolley still goes."""
    p = Pair(ros, procs, 'p')
    send(ros, [p], 0.6, 6.0)
    at_release = p.trolley()
    predicted = p.stops[-1].position[0]
    assert predicted > 1.0  # a two-piece at 2 m coasts for 2 T1 = 5.7 s
    send(ros, [p], 0.0, 10.0)
    travelled = p.trolley() - at_release
    # the drive lags the command by v tau (0.6 x 0.05 m) and a tick may pass in between
    assert travelled == pytest.approx(predicted, abs=0.05 + 0.02 * predicted)


def move_and_settle(ros, pair, distance):
    """move_by ``distance`` on linear.x; returns (travelled, largest swing after the command
    ended, over more than two periods: 2.8 s at 2 m)."""
    start = pair.trolley()
    pair.move_by.publish(JointState(name=['linear.x'], position=[distance]))
    n = len(pair.js)
    ros.spin_until(lambda: len(pair.js) > n + 100 and abs(pair.out[-1].linear.x) > 0.0, 10.0,
                   'the move to start')
    ros.spin_until(lambda: pair.out[-1].linear.x == 0.0, 30.0, 'the move to end')
    end = len(pair.js)
    ros.spin_for(7.0)
    return pair.trolley() - start, pair.swing_after(end)


PLAYOUT_S = 0.1  # the longest lateness seen (smoother tick + delivery) was 57 ms


@pytest.mark.ros
@pytest.mark.serial  # live timing: ticks late under the parallel suite's load distort it
def test_move_by_ends_within_a_centimetre_without_swing(ros, procs):
    """move_by 3 m on plant_node: the trolley ends within 1 cm of the target, and the residual
    swing is at most 1 % of an unshaped move of the same distance (bypass).

    The drive plays the stamped commands at their stamps plus PLAYOUT_S (a setpoint buffer), so
    the shaping, not the scheduling of three processes on a shared 2-core VM, sets the residual:
    with Twist on arrival the smoother's own late ticks (20-45 ms) made it 0.05-2.6 % from run to
    run (2026-12-21; 0.05 % offline).  The unshaped move runs first and its processes are
    stopped before the shaped pair starts, which keeps the late commands rare.
    """
    raw = Pair(ros, procs, 'raw', '-p', 'mode:=bypass', playout_s=PLAYOUT_S)
    raw_travel, raw_swing = move_and_settle(ros, raw, 3.0)
    procs.stop_all()
    shaped = Pair(ros, procs, 'shaped', playout_s=PLAYOUT_S)
    travel, swing = move_and_settle(ros, shaped, 3.0)
    assert raw_travel == pytest.approx(3.0, abs=0.01)
    assert travel == pytest.approx(3.0, abs=0.01)
    assert raw_swing > 0.01
    assert swing <= 0.01 * raw_swing


@pytest.mark.ros
def test_a_soft_limit_holds_a_full_speed_approach_before_the_limit(ros, procs):
    """soft_limits linear.x=-1:4 m: a full-speed approach stops (shaped) before 4 m less the
    margin, and the hold is reported."""
    p = Pair(ros, procs, 'p', '-p', 'soft_limits:=linear.x=-1.0:4.0')
    send(ros, [p], 1.0, 14.0)
    assert p.trolley() <= 4.0 - 0.05 + 0.01
    assert p.trolley() > 2.5
    assert max(joint(m, 'trolley') for m in p.js) <= 4.0
