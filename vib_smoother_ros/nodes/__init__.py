"""rclpy adapters: the only package that imports ROS.  Thin: ROS in, core object, ROS out.

:func:`smoother` and :func:`plant` are the console scripts ``smoother_node`` and ``plant_node``:
they import their node (rclpy, numpy, the engine or numba: one to two seconds) inside a guard, so
a Ctrl-C during start-up exits 130 with one line, as one while spinning stops the node cleanly.
"""

import importlib
import sys


def _run(module: str, script: str) -> int:
    try:
        main = importlib.import_module(f'vib_smoother_ros.nodes.{module}').main
    except KeyboardInterrupt:
        print(f'{script}: interrupted', file=sys.stderr)
        return 130
    return main()


def smoother() -> int:
    """Console script ``smoother_node``."""
    return _run('smoother_node', 'smoother_node')


def plant() -> int:
    """Console script ``plant_node``."""
    return _run('plant_node', 'plant_node')
