r"""Target moves: the time-optimal velocity profile of a displacement, in whole ticks.

The engine plays the profile as the axis's input, in place of the operator's command; the kernel
then shapes it, and because every kernel has unit gain the shaped command integrates to the same
displacement.  The profile (docs/theory.md 4.5) is the shortest tick sequence
:math:`p_1 \dots p_N` with :math:`|p_k| \le v_{max}`, :math:`|p_k - p_{k-1}| \le a_{max}\Delta t`
(from and back to rest) and :math:`\Delta t \sum p_k = D`: the envelope
:math:`b_k = \min(v_{max}, k a\Delta t, (N+1-k) a\Delta t)` capped at the height :math:`h` that
makes the area exact (the area is piecewise linear in :math:`h`, so :math:`h` is solved in closed
form).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import TYPE_CHECKING, Final

import numpy as np

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray


class MoveError(ValueError):
    """A target move is infeasible; the message says why."""


MAX_MOVE_TICKS: Final = 1_000_000
"""The longest move planned [ticks] (2.8 h at 100 Hz).  Planning runs in the tick that applies
the move, in array operations and exact sums over runs of equal samples (:func:`exact_sum`):
10 ms for 10^5 ticks, 0.12 s for 10^6 (medians of five, 2026-12-21, the 2-core VM), inside the
default command timeout; a tick held past ``command_timeout_s`` counts as a stall (README,
"Target moves")."""

LONG_RUNS: Final = 64
"""Above this many runs of repeated values :func:`exact_sum` hands the whole array to fsum."""


def trapezoid(distance: float, vmax: float, amax: float, dt: float, *, start: float = 0.0
              ) -> list[float]:
    """Velocity samples, one per tick, of the fastest move of ``distance`` [m or rad].

    O(N) in the N ticks of the move, in array operations: the tick count is found in closed form
    and checked against the envelope's exact sum.

    Parameters
    ----------
    distance : float
        Signed displacement [m or rad].
    vmax, amax : float
        Speed [unit/s] and acceleration [unit/s^2] limits, > 0.
    dt : float
        Tick period [s].
    start : float
        The axis's present input [unit/s]; the move starts from rest only.

    Raises
    ------
    MoveError
        For a non-finite distance, a moving axis, limits that allow no motion, or a move longer
        than ``MAX_MOVE_TICKS``.
    """
    if not math.isfinite(distance):
        raise MoveError(f'distance {distance!r} is not finite')
    if not (vmax > 0.0 and amax > 0.0):
        raise MoveError('the axis has no speed or acceleration to move with')
    if start != 0.0:
        raise MoveError('the axis is still moving; a move starts from rest')
    if distance == 0.0:
        return []
    longest, takes = MAX_MOVE_TICKS * dt, trapezoid_duration_s(distance, vmax, amax)
    if takes > longest:
        raise MoveError(f'a move of {distance:.6g} takes {takes:.6g} s at these limits, longer '
                        f'than the longest move planned ({longest:.6g} s, {MAX_MOVE_TICKS} ticks)')
    a = amax * dt
    area = abs(distance) / dt  # sum of the samples
    n, b = _fewest_ticks(area, vmax, a)
    ordered = np.sort(b)  # area(h) = sum of the b below h + h * (count at or above h)
    below = np.concatenate(([0.0], np.cumsum(ordered)[:-1]))
    heights = (area - below) / (n - np.arange(n))
    fits = heights <= ordered
    h = float(heights[int(np.argmax(fits)) if fits.any() else n - 1])
    samples = np.copysign(np.minimum(h, b), distance)
    samples[n // 2] += distance / dt - exact_sum(samples)  # the last bits on the peak
    return samples.tolist()


def exact_sum(values: FloatArray) -> float:
    """``math.fsum(values)``, the correctly rounded sum, bit for bit, at array speed for arrays
    with a few long runs of equal values (a move's cruise).

    Each long run adds its value times its length in exact rational arithmetic; that sum, written
    exactly as a few doubles, goes to ``math.fsum`` with the values outside the runs.
    """
    if values.size == 0:
        return 0.0
    starts = np.concatenate(([0], np.flatnonzero(values[1:] != values[:-1]) + 1))
    lengths = np.diff(np.append(starts, values.size))
    long = lengths > 1
    if not long.any() or np.count_nonzero(long) > LONG_RUNS:
        return math.fsum(values.tolist())
    firsts = values[starts]
    runs = sum((Fraction(v) * c for v, c in zip(firsts[long].tolist(), lengths[long].tolist(),
                                                 strict=True)), Fraction(0))
    parts = []
    while runs:  # a dyadic rational: a few doubles hold it exactly
        part = float(runs)
        parts.append(part)
        runs -= Fraction(part)
    return math.fsum(firsts[~long].tolist() + parts)


def _envelope(n: int, vmax: float, a: float) -> FloatArray:
    """The envelope of an n-tick move: min(vmax, k a, (n + 1 - k) a), k = 1 ... n."""
    k = np.arange(1, n + 1)
    return np.minimum(vmax, np.minimum(k * a, (n + 1 - k) * a))


def _fewest_ticks(area: float, vmax: float, a: float) -> tuple[int, FloatArray]:
    """The fewest ticks whose envelope holds ``area``, and that envelope: from the closed form of
    the envelope's sum (a triangle a m^2 for n = 2m - 1 ticks, or ramps of p = vmax / a ticks and
    a cruise), then stepped to the exact (fsum) bound, a tick or two."""
    p = math.floor(vmax / a)
    if area <= a * p * p:  # a triangle
        n = max(1, 2 * math.ceil(math.sqrt(area / a)) - 1)
    else:
        n = 2 * p + max(0, math.ceil((area - a * p * (p + 1)) / vmax))
    env = _envelope(n, vmax, a)
    while exact_sum(env) < area:
        n += 1
        env = _envelope(n, vmax, a)
    while n > 1:
        shorter = _envelope(n - 1, vmax, a)
        if exact_sum(shorter) < area:
            break
        n, env = n - 1, shorter
    return n, env


def trapezoid_duration_s(distance: float, vmax: float, amax: float) -> float:
    r"""Duration [s] of the continuous time-optimal trapezoid (triangle when short):
    :math:`|D|/v + v/a`, or :math:`2\sqrt{|D|/a}` when :math:`v^2/a > |D|`."""
    d = abs(distance)
    if vmax * vmax / amax >= d:
        return 2.0 * math.sqrt(d / amax)
    return d / vmax + vmax / amax
