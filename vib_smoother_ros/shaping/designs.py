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
.. [6] Klipper3d/klipper, klippy/extras/shaper_defs.py (the MZV shaper and the damped curve fits
   of the two- and three-hump EI shapers, used here as numbers), as used by printer firmware;
   not in Huang (2023).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Final

import numpy as np

# scipy.optimize (0.6 s to import) is imported where it solves: the smoothers and the closed-form
# shapers never need it.  A runner whose design may change live calls load_solvers() first.
from vib_smoother_ros.shaping.kernels import (
    Box,
    Impulses,
    Kernel,
    ShaperDesignError,
    damped_pole,
    residual_vibration,
)

if TYPE_CHECKING:
    from collections.abc import Callable

_SLOPE_STEP: Final = 1e-6  # relative step of the central difference for dV/domega
DERIVATIVES: Final = (1, 8)  # orders of the two-piece family this package designs (s2 .. s8D)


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


def load_solvers() -> None:
    """Import the solvers now (scipy.optimize): a runner whose configuration may change live
    (:class:`~vib_smoother_ros.engine.driver.Driver`) calls this when it is built, so that neither
    a tick nor a parameter callback stalls 0.6 s on the import (the first EI design, the first
    frequency fit)."""
    import scipy.optimize  # noqa: F401


def _solve(equations: Callable[[np.ndarray], list[float]], guess: list[float], what: str
           ) -> np.ndarray:
    from scipy.optimize import fsolve

    sol, _info, _ier, msg = fsolve(equations, guess, full_output=True, xtol=1e-12)
    if max(abs(r) for r in equations(sol)) > 1e-8:
        raise ShaperDesignError(f'{what}: the design equations did not converge ({msg.strip()})')
    return np.asarray(sol, dtype=np.float64)


# --- the EI family --------------------------------------------------------------------------
# Reference curve fits at the design damping ratio z (Vtol = 5 % for the multi-hump shapers):
# EI as printed in [1] Eqs. (2.49)-(2.51) (Singhose's fit, t3 = T_d); two- and three-hump EI as
# the damped fits tabulated in Klipper's shaper definitions [6] (rows c0 + c1 z + c2 z^2 + c3 z^3,
# times in undamped periods).  The designs below start from them and are never less insensitive
# over the fit's own 5 % band (docs/theory.md 2.3).
_EI_A1: Final = (0.2497, 0.2496, 0.8001, 1.233, 0.4960, 3.173)
_EI_A3: Final = (0.2515, 0.2147, -0.8325, 1.4158, 0.8518, -4.901)
_EI_T2: Final = (0.5, 0.4616, 4.262, 1.756, 8.578, -108.6, 337.0)
_HUMP_FITS: Final = {
    'two-hump-ei': (
        ((0.0, 0.0, 0.0, 0.0), (0.49890, 0.16270, -0.54262, 6.16180),
         (0.99748, 0.18382, -1.58270, 8.17120), (1.49920, -0.09297, -0.28338, 1.85710)),
        ((0.16054, 0.76699, 2.26560, -1.22750), (0.33911, 0.45081, -2.58080, 1.73650),
         (0.34089, -0.61533, -0.68765, 0.42261), (0.15997, -0.60246, 1.00280, -0.93145))),
    'three-hump-ei': (
        ((0.0, 0.0, 0.0, 0.0), (0.49974, 0.23834, 0.44559, 12.4720),
         (0.99849, 0.29808, -2.36460, 23.3990), (1.49870, 0.10306, -2.01390, 17.0320),
         (1.99960, -0.28231, 0.61536, 5.40450)),
        ((0.11275, 0.76632, 3.29160, -1.44380), (0.23698, 0.61164, -2.57850, 4.85220),
         (0.30008, -0.19062, -2.14560, 0.13744), (0.23775, -0.73297, 0.46885, -2.08650),
         (0.11244, -0.45439, 0.96382, -1.46000))),
}
EI_MAX_DAMPING: Final = {'ei': 0.4, 'two-hump-ei': 0.3, 'three-hump-ei': 0.2}
_BAND_GRID: Final = np.arange(0.2, 3.0, 1e-4)


