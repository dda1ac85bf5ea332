"""Figures of one move, shared by the bag reports, the closed-loop tests and the benchmarks.

Definitions (README, "Reports"): the drive command *rests* at the first sample after its last
non-zero one; ``delay_s`` runs from the operator's release to rest; ``residual_swing_rad`` is the
peak swing from rest for ``RESIDUAL_WINDOW_S`` (or until ``until``); ``peak_swing_rad`` is the
peak over the move and that window, so never below the residual; ``settle_s`` runs from rest until
the swing stays below ``SETTLE_TOLERANCE``, NaN when it does not within the window;
``distance_m`` is the travel of the move and ``stop_distance_m`` the travel after the release,
both along the axis that travelled furthest (its path, m or rad: a move there and back is along
the axis it went), ``main_axis`` its index; ``peak_acceleration`` and ``peak_jerk`` are the drive
command's along that axis too (of every axis together, a hoist that passes through unshaped
gave a shaped trolley move a jerk of 28.6 m/s³, and a tower crane mixed rad with m).  A move whose
drive command is still moving at its last sample (the next move began, or the record ended,
before it came to rest) is ``cut_short``: its rest is that last sample, and its delay, settling
time, residual and duration (``move_s``), which it does not show, are NaN.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Final

import numpy as np

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

RESIDUAL_WINDOW_S: Final = 30.0
SETTLE_TOLERANCE: Final = 0.005  # [rad, or m]
MOVING: Final = 1e-9  # a command component above this [m/s or rad/s] is a move


@dataclass(frozen=True, slots=True)
class MoveMetrics:
    """The figures of one move (module docstring); swing in rad (m for links and tanks)."""

    start_s: float
    operator_end_s: float
    rest_s: float
    residual_swing_rad: float
    peak_swing_rad: float
    settle_s: float
    move_s: float
    delay_s: float
    distance_m: float
    stop_distance_m: float
    peak_acceleration: float
    peak_jerk: float
    main_axis: int
    cut_short: bool

    def as_dict(self) -> dict[str, float | int | bool]:
        """Plain dict (for JSON)."""
        return asdict(self)


def move_metrics(t: FloatArray, command: FloatArray, t_swing: FloatArray, swing: FloatArray, *,
                 start_s: float | None = None, operator_end_s: float | None = None,
                 until_s: float = math.inf) -> MoveMetrics | None:
    """Figures of a move from the drive command (n,) or (n, k) at times ``t`` and the swing
    measure at ``t_swing``; ``operator_end_s`` defaults to the command's own last motion.  Of
    command samples with one stamp, the last counts.  Returns None with fewer than three samples
    of either."""
    t = np.asarray(t, dtype=np.float64)
    cmd = np.asarray(command, dtype=np.float64)
    cmd = cmd.reshape(len(t), -1)
    last_of_stamp = np.append(np.diff(t) > 0.0, True)  # a repeated stamp: the latest holds
    t, cmd = t[last_of_stamp], cmd[last_of_stamp]
    ts = np.asarray(t_swing, dtype=np.float64)
    sw = np.abs(np.asarray(swing, dtype=np.float64))
    if t.size < 3 or ts.size < 3:
        return None
    mag = np.linalg.norm(cmd, axis=1)
    active = np.flatnonzero(mag > MOVING)
    last = int(active[-1]) if active.size else 0
    cut = bool(active.size) and last + 1 >= t.size  # still moving at the last sample
    rest = float(t[-1]) if cut else float(t[min(last + 1, t.size - 1)])
    start = float(t[active[0]]) if start_s is None and active.size else float(start_s or 0.0)
    op_end = float(t[last]) if operator_end_s is None else operator_end_s
    dt = np.diff(t)
    travel = (cmd[:-1] * dt[:, None]).sum(axis=0)
    main = int(np.argmax((np.abs(cmd[:-1]) * dt[:, None]).sum(axis=0)))
    after = t[:-1] >= op_end
    dist = float(abs(travel[main]))
    coast = float(abs((cmd[:-1][after, main] * dt[after]).sum()))
    step = float(np.median(dt))
    acc = np.diff(cmd[:, main]) / step
    jerk = np.diff(acc) / step
    res_end = min(until_s, rest + RESIDUAL_WINDOW_S)
    in_res = (ts >= rest) & (ts < res_end)
    res_t, res = ts[in_res], sw[in_res]
    above = np.flatnonzero(res > SETTLE_TOLERANCE)
    if res.size == 0:
        settle = math.nan
    elif above.size == 0:
        settle = 0.0
    elif above[-1] + 1 < res.size:
        settle = float(res_t[above[-1] + 1] - rest)
    else:
        settle = math.nan  # still above the tolerance at the end of the window
    window = (ts >= start) & (ts < res_end)
    residual = float(res.max()) if res.size else math.nan
    return MoveMetrics(
        start_s=start, operator_end_s=op_end, rest_s=rest,
        residual_swing_rad=math.nan if cut else residual,
        peak_swing_rad=float(sw[window].max()) if window.any() else math.nan,
        settle_s=math.nan if cut else settle, move_s=math.nan if cut else rest - start,
        delay_s=math.nan if cut else rest - op_end, distance_m=dist, stop_distance_m=coast,
        peak_acceleration=float(np.abs(acc).max()) if acc.size else 0.0,
        peak_jerk=float(np.abs(jerk).max()) if jerk.size else 0.0, main_axis=main,
        cut_short=cut)


def reduction(unshaped: float, shaped: float) -> float:
    """Fraction of the unshaped residual swing removed (1.0 = all of it); NaN when either
    residual is (a move cut short)."""
    if math.isnan(unshaped) or math.isnan(shaped):
        return math.nan
    return 1.0 - shaped / unshaped if unshaped > 0.0 else 0.0
