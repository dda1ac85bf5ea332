"""rclpy adapters: the only package that imports ROS.  Thin: ROS in, core object, ROS out.

:func:`smoother` and :func:`plant` are the console scripts ``smoother_node`` and ``plant_node``:
they import their node (rclpy, numpy, the engine or numba: one to two seconds) inside a guard, so
a Ctrl-C during start-up exits 130 with one line, as one while spinning stops the node cleanly.
"""

import importlib
import sys


def _run(name: str) -> int:
    """Import and run the node module ``name``, which is also its console script's name."""
    try:
        main = importlib.import_module(f'vib_smoother_ros.nodes.{name}').main
    except KeyboardInterrupt:
        print(f'{name}: interrupted', file=sys.stderr)
        return 130
    return main()


def smoother() -> int:
    """Console script ``smoother_node``."""
    return _run('smoother_node')


def plant() -> int:
    """Console script ``plant_node``."""
    return _run('plant_node')
