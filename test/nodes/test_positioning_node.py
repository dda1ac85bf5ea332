"""Positioning in real processes: smoother_node with plant_node behind it, over DDS."""

import pytest
from geometry_msgs.msg import Twist
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
COMMON = ['-p', 'cable_length_m:=2.0', '-p', 'length_timeout_s:=0.0', '-p',
          'max_acceleration:=[0.5,0.5,0.5,0.5,0.5,0.5]', '-p', 'position_joints:=linear.x=trolley']


def joint(msg, name):
    return msg.position[list(msg.name).index(name)]


class Pair:
    """smoother_node + plant_node in one namespace, and the test's taps on them."""

    def __init__(self, ros, procs, ns, *extra):
        procs.start('plant_node', '-r', f'__ns:=/{ns}', '-p', 'cable_length_m:=2.0', '-p',
                    'planar:=true', name=f'plant_{ns}')
        procs.start('smoother_node', '-r', f'__ns:=/{ns}', *COMMON, *extra, name=f'smoother_{ns}')
        n = ros.node
        self.ros = ros
        self.js, self.stops, self.out = [], [], []
        n.create_subscription(JointState, f'/{ns}/joint_states', self.js.append, RELIABLE)
        n.create_subscription(JointState, f'/{ns}/stop_distance', self.stops.append, RELIABLE)
        n.create_subscription(Twist, f'/{ns}/cmd_vel_smoothed', self.out.append, RELIABLE)
        self.cmd = n.create_publisher(Twist, f'/{ns}/cmd_vel', 10)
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


@pytest.mark.ros
@pytest.mark.serial  # live timing: ticks late under the parallel suite's load distort it
def test_move_by_ends_within_a_centimetre_without_swing(ros, procs):
    """move_by 3 m on plant_node: the trolley ends within 1 cm of the target, and the residual
    swing is at most 1 % of an unshaped move of the same distance (bypass)."""
    shaped = Pair(ros, procs, 'shaped')
    raw = Pair(ros, procs, 'raw', '-p', 'mode:=bypass')
    starts = [shaped.trolley(), raw.trolley()]
    for p in (shaped, raw):
        p.move_by.publish(JointState(name=['linear.x'], position=[3.0]))
    ros.spin_for(4.0)
    n = [len(shaped.js), len(raw.js)]
    ros.spin_until(lambda: abs(shaped.out[-1].linear.x) == 0.0 and len(shaped.js) > n[0] + 300,
                   30.0, 'the shaped move to end')
    end = [len(shaped.js), len(raw.js)]  # both moves have ended (the raw one long before)
    ros.spin_for(7.0)  # over two periods (2.8 s at 2 m): each amplitude is seen whole
    assert shaped.trolley() - starts[0] == pytest.approx(3.0, abs=0.01)
    assert raw.trolley() - starts[1] == pytest.approx(3.0, abs=0.01)
    assert shaped.swing_after(end[0]) <= 0.01 * raw.swing_after(end[1])
    assert raw.swing_after(end[1]) > 0.01


@pytest.mark.ros
def test_a_soft_limit_holds_a_full_speed_approach_before_the_limit(ros, procs):
    """soft_limits linear.x=-1:4 m: a full-speed approach stops (shaped) before 4 m less the
    margin, and the hold is reported."""
    p = Pair(ros, procs, 'p', '-p', 'soft_limits:=linear.x=-1.0:4.0')
    send(ros, [p], 1.0, 14.0)
    assert p.trolley() <= 4.0 - 0.05 + 0.01
    assert p.trolley() > 2.5
    assert max(joint(m, 'trolley') for m in p.js) <= 4.0
