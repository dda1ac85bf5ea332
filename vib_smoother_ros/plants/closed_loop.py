"""Smoother in front of a plant, ROS-free: the loop that tests, replay and benchmarks share.

Each tick: the operator command and the plant's cable length (as a length sensor would report
it) go into the smoother, its output is held for one tick while the plant integrates.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.plants.simulate import Trace, step

if TYPE_CHECKING:
    from vib_smoother_ros.plants.base import Plant
    from vib_smoother_ros.shaping.kernels import FloatArray
    from vib_smoother_ros.shaping.smoother import CommandSmoother

_NS = 1_000_000_000


def run_closed_loop(plant: Plant, smoother: CommandSmoother, commands: FloatArray, *,
                    feed_length: bool = True, max_step_s: float | None = None) -> Trace:
    """Drive ``plant`` through ``smoother`` with one operator command (6,) per tick.

    ``feed_length`` passes the plant's cable length to the smoother every tick (live retune);
    ``max_step_s`` bounds the integrator's substep.  Returns the trace with the *smoothed*
    command that reached the drive.
    """
    rate = smoother.config.rate_hz
    dt = 1.0 / rate
    tick_ns = round(_NS / rate)
    x = plant.initial_state()
    n = len(commands)
    xs = np.empty((n + 1, x.size))
    sent = np.zeros((n + 1, 6))
    xs[0] = x
    for k in range(n):
        now = k * tick_ns
        if feed_length:
            length = plant.outputs(x).get('cable_length')
            if length is not None:
                smoother.set_length(now, length)
        smoother.set_command(now, commands[k])
        sent[k] = smoother.tick(now)
        x = step(plant, k * dt, x, sent[k], dt, max_step_s=max_step_s)
        xs[k + 1] = x
    t = np.arange(n + 1) * dt
    return Trace(t, xs, sent, np.array([plant.swing(s) for s in xs]))


def full_speed_move(axis: int, speed: float, move_s: float, rest_s: float, rate_hz: float
                    ) -> FloatArray:
    """Operator commands (n, 6): full speed on one axis for ``move_s``, then zero for ``rest_s``."""
    n_move, n_rest = int(move_s * rate_hz), int(rest_s * rate_hz)
    cmd = np.zeros((n_move + n_rest, 6))
    cmd[:n_move, axis] = speed
    return cmd
