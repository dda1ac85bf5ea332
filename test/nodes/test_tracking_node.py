"""Commissioning in real processes: smoother_node learns the swing frequency from plant_node's
joint_states over DDS (tuning: measured), and runs the tuning identify wrote."""

import json
import subprocess
import sys
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from rclpy.qos import QoSProfile, ReliabilityPolicy

from vib_smoother_ros.bags.commissioning import commissioning_bag
from vib_smoother_ros.plants.base import modes
from vib_smoother_ros.plants.registry import make_plant
from vib_smoother_ros.shaping.tuning import pendulum_hz

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
PLANT = {'cable_length_m': 4.0, 'planar': True, 'damping_per_s': 0.3}


def values(diag, suffix):
    for arr in reversed(diag):
        for s in arr.status:
            if s.name.endswith(suffix):
                return {kv.key: kv.value for kv in s.values}
    return {}


@pytest.mark.ros
@pytest.mark.serial  # real time: it timed out once beside the parallel suite, never alone
def test_live_tracking_converges_within_three_periods_and_retunes(ros, procs):
    """The node is told 10 m; the plant hangs 4 m.  After one move with ZV, the estimate in
    diagnostics (measured_frequency_hz, accepted) is within 1 % of the plant's mode within
    3 swing periods of the rest (plus the 1 Hz diagnostics), and the design follows it."""
    (f_true, zeta), = modes(make_plant('bridge_crane', PLANT)).oscillatory
    procs.start('plant_node', *[a for k, v in PLANT.items()
                                for a in ('-p', f'{k}:={str(v).lower()}')], name='plant')
    procs.start('smoother_node', '-p', 'tuning:=measured', '-p', 'shaper:=zv', '-p',
                f'damping_ratio:={zeta}', '-p', 'cable_length_m:=10.0', '-p',
                'axes:=["linear.x"]', '-p', 'length_timeout_s:=0.0', '-p',
                'max_length_rate_mps:=100.0', '-p', 'max_acceleration:=[1.0,1.0,1.0,1.0,1.0,1.0]',
                name='smoother')
    diag, out = [], []
    ros.node.create_subscription(DiagnosticArray, '/diagnostics', diag.append, RELIABLE)
    ros.node.create_subscription(Twist, 'cmd_vel_smoothed', out.append, RELIABLE)
    cmd = ros.node.create_publisher(Twist, 'cmd_vel', 10)
    ros.wait_matched(cmd)

    def both_running():  # the smoother starts seconds before the plant (numba): wait for both
        return (len(out) > 10 and values(diag, ': engine')
                and ros.node.count_subscribers('cmd_vel_smoothed') >= 2  # this test, the plant
                and ros.node.count_publishers('joint_states') >= 1)
    ros.spin_until(both_running, 20.0, 'both running')
    move = Twist()
    move.linear.x = 0.5
    for _ in range(150):  # 3 s at 50 Hz
        cmd.publish(move)
        ros.spin_for(0.02)
    ros.spin_until(lambda: out and out[-1].linear.x == 0.0, 20.0, 'the shaped stop')
    rest = time.monotonic()

    def converged():
        v = values(diag, ': engine')
        return (v.get('measured_accepted') == 'true'
                and abs(float(v['measured_frequency_hz']) / f_true - 1.0) < 0.01)

    ros.spin_until(converged, 3.0 / f_true + 3.0, 'an accepted estimate within 1 %')
    assert (time.monotonic() - rest) * f_true <= 3.0 + 2.0 * f_true  # 3 periods + 2 s slack
    ros.spin_until(lambda: abs(float(values(diag, 'linear.x').get('frequency_hz', 0)) / f_true
                               - 1.0) < 0.01, 10.0, 'the design at the measured frequency')


@pytest.mark.ros
def test_the_yaml_identify_writes_is_what_the_node_runs(ros, procs, ros_env, tmp_path):
    """identify -> --output PARAMS.yaml -> smoother_node --params-file: the node designs at the
    identified law (tuning pendulum, the found rigging offset), and replay --params reads it."""
    bag = commissioning_bag(tmp_path / 'rec', 'bridge_crane',
                            {'cable_length_m': 6.0, 'hook_offset_m': 0.6, 'planar': True},
                            lengths=[6.0, 9.0])
    tuned = tmp_path / 'tuned.yaml'
    p = subprocess.run([sys.executable, '-m', 'vib_smoother_ros.cli.main', 'identify', str(bag),
                        '--output', str(tuned), '--json'], capture_output=True, text=True,
                       timeout=120, env=ros_env)
    assert p.returncode == 0, p.stderr
    offset = json.loads(p.stdout)['rigging_offset_m']
    assert abs(offset - 0.6) < 0.05
    procs.start('smoother_node', '--params-file', str(tuned), '-p', 'cable_length_m:=6.0',
                '-p', 'length_timeout_s:=0.0', name='smoother')
    diag = []
    ros.node.create_subscription(DiagnosticArray, '/diagnostics', diag.append, RELIABLE)
    want = pendulum_hz(length_m=6.0 + round(offset, 6))
    ros.spin_until(lambda: abs(float(values(diag, 'linear.x').get('frequency_hz', 0)) - want)
                   < 1e-5 * want, 20.0, 'the node designing at the identified law')
    out = tmp_path / 'replayed'
    r = subprocess.run([sys.executable, '-m', 'vib_smoother_ros.cli.main', 'replay', str(bag),
                        '--params', str(tuned), '--output', str(out)], capture_output=True,
                       text=True, timeout=300, env=ros_env)
    assert r.returncode == 0, r.stderr