def reference_fit(name: str, v_tol: float, damping_ratio: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes (sum 1) and times [s] at 1 Hz of the reference curve fit of an EI-type shaper.

    Raises
    ------
    ShaperDesignError
        For a multi-hump shaper with damping at a Vtol other than 5 % (its fit is for 5 %).
    """
    z, v = damping_ratio, v_tol
    t_d = damped_period_s(frequency_hz=1.0, damping_ratio=z)
    if name == 'ei':
        c = _EI_T2
        t2 = c[0] + c[1] * v * z + c[2] * v * z**2 + c[3] * v * z**3 + v**2 * (
            c[4] * z + c[5] * z**2 + c[6] * z**3)
        c1, c3 = _EI_A1, _EI_A3
        a1 = c1[0] + c1[1] * v + c1[2] * z + c1[3] * v * z + c1[4] * z**2 + c1[5] * v * z**2
        a3 = c3[0] + c3[1] * v + c3[2] * z + c3[3] * v * z + c3[4] * z**2 + c3[5] * v * z**2
        return np.array([a1, 1.0 - a1 - a3, a3]), np.array([0.0, t2 * t_d, t_d])
    if abs(v - 0.05) > 1e-12:
        raise ShaperDesignError(f'{name} with damping needs vtol = 0.05 (its reference fit); '
                                f'got vtol = {v}')
    times, amps = _HUMP_FITS[name]
    t = np.array([np.polyval(row[::-1], z) for row in times])
    a = np.array([np.polyval(row[::-1], z) for row in amps])
    return a / a.sum(), t


def _w(a: np.ndarray, t: np.ndarray, z: float, r: np.ndarray, deriv: bool = False
       ) -> tuple[np.ndarray, np.ndarray]:
    r"""Residual-vibration phasor :math:`W(r)` at :math:`\omega = 2\pi r` (|W| = V), and dW/dr."""
    w = 2.0 * np.pi * np.atleast_1d(r)[:, None]
    k = -z * (t[-1] - t) + 1j * np.sqrt(1.0 - z * z) * t
    e = a * np.exp(w * k)
    return e.sum(axis=1), ((e * 2.0 * np.pi * k).sum(axis=1) if deriv else e.sum(axis=1))


def _fit_band(a: np.ndarray, t: np.ndarray, z: float, v_tol: float
              ) -> tuple[float, float, np.ndarray, np.ndarray]:
    """The fit's Vtol band [lo, hi] around 1, and its interior minima and maxima (start guesses)."""
    r = _BAND_GRID
    v = np.abs(_w(a, t, z, r)[0])
    i = int(np.argmin(np.abs(r - 1.0)))
    lo_i, hi_i = i, i
    while lo_i > 0 and v[lo_i - 1] <= 1.15 * v_tol:  # the fits overshoot Vtol a little
        lo_i -= 1
    while hi_i + 1 < r.size and v[hi_i + 1] <= 1.15 * v_tol:
        hi_i += 1
    inside = lo_i + np.flatnonzero(v[lo_i:hi_i + 1] <= v_tol)
    if lo_i == 0 or hi_i + 1 >= r.size or inside.size == 0:
        raise ShaperDesignError('the reference fit has no bounded band at this damping')
    ia, ib = int(inside[0]), int(inside[-1])

    def edge(x: float) -> float:
        return float(np.abs(_w(a, t, z, np.array([x]))[0][0])) - v_tol

    from scipy.optimize import brentq

    lo = float(brentq(edge, r[ia - 1], r[ia], xtol=1e-14))
    hi = float(brentq(edge, r[ib], r[ib + 1], xtol=1e-14))
    j = np.arange(ia + 1, ib)
    zeros = r[j[(v[j] < v[j - 1]) & (v[j] < v[j + 1])]]
    humps = r[j[(v[j] > v[j - 1]) & (v[j] > v[j + 1])]]
    return lo, hi, zeros, humps


@lru_cache(maxsize=128)
def ei_family_design(name: str, v_tol: float, damping_ratio: float
                     ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    r"""Amplitudes and times [s] at 1 Hz of a damped EI-type shaper: band-pinned equiripple.

    Starting from the reference fit, solve for impulses whose vibration is exactly zero at the
    n-1 zeros and rises to one common level :math:`s` at each of the n-2 humps (with zero slope)
    and at both edges of the fit's :math:`V_{tol}` band; the level is an unknown, so over that
    band the design is equiripple, never above the fit's own peak (docs/theory.md 2.3).

    Raises
    ------
    ShaperDesignError
        Above the shaper's damping limit, or when the solve fails.
    """
    z_max = EI_MAX_DAMPING[name]
    if damping_ratio > z_max:
        raise ShaperDesignError(f'{name} accepts damping up to {z_max}, got {damping_ratio}')
    a0, t0 = reference_fit(name, v_tol, damping_ratio)
    lo, hi, zeros, humps = _fit_band(a0, t0, damping_ratio, v_tol)
    n = a0.size
    if zeros.size != n - 1 or humps.size != n - 2:
        raise ShaperDesignError(f'{name} at damping {damping_ratio}: the reference fit has an '
                                'unexpected shape')
    z = damping_ratio

    def split(x: np.ndarray) -> tuple[np.ndarray, ...]:
        amps = np.r_[1.0 - x[:n - 1].sum(), x[:n - 1]]
        times = np.r_[0.0, x[n - 1:2 * n - 2]]
        return amps, times, x[2 * n - 2:3 * n - 3], x[3 * n - 3:4 * n - 5], x[-1:]

    def residuals(x: np.ndarray) -> np.ndarray:
        amps, times, rz, rh, level = split(x)
        w0 = _w(amps, times, z, rz)[0]
        wh, dh = _w(amps, times, z, rh, deriv=True)
        we = _w(amps, times, z, np.array([lo, hi]))[0]
        s2 = level[0] ** 2
        return np.r_[w0.real, w0.imag, (np.abs(wh) ** 2 - s2) / v_tol,
                     (np.conj(wh) * dh).real / v_tol, (np.abs(we) ** 2 - s2) / v_tol]

    from scipy.optimize import least_squares

    sol = least_squares(residuals, np.r_[a0[1:], t0[1:], zeros, humps, v_tol], method='lm',
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    amps, times, _, _, level = split(sol.x)
    r = np.linspace(lo, hi, 2001)
    peak = float(np.abs(_w(amps, times, z, r)[0]).max())
    if not (np.abs(residuals(sol.x)).max() < 1e-9 and np.all(amps > 0.0)
            and np.all(np.diff(times) > 0.0) and peak <= level[0] * (1.0 + 1e-6)):
        raise ShaperDesignError(f'{name} at damping {damping_ratio}: the design did not converge')
    return tuple(map(float, amps)), tuple(map(float, times))


def _ei_kernel(name: str, frequency_hz: float, damping_ratio: float, v_tol: float,
               amplitudes: tuple[float, ...] | None) -> Kernel:
    """An EI-type kernel: the undamped closed form when given, else the damped design."""
    _check(frequency_hz, damping_ratio, v_tol)
    t1 = damped_period_s(frequency_hz=frequency_hz, damping_ratio=damping_ratio)
    closed = damping_ratio == 0.0 and (name == 'ei' or abs(v_tol - 0.05) > 1e-12)
    if closed and amplitudes is not None:
        times = tuple(0.5 * t1 * i for i in range(len(amplitudes)))
    else:
        try:
            amplitudes, unit_times = ei_family_design(name, v_tol, damping_ratio)
        except ShaperDesignError as err:
            raise ShaperDesignError(
                f'{name} at damping {damping_ratio:g} and vtol {v_tol:g}: {err} (a damped EI '
                'pins the band of the reference fit, made for vtol 0.05; use vtol 0.05, or '
                'damping 0)') from None
        times = tuple(x / frequency_hz for x in unit_times)
    imp = Impulses(times, amplitudes, _pole(frequency_hz, damping_ratio))
    return Kernel(name, (imp,), frequency_hz, damping_ratio, {'v_tol': v_tol})


def ei(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05) -> Kernel:
    r"""Extra-insensitive shaper: three impulses with :math:`V = V_{tol}` at the design point.

    Undamped, :math:`A = [(1+V)/4, (1-V)/2, (1+V)/4]` at :math:`[0, T/2, T]` ([1]_ Eq. 2.52).
    Damped (up to :math:`\zeta = 0.4` at :math:`V_{tol} = 5\,\%`; the fit has no band for most
    other Vtol): the band-pinned equiripple design from Singhose's fit
    ([1]_ Eqs. 2.49-2.51; :func:`ei_family_design`).
    """
    v = v_tol
    return _ei_kernel('ei', frequency_hz, damping_ratio, v,
                      ((1.0 + v) / 4.0, (1.0 - v) / 2.0, (1.0 + v) / 4.0))


def two_hump_ei(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05) -> Kernel:
    r"""Two-hump EI shaper: four impulses, two humps of height :math:`V_{tol}` [4]_.

    Undamped closed form: :math:`X = (V^2(\sqrt{1-V^2}+1))^{1/3}`,
    :math:`A_1 = (3X^2 + 2X + 3V^2)/(16X)`, :math:`A = [A_1, 1/2-A_1, 1/2-A_1, A_1]` at
    :math:`T/2` spacing, for Vtol other than 5 %; at 5 % (up to damping 0.3):
    :func:`ei_family_design`.
    """
    v2 = v_tol * v_tol
    x = (v2 * (np.sqrt(1.0 - v2) + 1.0)) ** (1.0 / 3.0)
    a1 = float((3.0 * x * x + 2.0 * x + 3.0 * v2) / (16.0 * x))
    return _ei_kernel('two-hump-ei', frequency_hz, damping_ratio, v_tol,
                      (a1, 0.5 - a1, 0.5 - a1, a1))


def three_hump_ei(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05
                  ) -> Kernel:
    r"""Three-hump EI shaper: five impulses, three humps of height :math:`V_{tol}` [4]_.

    Undamped: :math:`A_1 = (1 + 3V + 2\sqrt{2V(V+1)})/16`, :math:`A_2 = (1-V)/4`,
    :math:`A_3 = (1+V)/2 - 2A_1`, symmetric, :math:`T/2` apart, for Vtol other than 5 %; at 5 %
    (up to damping 0.2): :func:`ei_family_design`.
    """
    v = v_tol
    a1 = float((1.0 + 3.0 * v + 2.0 * np.sqrt(2.0 * (v + 1.0) * v)) / 16.0)
    a2 = 0.25 * (1.0 - v)
    return _ei_kernel('three-hump-ei', frequency_hz, damping_ratio, v_tol,
                      (a1, a2, 0.5 * (1.0 + v) - 2.0 * a1, a2, a1))


def _vtol_pair(kernel_of: Callable[[float, float, float], Kernel], v_tol: float,
               damping_ratio: float, guess: tuple[float, float], what: str
               ) -> tuple[float, float]:
    """Solve multipliers ``(p, q)`` so that V(1 Hz) = v_tol with zero slope, p > 1 > q.

    ``kernel_of(p, q, damping)`` builds the 1 Hz kernel.  Damped designs are reached by
    continuation in steps of 0.02 from the undamped solution.
    """
    z = 0.0
    while True:
        z = min(round(z + 0.02, 10), damping_ratio) if z or damping_ratio else 0.0

        def eqs(x: np.ndarray, z: float = z) -> list[float]:
            k = kernel_of(float(x[0]), float(x[1]), z)

            def v_at(f: float) -> float:
                return float(residual_vibration(k, frequency_hz=f, damping_ratio=z))
            return [v_at(1.0) - v_tol, _slope(v_at, 1.0)]

        p, q = _solve(eqs, list(guess), f'{what} at damping {z:.3g}')
        if not p > 1.0 > q > 0.0:
            raise ShaperDesignError(f'{what}: no solution with p > 1 > q (got p={p:.4f}, '
                                    f'q={q:.4f})')
        guess = (float(p), float(q))
        if z >= damping_ratio:
            return guess


def _guess(v_tol: float, hi: tuple[float, float]) -> tuple[float, float]:
    """Start for the (p, q) solvers: interpolates from p = q = 1 at vtol = 0 (docs/theory.md 2.2)."""
    s = np.sqrt(v_tol / 0.05)
    return 1.0 + (hi[0] - 1.0) * s, 1.0 - (1.0 - hi[1]) * s


@lru_cache(maxsize=64)
def mei_multipliers(v_tol: float) -> tuple[float, float]:
    """Frequency multipliers ``(p, q)`` of the MEI shaper; (1.14295, 0.85844) for 5 %.

    Solved undamped (V(omega_m) = vtol, zero slope).  With damping the damped ZV factors keep
    their exact zeros at p*omega and q*omega; a damped V = vtol solution stops existing near
    zeta = 0.06, so the undamped multipliers are used for every damping ratio.
    """

    def kernel_of(p: float, q: float, _z: float) -> Kernel:
        return Kernel('mei', (_zv_factor(p, 0.0), _zv_factor(q, 0.0)), 1.0, 0.0)
    return _vtol_pair(kernel_of, v_tol, 0.0, _guess(v_tol, (1.1429, 0.8584)),
                      f'MEI (vtol={v_tol})')


def mei(*, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05) -> Kernel:
    r"""Modified EI shaper :math:`ZV(p\omega) * ZV(q\omega)` ([1]_ Eqs. 2.53-2.57).

    The book leaves :math:`p > 1 > q` free; here they are solved so that the undamped
    :math:`V(\omega_m) = V_{tol}` with zero slope (docs/theory.md 2.2: p = 1.1429, q = 0.8584).
    """
    _check(frequency_hz, damping_ratio, v_tol)
    p, q = mei_multipliers(v_tol)
    factors = (_zv_factor(p * frequency_hz, damping_ratio), _zv_factor(q * frequency_hz,
                                                                       damping_ratio))
    return Kernel('mei', factors, frequency_hz, damping_ratio, {'v_tol': v_tol, 'p': p, 'q': q})


def _box(frequency_hz: float, damping_ratio: float, k: float = 1.0) -> Box:
    r"""Box :math:`B_k`: length :math:`T_1/k`, weight :math:`e^{-k\zeta\omega\tau}`.

    Its zero sits at the damped pole of frequency :math:`k\omega` (docs/theory.md 3.1).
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
    lo, hi = DERIVATIVES
    if not (isinstance(derivatives, int) and lo <= derivatives <= hi):
        raise ShaperDesignError(f'derivatives must be an integer in [{lo}, {hi}], got {derivatives}')
    box = _box(frequency_hz, damping_ratio)
    return Kernel('two-piece', (box,) * (derivatives + 1), frequency_hz, damping_ratio,
                  {'derivatives': derivatives})


@lru_cache(maxsize=256)
def three_piece_multipliers(v_tol: float, damping_ratio: float) -> tuple[float, float]:
    r"""Zero-frequency multipliers ``(P, R)`` of the three-piece smoother, :math:`P > 1 > R`.

    Solves :math:`V(\omega_m) = V_{tol}` and :math:`\partial V/\partial\omega(\omega_m) = 0` for
    :math:`B_P * B_R`.  The book prints r = 0.7545, p = 1.2277 for 5 %; its own numbers hold only
    with box lengths :math:`pT_1, rT_1`, i.e. :math:`P = 1/r = 1.3253`, :math:`R = 1/p = 0.8145`
    (docs/theory.md 3.3, erratum).

    Raises
    ------
    ShaperDesignError
        Above the damping where a solution stops existing (about 0.30 at 5 %), saying so.
    """
    try:
        return _three_piece_solve(v_tol, damping_ratio)
    except (ShaperDesignError, ValueError):
        try:
            _three_piece_solve(v_tol, 0.0)
        except (ShaperDesignError, ValueError):
            raise ShaperDesignError(
                f'three-piece has no solution at vtol {v_tol:g}: it exists up to vtol '
                f'~{THREE_PIECE_MAX_VTOL:g} (its first box shrinks to nothing toward it); use '
                'two-piece or a lower vtol') from None
        limit = three_piece_max_damping(v_tol)
        raise ShaperDesignError(
            f'three-piece has no solution above damping ~{limit:.2f} at vtol {v_tol:g} (asked '
            f'{damping_ratio:g}): use two-piece, or a lower damping') from None


THREE_PIECE_MAX_VTOL: Final = 0.217
"""Above about this vtol the undamped three-piece has no solution: its first box shrinks toward
nothing (P = 7.0, a box of T/7, at vtol 0.21; none from 0.2173 on, by bisection on 2026-12-21)."""


def _three_piece_kernel(p: float, r: float, z: float) -> Kernel:
    return Kernel('three-piece', (_box(1.0, z, p), _box(1.0, z, r)), 1.0, z)


def _three_piece_solve(v_tol: float, damping_ratio: float) -> tuple[float, float]:
    return _vtol_pair(_three_piece_kernel, v_tol, damping_ratio,
                      _guess(v_tol, (1.3253, 0.8145)),
                      f'three-piece (vtol={v_tol}, damping={damping_ratio})')


@lru_cache(maxsize=16)
def three_piece_max_damping(v_tol: float) -> float:
    """The largest damping ratio (to 0.01) for which the three-piece design exists at ``v_tol``."""
    lo, hi = 0.0, 0.99
    while hi - lo > 0.005:
        mid = 0.5 * (lo + hi)
        try:
            _three_piece_solve(v_tol, mid)
            lo = mid
        except (ShaperDesignError, ValueError):
            hi = mid
    return lo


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
    r"""Four-piece smoother :math:`B_1 * B_2 * B_2` (docs/theory.md 3.4, reconstruction).

    Zero at :math:`\omega_m`, zero and zero slope at :math:`2\omega_m`; four pieces of
    :math:`T_1/2`, duration :math:`2T_1`.  The book's printed formula is truncated in the source;
    this is the reconstruction that meets every stated constraint.
    """
    _check(frequency_hz, damping_ratio)
    b2 = _box(frequency_hz, damping_ratio, 2.0)
    return Kernel('four-piece', (_box(frequency_hz, damping_ratio), b2, b2), frequency_hz,
                  damping_ratio)


def identity(*, frequency_hz: float = 1.0, damping_ratio: float = 0.0) -> Kernel:
    """The explicit identity shaper (``'none'``): one unit impulse at 0.

    It shapes nothing; the design point [Hz] and damping it is given are only recorded, so that
    what reports the kernel reports the point it was asked for.
    """
    return Kernel('none', (Impulses((0.0,), (1.0,), 0j),), frequency_hz, damping_ratio)


@dataclass(frozen=True, slots=True)
class ShaperDef:
    """One entry of :data:`SHAPERS`: a design function and what it promises.

    ``options`` names the keyword options the function takes beyond frequency and damping
    (``v_tol``, ``derivatives``); ``at_design`` is ``'zero'`` for designs with V = 0 at the
    design point and ``'vtol'`` for those that accept V = Vtol there (EI-type, three-piece);
    ``family`` is ``'shaper'`` (impulses), ``'smoother'`` (boxes) or ``'none'``;
    ``live_point``, when set, is the multiplier ``m(vtol, damping)`` of a zero of the design:
    a length-following tuning designs at ``f / m`` so that the measured frequency ``f`` sits
    on that zero rather than on the Vtol design point.
    """

    name: str
    function: Callable[..., Kernel]
    family: str
    at_design: str
    options: tuple[str, ...]
    reference: str
    live_point: Callable[[float, float], float] | None = None


SHAPERS: Final[tuple[ShaperDef, ...]] = (
    ShaperDef('none', identity, 'none', 'none', (), 'identity (no shaping)'),
    ShaperDef('zv', zv, 'shaper', 'zero', (), 'Singer & Seering 1990; Huang Eq. 2.41'),
    ShaperDef('zvd', zvd, 'shaper', 'zero', (), 'Singer & Seering 1990; Huang Eq. 2.45'),
    ShaperDef('mzv', mzv, 'shaper', 'zero', (), "Klipper's shaper definitions (MZV)"),
    ShaperDef('ei', ei, 'shaper', 'vtol', ('v_tol',), 'Singhose, Seering & Singer 1994; Huang 2.4.3'),
    ShaperDef('mei', mei, 'shaper', 'vtol', ('v_tol',), 'Huang 2.4.4 (multipliers solved here)'),
    ShaperDef('two-hump-ei', two_hump_ei, 'shaper', 'zero', ('v_tol',),
              'Singhose, Derezinski & Singer 1996'),
    ShaperDef('three-hump-ei', three_hump_ei, 'shaper', 'vtol', ('v_tol',),
              'Singhose, Derezinski & Singer 1996'),
    ShaperDef('one-piece', one_piece, 'smoother', 'zero', (), 'Huang 2.5.1, Eqs. 2.62-2.66'),
    ShaperDef('two-piece', two_piece, 'smoother', 'zero', ('derivatives',),
              'Xie, Huang & Liang 2013; Huang 2.5.2'),
    ShaperDef('three-piece', three_piece, 'smoother', 'vtol', ('v_tol',),
              'Huang 2.5.3 (with the erratum of docs/theory.md 3.3)',
              live_point=lambda v, z: three_piece_multipliers(v, z)[0]),
    ShaperDef('four-piece', four_piece, 'smoother', 'zero', (),
              'Huang 2.5.4 (reconstruction, docs/theory.md 3.4)'),
)
BY_NAME: Final = {d.name: d for d in SHAPERS}
SHAPER_NAMES: Final = tuple(BY_NAME)


def design(shaper: str, *, frequency_hz: float, damping_ratio: float = 0.0, v_tol: float = 0.05,
           derivatives: int = 1) -> Kernel:
    """Design any registered shaper by name (the options it does not take are ignored).

    Raises
    ------
    ShaperDesignError
        For an unknown name or invalid arguments (the message names the argument and its value).
    """
    entry = BY_NAME.get(shaper)
    if entry is None:
        raise ShaperDesignError(f'unknown shaper {shaper!r}; valid: {", ".join(SHAPER_NAMES)}')
    given = {'v_tol': v_tol, 'derivatives': derivatives}
    return entry.function(frequency_hz=frequency_hz, damping_ratio=damping_ratio,
                          **{k: given[k] for k in entry.options})
