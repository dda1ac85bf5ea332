r"""Design functions for every input shaper and command smoother, and their registry.

Notation (Huang 2023, ch. 2): :math:`\omega = 2\pi f` the modelled natural frequency,
:math:`\zeta` its damping ratio, :math:`T_1 = 2\pi/(\omega\sqrt{1-\zeta^2})` the damped period,
:math:`K = e^{-\zeta\pi/\sqrt{1-\zeta^2}}` and :math:`a = \zeta\omega`.  Every function is
keyword-only, returns a normalised :class:`~vib_smoother_ros.shaping.kernels.Kernel`, and is exact at
:math:`\zeta = 0` (no 0/0).

References
----------
.. [1] J. Huang, *Nonlinear Dynamics and Vibration Control of Flexible Systems*, CRC Press, 2023,
   sections 2.4-2.5 (ZV, ZVD, EI, MEI, one- to four-piece smoothers).
.. [2] N. C. Singer, W. P. Seering, "Preshaping command inputs to reduce system vibration",
   J. Dyn. Sys., Meas., Control 112(1):76-82, 1990 (ZV, ZVD).
.. [3] W. Singhose, W. Seering, N. Singer, "Residual vibration reduction using vector diagrams to
   generate shaped inputs", J. Mech. Des. 116(2):654-659, 1994 (EI).
.. [4] W. Singhose, S. Derezinski, N. Singer, "Extra-insensitive input shapers for controlling
   flexible spacecraft", J. Guid. Control Dyn. 19(2):385-391, 1996 (multi-hump EI).
.. [5] X. Xie, J. Huang, Z. Liang, "Vibration reduction for flexible systems by command smoothing",
   Mech. Syst. Signal Process. 39:461-470, 2013 (two-piece and derivative smoothers).
.. [6] Klipper3d/klipper, klippy/extras/shaper_defs.py (MZV input shaper), as used by printer
   firmware; not in Huang (2023).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from functools import lru_cache
from typing import TYPE_CHECKING, Final

import numpy as np
from scipy.optimize import fsolve

from vib_smoother_ros.shaping.kernels import (
    Box,
    Impulses,
    Kernel,
    ShaperDesignError,
    damped_pole,
    residual_vibration,
)

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping

_SLOPE_STEP: Final = 1e-6  # relative step of the central difference for dV/domega


def _check(frequency_hz: float, damping_ratio: float, v_tol: float | None = None) -> None:
    if not (np.isfinite(frequency_hz) and frequency_hz > 0.0):
        raise ShaperDesignError(f'frequency_hz must be positive and finite, got {frequency_hz}')
    if not (np.isfinite(damping_ratio) and 0.0 <= damping_ratio < 1.0):
        raise ShaperDesignError(f'damping_ratio must be in [0, 1), got {damping_ratio}')
    if v_tol is not None and not (0.0 < v_tol < 1.0):
        raise ShaperDesignError(f'vtol must be in (0, 1), got {v_tol}')


def damped_period_s(*, frequency_hz: float, damping_ratio: float = 0.0) -> float:
    r"""Damped period :math:`T_1 = 1/(f\sqrt{1-\zeta^2})` [s]."""
    return 1.0 / (frequency_hz * np.sqrt(1.0 - damping_ratio**2))


def _k(damping_ratio: float) -> float:
    return float(np.exp(-damping_ratio * np.pi / np.sqrt(1.0 - damping_ratio**2)))


def _pole(frequency_hz: float, damping_ratio: float) -> complex:
    return damped_pole(frequency_rad_s=2.0 * np.pi * frequency_hz, damping_ratio=damping_ratio)


def _zv_factor(frequency_hz: float, damping_ratio: float) -> Impulses:
    t1 = damped_period_s(frequency_hz=frequency_hz, damping_ratio=damping_ratio)
    return Impulses((0.0, 0.5 * t1), (1.0, _k(damping_ratio)), _pole(frequency_hz, damping_ratio))


def zv(*, frequency_hz: float, damping_ratio: float = 0.0) -> Kernel:
    r"""Zero-vibration shaper: :math:`A = [1, K]/(1+K)` at :math:`[0, T_1/2]` [1]_ Eq. (2.41)."""
    _check(frequency_hz, damping_ratio)
    return Kernel('zv', (_zv_factor(frequency_hz, damping_ratio),), frequency_hz, damping_ratio)


def zvd(*, frequency_hz: float, damping_ratio: float = 0.0) -> Kernel:
    r"""ZVD shaper :math:`[1, 2K, K^2]/(1+K)^2` at :math:`[0, T_1/2, T_1]` [1]_ Eq. (2.45).

    Held as ZV * ZV, which is the same sequence and keeps its double zero after discretisation.
    """
    _check(frequency_hz, damping_ratio)
    f = _zv_factor(frequency_hz, damping_ratio)
    return Kernel('zvd', (f, f), frequency_hz, damping_ratio)


def mzv(*, frequency_hz: float, damping_ratio: float = 0.0) -> Kernel:
    r"""Klipper's modified ZV (MZV): three impulses at :math:`[0, 3/8, 3/4]\,T_1` [6]_.

    :math:`K = e^{-0.75\zeta\pi/\sqrt{1-\zeta^2}}`, :math:`a_1 = 1 - 1/\sqrt2`,
    :math:`A = [a_1, (\sqrt2 - 1)K, a_1K^2]`; zero vibration at the design frequency with a shorter
    duration than ZVD (0.75 T against T).  Included as the printer-style baseline users of Klipper
    compare against.
    """
    _check(frequency_hz, damping_ratio)
    t1 = damped_period_s(frequency_hz=frequency_hz, damping_ratio=damping_ratio)
    k = float(np.exp(-0.75 * damping_ratio * np.pi / np.sqrt(1.0 - damping_ratio**2)))
    a1 = 1.0 - 1.0 / np.sqrt(2.0)
    imp = Impulses((0.0, 0.375 * t1, 0.75 * t1), (a1, (np.sqrt(2.0) - 1.0) * k, a1 * k * k),
                   _pole(frequency_hz, damping_ratio))
    return Kernel('mzv', (imp,), frequency_hz, damping_ratio)


def _slope(fn: Callable[[float], float], x: float) -> float:
    h = _SLOPE_STEP * x
    return (fn(x + h) - fn(x - h)) / (2.0 * h)


def _solve(equations: Callable[[np.ndarray], list[float]], guess: list[float], what: str
           ) -> np.ndarray:
    sol, _info, _ier, msg = fsolve(equations, guess, full_output=True, xtol=1e-12)
    if max(abs(r) for r in equations(sol)) > 1e-8:
        raise ShaperDesignError(f'{what}: the design equations did not converge ({msg.strip()})')
    return np.asarray(sol, dtype=np.float64)


# EI curve fit of Singhose et al. [3], as printed in [1] Eqs. (2.49)-(2.51).
_EI_A1: Final = (0.2497, 0.2496, 0.8001, 1.233, 0.4960, 3.173)
_EI_A3: Final = (0.2515, 0.2147, -0.8325, 1.4158, 0.8518, -4.901)
_EI_T2: Final = (0.5, 0.4616, 4.262, 1.756, 8.578, -108.6, 337.0)


@lru_cache(maxsize=256)
def _ei_normalised(v_tol: float, damping_ratio: float) -> tuple[float, float, float]:
    """EI amplitudes ``(A1, A3)`` and ``t2/T1`` for a 1 Hz design, exact at the design point."""
    v, z = v_tol, damping_ratio
    if z == 0.0:
        return (1.0 + v) / 4.0, (1.0 + v) / 4.0, 0.5
    c = _EI_T2
    t2 = c[0] + c[1] * v * z + c[2] * v * z**2 + c[3] * v * z**3 + v**2 * (
        c[4] * z + c[5] * z**2 + c[6] * z**3)
    c1, c3 = _EI_A1, _EI_A3
    a1 = c1[0] + c1[1] * v + c1[2] * z + c1[3] * v * z + c1[4] * z**2 + c1[5] * v * z**2
    a3 = c3[0] + c3[1] * v + c3[2] * z + c3[3] * v * z + c3[4] * z**2 + c3[5] * v * z**2
    t1 = damped_period_s(frequency_hz=1.0, damping_ratio=z)
    pole = _pole(1.0, z)

    def kernel(x: np.ndarray) -> Kernel:
        imp = Impulses((0.0, t2 * t1, t1), (x[0], 1.0 - x[0] - x[1], x[1]), pole)
        return Kernel('ei', (imp,), 1.0, z)

    def eqs(x: np.ndarray) -> list[float]:
        k = kernel(x)

        def v_at(f: float) -> float:
            return float(residual_vibration(k, frequency_hz=f, damping_ratio=z))
        return [v_at(1.0) - v, _slope(v_at, 1.0)]

    a1, a3 = _solve(eqs, [a1, a3], f'EI (vtol={v}, damping={z})')
    return float(a1), float(a3), float(t2)


def ei(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05) -> Kernel:
    r"""Extra-insensitive shaper: three impulses at :math:`[0, t_2, T_1]` with :math:`V = V_{tol}`.

    At :math:`\zeta = 0`, :math:`A = [(1+V)/4, (1-V)/2, (1+V)/4]` at :math:`[0, T/2, T]` ([1]_
    Eq. 2.52).  For :math:`\zeta > 0`, :math:`t_2` comes from the curve fit (2.51) and
    :math:`A_1, A_3` start from the fits (2.49)-(2.50) and are refined so that
    :math:`V(\omega_m) = V_{tol}` with zero slope exactly (the fits alone give 0.0493-0.0506).
    """
    _check(frequency_hz, damping_ratio, v_tol)
    a1, a3, t2 = _ei_normalised(v_tol, damping_ratio)
    t1 = damped_period_s(frequency_hz=frequency_hz, damping_ratio=damping_ratio)
    imp = Impulses((0.0, t2 * t1, t1), (a1, 1.0 - a1 - a3, a3), _pole(frequency_hz, damping_ratio))
    return Kernel('ei', (imp,), frequency_hz, damping_ratio, {'v_tol': v_tol})


def _hump_ei(name: str, frequency_hz: float, damping_ratio: float, v_tol: float,
             amplitudes: tuple[float, ...]) -> Kernel:
    _check(frequency_hz, damping_ratio, v_tol)
    t1 = damped_period_s(frequency_hz=frequency_hz, damping_ratio=damping_ratio)
    times = tuple(0.5 * t1 * i for i in range(len(amplitudes)))
    imp = Impulses(times, amplitudes, _pole(frequency_hz, damping_ratio))
    return Kernel(name, (imp,), frequency_hz, damping_ratio, {'v_tol': v_tol})


def two_hump_ei(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05) -> Kernel:
    r"""Two-hump EI shaper: four impulses :math:`T_1/2` apart, humps of height :math:`V_{tol}`.

    Undamped closed form of Singhose et al. [4]_: :math:`X = (V^2(\sqrt{1-V^2}+1))^{1/3}`,
    :math:`A_1 = (3X^2 + 2X + 3V^2)/(16X)`, :math:`A = [A_1, (1/2-A_1)K, (1/2-A_1)K^2, A_1K^3]`;
    damping enters through :math:`K` as in Klipper's shaper definitions.
    """
    k = _k(damping_ratio)
    v2 = v_tol * v_tol
    x = (v2 * (np.sqrt(1.0 - v2) + 1.0)) ** (1.0 / 3.0)
    a1 = (3.0 * x * x + 2.0 * x + 3.0 * v2) / (16.0 * x)
    a2 = (0.5 - a1) * k
    return _hump_ei('two-hump-ei', frequency_hz, damping_ratio, v_tol,
                    (a1, a2, a2 * k, a1 * k**3))


def three_hump_ei(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05
                  ) -> Kernel:
    r"""Three-hump EI shaper: five impulses :math:`T_1/2` apart [4]_.

    :math:`A_1 = (1 + 3V + 2\sqrt{2V(V+1)})/16`, :math:`A_2 = (1-V)K/4`,
    :math:`A_3 = ((1+V)/2 - 2A_1)K^2`, :math:`A_4 = A_2K^2`, :math:`A_5 = A_1K^4`.
    """
    k = _k(damping_ratio)
    a1 = (1.0 + 3.0 * v_tol + 2.0 * np.sqrt(2.0 * (v_tol + 1.0) * v_tol)) / 16.0
    a2 = 0.25 * (1.0 - v_tol) * k
    a3 = (0.5 * (1.0 + v_tol) - 2.0 * a1) * k * k
    return _hump_ei('three-hump-ei', frequency_hz, damping_ratio, v_tol,
                    (a1, a2, a3, a2 * k * k, a1 * k**4))


def _vtol_pair(kernel_of: Callable[[float, float], Kernel], v_tol: float, damping_ratio: float,
               guess: tuple[float, float], what: str) -> tuple[float, float]:
    """Solve multipliers ``(p, q)`` so that V(1 Hz) = v_tol with zero slope, p > 1 > q.

    Damped designs are reached by continuation in the damping ratio from the undamped solution.
    """
    if damping_ratio > 0.0:
        z_prev = max(0.0, damping_ratio - 0.02)
        guess = _vtol_pair(kernel_of, v_tol, z_prev, guess, what)

    def eqs(x: np.ndarray) -> list[float]:
        k = kernel_of(float(x[0]), float(x[1]))

        def v_at(f: float) -> float:
            return float(residual_vibration(k, frequency_hz=f, damping_ratio=damping_ratio))
        return [v_at(1.0) - v_tol, _slope(v_at, 1.0)]

    p, q = _solve(eqs, list(guess), what)
    if not p > 1.0 > q > 0.0:
        raise ShaperDesignError(f'{what}: no solution with p > 1 > q (got p={p:.4f}, q={q:.4f})')
    return float(p), float(q)


def _guess(v_tol: float, hi: tuple[float, float]) -> tuple[float, float]:
    """Start for the (p, q) solvers: interpolates from p = q = 1 at vtol = 0 (theory.md 6.1)."""
    s = np.sqrt(v_tol / 0.05)
    return 1.0 + (hi[0] - 1.0) * s, 1.0 - (1.0 - hi[1]) * s


@lru_cache(maxsize=64)
def mei_multipliers(v_tol: float) -> tuple[float, float]:
    """Frequency multipliers ``(p, q)`` of the MEI shaper; (1.14295, 0.85844) for 5 %.

    Solved undamped (V(omega_m) = vtol, zero slope).  With damping the damped ZV factors keep
    their exact zeros at p*omega and q*omega; a damped V = vtol solution stops existing near
    zeta = 0.06, so the undamped multipliers are used for every damping ratio.
    """

    def kernel_of(p: float, q: float) -> Kernel:
        return Kernel('mei', (_zv_factor(p, 0.0), _zv_factor(q, 0.0)), 1.0, 0.0)
    return _vtol_pair(kernel_of, v_tol, 0.0, _guess(v_tol, (1.1429, 0.8584)),
                      f'MEI (vtol={v_tol})')


def mei(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05) -> Kernel:
    r"""Modified EI shaper :math:`ZV(p\omega) * ZV(q\omega)` ([1]_ Eqs. 2.53-2.57).

    The book leaves :math:`p > 1 > q` free; here they are solved so that the undamped
    :math:`V(\omega_m) = V_{tol}` with zero slope (theory.md section 4.2: p = 1.1429, q = 0.8584).
    """
    _check(frequency_hz, damping_ratio, v_tol)
    p, q = mei_multipliers(v_tol)
    factors = (_zv_factor(p * frequency_hz, damping_ratio), _zv_factor(q * frequency_hz,
                                                                       damping_ratio))
    return Kernel('mei', factors, frequency_hz, damping_ratio, {'v_tol': v_tol, 'p': p, 'q': q})


def _box(frequency_hz: float, damping_ratio: float, k: float = 1.0) -> Box:
    r"""Box :math:`B_k`: length :math:`T_1/k`, weight :math:`e^{-k\zeta\omega\tau}`.

    Its zero sits at the damped pole of frequency :math:`k\omega` (theory.md section 4.6).
    """
    t1 = damped_period_s(frequency_hz=frequency_hz, damping_ratio=damping_ratio)
    return Box(t1 / k, k * damping_ratio * 2.0 * np.pi * frequency_hz)


def one_piece(*, frequency_hz: float, damping_ratio: float = 0.0) -> Kernel:
    r"""One-piece smoother :math:`s_1 = u_1 e^{-\zeta\omega\tau}` on :math:`[0, T_1]` ([1]_ 2.62-2.66).

    :math:`u_1 = \zeta\omega/(1-M_1)`, :math:`M_1 = e^{-2\pi\zeta/\sqrt{1-\zeta^2}}`; duration :math:`T_1`.
    """
    _check(frequency_hz, damping_ratio)
    return Kernel('one-piece', (_box(frequency_hz, damping_ratio),), frequency_hz, damping_ratio)


def two_piece(*, frequency_hz: float, damping_ratio: float = 0.0, derivatives: int = 1) -> Kernel:
    r"""Two-piece smoother and its n-th-derivative family :math:`s_{nD} = B_1^{*(n+1)}` [5]_.

    ``derivatives=1`` is the two-piece smoother (2.71)-(2.74), duration :math:`2T_1`;
    ``derivatives=n`` is the book's s_nD (2.77)-(2.78), duration :math:`(n+1)T_1`.
    """
    _check(frequency_hz, damping_ratio)
    if not (isinstance(derivatives, int) and 1 <= derivatives <= 8):
        raise ShaperDesignError(f'derivatives must be an integer in [1, 8], got {derivatives}')
    box = _box(frequency_hz, damping_ratio)
    return Kernel('two-piece', (box,) * (derivatives + 1), frequency_hz, damping_ratio,
                  {'derivatives': derivatives})


@lru_cache(maxsize=256)
def three_piece_multipliers(v_tol: float, damping_ratio: float) -> tuple[float, float]:
    r"""Zero-frequency multipliers ``(P, R)`` of the three-piece smoother, :math:`P > 1 > R`.

    Solves :math:`V(\omega_m) = V_{tol}` and :math:`\partial V/\partial\omega(\omega_m) = 0` for
    :math:`B_P * B_R`.  The book prints r = 0.7545, p = 1.2277 for 5 %; its own numbers hold only
    with box lengths :math:`pT_1, rT_1`, i.e. :math:`P = 1/r = 1.3253`, :math:`R = 1/p = 0.8145`
    (theory.md section 4.5.4, erratum).
    """

    def kernel_of(p: float, r: float) -> Kernel:
        return Kernel('three-piece', (_box(1.0, damping_ratio, p), _box(1.0, damping_ratio, r)),
                      1.0, damping_ratio)
    return _vtol_pair(kernel_of, v_tol, damping_ratio, _guess(v_tol, (1.3253, 0.8145)),
                      f'three-piece (vtol={v_tol}, damping={damping_ratio})')


def three_piece(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05) -> Kernel:
    r"""Three-piece smoother :math:`B_P * B_R` with :math:`V(\omega_m) = V_{tol}` ([1]_ 2.79-2.89).

    Duration :math:`(1/P + 1/R)T_1` = 1.9822 :math:`T_1` for 5 %, undamped.
    """
    _check(frequency_hz, damping_ratio, v_tol)
    p, r = three_piece_multipliers(v_tol, damping_ratio)
    factors = (_box(frequency_hz, damping_ratio, p), _box(frequency_hz, damping_ratio, r))
    return Kernel('three-piece', factors, frequency_hz, damping_ratio,
                  {'v_tol': v_tol, 'P': p, 'R': r})


def four_piece(*, frequency_hz: float, damping_ratio: float = 0.0) -> Kernel:
    r"""Four-piece smoother :math:`B_1 * B_2 * B_2` (theory.md 4.5.5, reconstruction H1).

    Zero at :math:`\omega_m`, zero and zero slope at :math:`2\omega_m`; four pieces of
    :math:`T_1/2`, duration :math:`2T_1`.  The book's printed formula is truncated in the source;
    this is the reconstruction that meets every stated constraint.
    """
    _check(frequency_hz, damping_ratio)
    b2 = _box(frequency_hz, damping_ratio, 2.0)
    return Kernel('four-piece', (_box(frequency_hz, damping_ratio), b2, b2), frequency_hz,
                  damping_ratio)


def duffing_frequency_hz(*, frequency_hz: float, epsilon: float, amplitude: float) -> float:
    r"""Backbone frequency of a Duffing oscillator :math:`\omega_0(1 + \tfrac38\varepsilon a^2)` [Hz].

    For :math:`\ddot x + \omega_0^2 x + \varepsilon\omega_0^2 x^3 = 0` (Huang 2023, Eq. 1.73/1.91).
    """
    return frequency_hz * (1.0 + 0.375 * epsilon * amplitude * amplitude)


def duffing(*, frequency_hz: float, epsilon: float, amplitude: float,
            damping_ratio: float = 0.0) -> Kernel:
    r"""Smoother for a Duffing oscillator whose frequency moves with amplitude.

    :math:`B_1(\omega_0) * B_1(\omega(a))`: one box zeroes the small-amplitude frequency
    :math:`\omega_0`, the other the backbone frequency at the expected amplitude, so the residual
    stays small for every amplitude in between (theory.md 4.5.6, option b).  At :math:`a = 0` it is
    the two-piece smoother.
    """
    _check(frequency_hz, damping_ratio)
    f_nl = duffing_frequency_hz(frequency_hz=frequency_hz, epsilon=epsilon, amplitude=amplitude)
    _check(f_nl, damping_ratio)
    factors = (_box(frequency_hz, damping_ratio), _box(f_nl, damping_ratio))
    return Kernel('duffing', factors, frequency_hz, damping_ratio,
                  {'epsilon': epsilon, 'amplitude': amplitude, 'frequency_nl_hz': f_nl})


def identity() -> Kernel:
    """The explicit identity shaper (``'none'``): one unit impulse at 0."""
    return Kernel('none', (Impulses((0.0,), (1.0,), 0j),), 1.0, 0.0)


class ShaperType(StrEnum):
    """Names of the shapers and smoothers, as used on the command line and in parameters."""

    NONE = 'none'
    ZV = 'zv'
    ZVD = 'zvd'
    MZV = 'mzv'
    EI = 'ei'
    MEI = 'mei'
    TWO_HUMP_EI = 'two-hump-ei'
    THREE_HUMP_EI = 'three-hump-ei'
    ONE_PIECE = 'one-piece'
    TWO_PIECE = 'two-piece'
    THREE_PIECE = 'three-piece'
    FOUR_PIECE = 'four-piece'


@dataclass(frozen=True, slots=True)
class ShaperSpec:
    """Registry entry: what a shaper needs and what it promises at its design point."""

    uses_vtol: bool
    smoother: bool
    design_v: str  # 'zero' or 'vtol': V at the design point
    reference: str


SHAPERS: Final[Mapping[ShaperType, ShaperSpec]] = {
    ShaperType.NONE: ShaperSpec(uses_vtol=False, smoother=False, design_v='none', reference='-'),
    ShaperType.ZV: ShaperSpec(False, False, 'zero', 'Singer & Seering 1990; Huang 2.4.1'),
    ShaperType.ZVD: ShaperSpec(False, False, 'zero', 'Singer & Seering 1990; Huang 2.4.2'),
    ShaperType.MZV: ShaperSpec(False, False, 'zero', "Klipper's shaper_defs (MZV)"),
    ShaperType.EI: ShaperSpec(True, False, 'vtol', 'Singhose et al. 1994; Huang 2.4.3'),
    ShaperType.MEI: ShaperSpec(True, False, 'vtol', 'Huang 2.4.4'),
    ShaperType.TWO_HUMP_EI: ShaperSpec(True, False, 'zero', 'Singhose et al. 1996'),
    ShaperType.THREE_HUMP_EI: ShaperSpec(True, False, 'vtol', 'Singhose et al. 1996'),
    ShaperType.ONE_PIECE: ShaperSpec(False, True, 'zero', 'Huang 2.5.1'),
    ShaperType.TWO_PIECE: ShaperSpec(False, True, 'zero', 'Xie, Huang & Liang 2013; Huang 2.5.2'),
    ShaperType.THREE_PIECE: ShaperSpec(True, True, 'vtol', 'Huang 2.5.3 (erratum: theory.md 4.5.4)'),
    ShaperType.FOUR_PIECE: ShaperSpec(False, True, 'zero', 'Huang 2.5.4 (reconstruction H1)'),
}


def design(shaper: str, *, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05,
           derivatives: int = 1) -> Kernel:
    """Design any registered shaper by name.

    Raises
    ------
    ShaperDesignError
        For an unknown name or invalid arguments (the message names the argument and its value).
    """
    try:
        kind = ShaperType(shaper)
    except ValueError:
        names = ', '.join(t.value for t in ShaperType)
        raise ShaperDesignError(f'unknown shaper {shaper!r}; valid: {names}') from None
    if kind is ShaperType.NONE:
        return identity()
    common = {'frequency_hz': frequency_hz, 'damping_ratio': damping_ratio}
    if kind is ShaperType.TWO_PIECE:
        return two_piece(**common, derivatives=derivatives)
    if SHAPERS[kind].uses_vtol:
        fn_v: dict[ShaperType, Callable[..., Kernel]] = {
            ShaperType.EI: ei, ShaperType.MEI: mei, ShaperType.TWO_HUMP_EI: two_hump_ei,
            ShaperType.THREE_HUMP_EI: three_hump_ei, ShaperType.THREE_PIECE: three_piece}
        return fn_v[kind](**common, v_tol=v_tol)
    fn: dict[ShaperType, Callable[..., Kernel]] = {
        ShaperType.ZV: zv, ShaperType.ZVD: zvd, ShaperType.MZV: mzv, ShaperType.ONE_PIECE: one_piece,
        ShaperType.FOUR_PIECE: four_piece}
    return fn[kind](**common)
