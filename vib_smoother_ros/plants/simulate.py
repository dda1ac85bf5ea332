"""Fixed-step simulation of a plant under a zero-order-hold command sequence.

The default step is 5 ms (``DEFAULT_STEP_S``), with classical RK4: against ``solve_ivp`` (DOP853,
rtol 1e-11) over 60 s of motion on the bridge crane the swing-angle error stays below 1e-4 rad
(``test/plants/test_physics.py`` checks it).  The plants' equations are compiled
(:mod:`.kernels`), so a step runs in machine code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

    from vib_smoother_ros.plants.base import Plant
    from vib_smoother_ros.types import FloatArray

DEFAULT_STEP_S = 0.005


class DivergenceError(ValueError):
    """The plant's state became non-finite: its parameters or the motion left the model's range
    of validity (e.g. a softening tank driven past its barrier)."""


@dataclass(frozen=True, slots=True)
class Trace:
    """A simulated run: times [s], states (n, nx), commands (n, 6) and swing measure (n,)."""

    t: FloatArray
    x: FloatArray
    command: FloatArray
    swing: FloatArray


def step(plant: Plant, t: float, x: FloatArray, command: FloatArray, dt: float, *,
         max_step_s: float | None = None) -> FloatArray:
    """Advance the plant by ``dt`` [s] holding ``command``, in RK4 substeps (:func:`.kernels.advance`).

    Raises :class:`DivergenceError` rather than return a non-finite state.

    Substeps are at most ``max_step_s``, else ``plant.max_step_s`` when the plant sets it (stiff
    flexible links; :func:`~.registry.make_plant` bounds it by the plant's fastest loop, see
    :func:`~.base.stable_step_s`), else ``DEFAULT_STEP_S``.
    """
    # numba loads with the first plant step, not with every importer of the driver (smoother_node
    # runs no plant and stays without it: 60 MB less resident, 0.3 s faster start)
    from vib_smoother_ros.plants.kernels import advance

    h_max = max_step_s or getattr(plant, 'max_step_s', DEFAULT_STEP_S)
    n = max(1, math.ceil(dt / h_max - 1e-9))
    h = dt / n
    x = advance(t, np.asarray(x, dtype=np.float64), np.asarray(command, dtype=np.float64),
                plant.kernel, h, n)
    if not np.isfinite(x).all():
        raise DivergenceError(f'the {plant.name} model diverged (a non-finite state) between '
                            f't = {t:.6g} s and {t + dt:.6g} s: its parameters or the motion '
                            "are beyond the model's validity")
    return x


def step_through(plant: Plant, t: float, x: FloatArray, held: FloatArray, dt: float,
                 arrivals: Sequence[tuple[float, FloatArray]]) -> tuple[FloatArray, FloatArray]:
    """Advance the plant by ``dt`` [s] from ``held``, each command of ``arrivals`` acting from its
    offset [s] into the step on (offsets in order; those at or before 0 act from the start, those
    past ``dt`` from its end), as a drive acts on a setpoint the moment it gets it.

    Returns the state at ``t + dt`` and the command in force at the end.
    """
    done = 0.0
    for offset, command in arrivals:
        at = min(max(offset, done), dt)
        x = step(plant, t + done, x, held, at - done) if at > done else x
        done, held = at, command
    x = step(plant, t + done, x, held, dt - done) if dt > done else x
    return x, held


def simulate(plant: Plant, commands: FloatArray, rate_hz: float,
             x0: FloatArray | None = None) -> Trace:
    """Run the plant over ``commands`` (n, 6) held for 1/rate_hz each; state sampled per tick."""
    commands = np.asarray(commands, dtype=np.float64)
    dt = 1.0 / rate_hz
    x = plant.initial_state() if x0 is None else np.asarray(x0, dtype=np.float64)
    xs = np.empty((len(commands) + 1, x.size))
    xs[0] = x
    for k, c in enumerate(commands):
        x = step(plant, k * dt, x, c, dt)
        xs[k + 1] = x
    t = np.arange(len(commands) + 1) * dt
    cmd = np.vstack([commands, np.zeros((1, 6))])
    return Trace(t, xs, cmd, np.array([plant.swing(s) for s in xs]))
