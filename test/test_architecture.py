"""Dependency direction: only vib_smoother_ros/nodes may import ROS."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / 'vib_smoother_ros'
ROS_PREFIXES = ('rclpy', 'rcl_', 'launch', 'ament_index_python', 'builtin_interfaces')


def imported_modules(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def is_ros(module):
    top = module.split('.')[0]
    return top.startswith(ROS_PREFIXES) or top.endswith('_msgs')


CORE = [p for p in ROOT.rglob('*.py') if 'nodes' not in p.relative_to(ROOT).parts]


@pytest.mark.parametrize('path', CORE, ids=lambda p: str(p.relative_to(ROOT)))
def test_core_is_ros_free(path):
    """Math, engine, plants, bags logic and CLI import no rclpy, rcl_*, *_msgs or launch."""
    bad = [m for m in imported_modules(path) if is_ros(m)]
    assert not bad, f'{path} imports {bad}'


def test_the_rule_catches_ros(tmp_path):
    """The checker itself flags a ROS import (so the test above can fail)."""
    f = tmp_path / 'x.py'
    f.write_text('import rclpy\nfrom geometry_msgs.msg import Twist\n')
    assert [m for m in imported_modules(f) if is_ros(m)] == ['rclpy', 'geometry_msgs.msg']
