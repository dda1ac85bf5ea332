"""Swing metrics shared by tests, replay, reports and benchmarks (pure functions of traces)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from vib_smoother_ros.shaping.kernels import FloatArray


@dataclass(frozen=True, slots=True)
class MoveMetrics:
    """Evidence for one move (units: rad or m for swing, s, unit/s^2, unit/s^3)."""

    residual_swing: float  # peak swing after the command has come to rest
    peak_swing: float  # peak swing while the command is non-zero
    settling_time_s: float  # from the end of the command to the last excursion above tolerance
    move_time_s: float  # from the first to the last non-zero command sample
    peak_acceleration: float  # of the command
    peak_jerk: float  # of the command

    def as_dict(self) -> dict[str, float]:
        """Plain dict (for JSON)."""
        return asdict(self)


def active_span(command: FloatArray, eps: float = 1e-9) -> tuple[int, int]:
    """Indices of the first and last samples where any command component is non-zero."""
    active = np.flatnonzero(np.any(np.abs(np.atleast_2d(command)) > eps, axis=1)
                            if np.ndim(command) > 1 else np.abs(command) > eps)
    if active.size == 0:
        return 0, 0
    return int(active[0]), int(active[-1])


def move_metrics(t: FloatArray, swing: FloatArray, command: FloatArray, *,
                 tolerance: float = 0.005) -> MoveMetrics:
    """Metrics of a move: ``swing`` (n,) measure, ``command`` (n,) or (n, k) sent to the drive.

    The residual window starts once the command has settled to zero and runs to the end of the
    trace, which should cover at least one swing period.
    """
    t = np.asarray(t, dtype=np.float64)
    swing = np.abs(np.asarray(swing, dtype=np.float64))
    cmd = np.asarray(command, dtype=np.float64)
    first, last = active_span(cmd)
    during = swing[first:last + 1]
    after = swing[last + 1:]
    dt = float(np.median(np.diff(t)))
    mag = np.linalg.norm(cmd, axis=1) if cmd.ndim > 1 else cmd
    acc = np.diff(mag) / dt
    jerk = np.diff(acc) / dt
    above = np.flatnonzero(after > tolerance)
    return MoveMetrics(
        residual_swing=float(after.max()) if after.size else 0.0,
        peak_swing=float(during.max()) if during.size else 0.0,
        settling_time_s=float((above[-1] + 1) * dt) if above.size else 0.0,
        move_time_s=float(t[last] - t[first]),
        peak_acceleration=float(np.abs(acc).max()) if acc.size else 0.0,
        peak_jerk=float(np.abs(jerk).max()) if jerk.size else 0.0)


def reduction(unshaped: float, shaped: float) -> float:
    """Fraction of the unshaped residual swing removed (1.0 = all of it)."""
    return 1.0 - shaped / unshaped if unshaped > 0.0 else 0.0
