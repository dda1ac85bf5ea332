r"""Sensitivity analysis: residual vibration over frequency and damping, insensitivity bands.

The insensitivity band at a level (default 5 %) is the interval of normalised frequency
:math:`\omega/\omega_m` around the design point where :math:`V \le` level (Huang 2023, section
2.5.1: "less than 5 % PRA is the acceptable level").  A design that is built to touch the level (EI,
three-piece) stays inside it to ``LEVEL_RTOL``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np
from scipy.optimize import brentq

from vib_smoother_ros.shaping.kernels import Kernel, residual_vibration

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

LEVEL_RTOL: Final = 1e-3  # relative slack on the level for designs that touch it by construction
_GRID_STEP: Final = 5e-4


@dataclass(frozen=True, slots=True)
class Band:
    """Insensitivity band ``[lo, hi]`` in omega/omega_m; ``hi`` is None when open to ``max_ratio``."""

    lo: float
    hi: float | None
    level: float

    @property
    def width(self) -> float | None:
        """Band width in omega/omega_m, None when unbounded."""
        return None if self.hi is None else self.hi - self.lo


def sensitivity_curve(kernel: Kernel, ratios: FloatArray, *, damping_ratio: float | None = None
                      ) -> FloatArray:
    """Residual vibration V at actual frequencies ``ratios * f_m`` (damping defaults to the design)."""
    z = kernel.damping_ratio if damping_ratio is None else damping_ratio
    return residual_vibration(kernel, frequency_hz=np.asarray(ratios) * kernel.frequency_hz,
                              damping_ratio=z)


def damping_curve(kernel: Kernel, damping_ratios: FloatArray) -> FloatArray:
    """Residual vibration V at the design frequency over actual damping ratios."""
    return np.array([float(residual_vibration(kernel, frequency_hz=kernel.frequency_hz,
                                              damping_ratio=float(z))) for z in damping_ratios])


def insensitivity_band(kernel: Kernel, *, level: float = 0.05, max_ratio: float = 5.0,
                       damping_ratio: float | None = None) -> Band:
    """Band around omega/omega_m = 1 where V <= level, edges refined to 1e-10 by Brent's method.

    Raises
    ------
    ValueError
        If V exceeds the level at the design point itself.
    """
    def v(r: float | FloatArray) -> FloatArray:
        return sensitivity_curve(kernel, np.asarray(r), damping_ratio=damping_ratio)

    thresh = level * (1.0 + LEVEL_RTOL)
    if float(v(1.0)) > thresh:
        msg = f'V at the design point is {float(v(1.0)):.4g}, above the level {level}'
        raise ValueError(msg)
    r = np.arange(_GRID_STEP, max_ratio + _GRID_STEP / 2, _GRID_STEP)
    inside = v(r) <= thresh
    i1 = int(np.argmin(np.abs(r - 1.0)))
    lo_i = i1
    while lo_i > 0 and inside[lo_i - 1]:
        lo_i -= 1
    hi_i = i1
    while hi_i < r.size - 1 and inside[hi_i + 1]:
        hi_i += 1

    def edge(a: float, b: float) -> float:
        # crossing of the level itself, or of the slack threshold when V sits between the two
        target = level if (float(v(a)) - level) * (float(v(b)) - level) < 0.0 else thresh
        return float(brentq(lambda x: float(v(x)) - target, a, b, xtol=1e-12))

    lo = edge(r[lo_i - 1], r[lo_i]) if lo_i > 0 else float(r[0])
    hi = None if hi_i == r.size - 1 else edge(r[hi_i], r[hi_i + 1])
    return Band(lo, hi, level)
