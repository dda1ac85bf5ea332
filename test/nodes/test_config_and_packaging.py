"""Config files, launch files and the colcon build, as a ROS user meets them."""

import ast
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from vib_smoother_ros.engine.config import SPECS
from vib_smoother_ros.engine.settings import NODE_SPECS
from vib_smoother_ros.nodes.plant_node import PlantNode
from vib_smoother_ros.nodes.smoother_node import SmootherNode
from vib_smoother_ros.plants.registry import PLANT_NAMES

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = sorted((ROOT / 'config').glob('*.yaml'))
MODELS = {yaml.safe_load(p.read_text())['plant']['ros__parameters']['model'] for p in CONFIGS}


def test_one_config_per_machine_type():
    """config/ has a ready file for each machine type: every plant but the slung beam, a
    bridge crane's load (bridge_crane.yaml with its model changed)."""
    assert sorted(MODELS) == sorted(set(PLANT_NAMES) - {'distributed_payload'})


@pytest.mark.ros
@pytest.mark.parametrize('path', CONFIGS, ids=lambda p: p.stem)
def test_config_loads_into_real_nodes_and_every_key_is_declared(path, domain):
    """Both sections load into real nodes; every key is a declared parameter; all documented;
    the plant node then runs its model and publishes finite joint states."""
    data = yaml.safe_load(path.read_text())
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        args = ['--ros-args', '--params-file', str(path)]
        for cls, section in ((SmootherNode, 'smoother'), (PlantNode, 'plant')):
            node = cls(args, context=ctx)
            declared = set(node._parameters) - {'use_sim_time', 'start_type_description_service'}
            keys = set(data[section]['ros__parameters'])
            assert keys <= declared, f'undeclared in {path.name}: {keys - declared}'
            for key, value in data[section]['ros__parameters'].items():
                got = node.get_parameter(key).value
                assert list(got) == value if isinstance(value, list) else got == value
            if cls is PlantNode:
                states = first_joint_states(node, ctx)
                assert states, f'{path.name}: plant_node published no joint state'
                assert np.all(np.isfinite(states[-1].position))
            node.destroy_node()
    finally:
        ctx.try_shutdown()
    text = path.read_text()
    for spec in (*SPECS, *NODE_SPECS):  # documented: each smoother parameter with its comment
        assert f'    {spec.name}: ' in text
        assert spec.description in text


def first_joint_states(node, ctx, timeout_s=10.0):
    """Spin the node with a probe until it has published a JointState (or the timeout)."""
    got = []
    probe = rclpy.create_node('probe', context=ctx)
    probe.create_subscription(JointState, 'joint_states', got.append, qos_profile_sensor_data)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    executor.add_node(probe)
    deadline = time.monotonic() + timeout_s
    while not got and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    executor.shutdown()
    probe.destroy_node()
    return got


def console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and ' = ' in node.value:
            yield node.value.split(' = ')[0]


def launch_nodes(path):
    tree = ast.parse(path.read_text())
    defaults = {}
    for call in (n for n in ast.walk(tree) if isinstance(n, ast.Call)):
        name = getattr(call.func, 'id', getattr(call.func, 'attr', ''))
        kw = {k.arg: k.value for k in call.keywords}
        if name == 'DeclareLaunchArgument' and 'default_value' in kw:
            defaults[call.args[0].value] = kw['default_value'].value
        if name == 'Node':
            remaps = [e.elts[0].value for e in kw['remappings'].elts] if 'remappings' in kw else []
            yield kw['executable'].value, remaps, defaults


@pytest.mark.parametrize('path', sorted((ROOT / 'launch').glob('*.launch.py')),
                         ids=lambda p: p.name)
def test_launch_files_name_only_things_that_exist(path):
    """Every executable, params file and remapped topic a launch file names exists."""
    topics = {'cmd_vel', 'cmd_vel_smoothed', 'cable_length', 'cable_length_2', 'estop',
              'joint_states', 'payload_pose'}
    found = list(launch_nodes(path))
    assert found
    for exe, remaps, defaults in found:
        assert exe in set(console_scripts())
        assert (ROOT / 'config' / f'{defaults["config"]}.yaml').exists()
        assert set(remaps) <= topics


def test_node_topics_match_the_documented_names(domain):
    """The nodes really use the topic names the launch files remap."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = SmootherNode([], context=ctx)
        subs = {s.topic_name for s in node.subscriptions}
        pubs = {p.topic_name for p in node.publishers}
        assert {'/cmd_vel', '/cable_length', '/cable_length_2', '/estop'} <= subs
        assert {'/cmd_vel_smoothed', '/diagnostics'} <= pubs
        node.destroy_node()
    finally:
        ctx.try_shutdown()


def test_colcon_build_installs_the_ros2_run_layout(tmp_path):
    """colcon build: lib/vib_smoother_ros/<exe> for each node and the CLI, index entry, share."""
    src = tmp_path / 'src' / 'vib_smoother_ros'
    files = subprocess.run(['git', 'ls-files', '-co', '--exclude-standard'], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        if (ROOT / f).is_file():
            (src / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, src / f)
    env = dict(os.environ, PATH=f'{Path(sys.executable).parent}:{os.environ["PATH"]}')
    proc = subprocess.run(['colcon', 'build', '--base-paths', 'src'], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    inst = tmp_path / 'install' / 'vib_smoother_ros'
    for exe in ('smoother_node', 'plant_node', 'vib-smoother'):
        assert os.access(inst / 'lib' / 'vib_smoother_ros' / exe, os.X_OK)
    assert (inst / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / 'vib_smoother_ros').exists()
    assert (inst / 'share' / 'vib_smoother_ros' / 'package.xml').exists()
    for cfg in CONFIGS:
        assert (inst / 'share' / 'vib_smoother_ros' / 'config' / cfg.name).exists()
    assert (inst / 'share' / 'vib_smoother_ros' / 'launch' / 'smoother.launch.py').exists()
    run = subprocess.run([str(inst / 'lib' / 'vib_smoother_ros' / 'vib-smoother'), 'design',
                          'zv', '--frequency', '1', '--json'], capture_output=True, text=True,
                         env=env, timeout=60)
    assert run.returncode == 0, run.stderr
    assert '"shaper": "zv"' in run.stdout


def test_a_weakening_outlives_a_lifecycle_cycle(domain):
    """Live review: a raised max_velocity showed as WARN 'weaker than configured' until a
    cleanup and configure, after which the raised value was in force and the WARN gone (the new
    driver took it as configured).  Weakenings are weighed against the start-up configuration."""
    from rclpy.parameter import Parameter

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = SmootherNode(['x', '--ros-args', '-p', 'autostart:=false'], context=ctx)
        node.trigger_configure()
        node.set_parameters([Parameter('max_velocity', value=[5.0, 1.0, 1.0, 1.0, 1.0, 1.0])])
        node.trigger_cleanup()
        node.trigger_configure()
        driver = node._driver
        assert driver.config.max_velocity[0] == 5.0
        engine = next(e for e in driver.diagnostics(0) if e.name.endswith(': engine'))
        assert 'weaker than configured: max_velocity (raised on linear.x' in engine.message
        node.destroy_node()
    finally:
        ctx.try_shutdown()


def test_an_estop_while_unconfigured_latches_the_next_configure(domain):
    """Live review: after a cleanup the node had no e-stop subscription, so an e-stop sent then
    was lost and the crane moved after configure and activate.  The e-stop input lives as long as
    the node; one heard while unconfigured latches the next driver (released by a release and a
    command of all zeros, as always)."""
    from vib_smoother_ros import codec

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = SmootherNode(['x', '--ros-args', '-p', 'autostart:=false'], context=ctx)
        assert '/estop' in {s.topic_name for s in node.subscriptions}
        node._estop_sub.callback(codec.boolean(True))
        node.trigger_configure()
        assert '/estop' in {s.topic_name for s in node.subscriptions}
        node._driver.command(0, [0.5, 0, 0, 0, 0, 0])
        assert node._driver.tick(0).command[0] == 0.0
        assert node._driver.engine.status().latched
        node.destroy_node()
    finally:
        ctx.try_shutdown()
