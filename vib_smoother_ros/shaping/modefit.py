r"""Damped modes fitted to sampled signals: identify's segments and the live tracker's window.

A free oscillation plus a constant and, when present, a slow aperiodic decay, :math:`y = c +
d\,e^{-\lambda t} + \sum_i e^{-\sigma_i t}(a_i\cos\omega_i t + b_i\sin\omega_i t)`, is fitted by
variable projection: the linear coefficients are solved by least squares inside the nonlinear
search over :math:`(\sigma_i, \omega_i, \lambda)`, which starts from the largest spectral peak
(Hann window, zero padding, parabolic refinement).  The decay is a vehicle's velocity loop
settling after a stop (a real pole of the closed loop, docs/theory.md 7): left out of the model,
it bends the sinusoid's fit (a helicopter's frequency came out 1 % low, a quadrotor's damping
0.006 high).  The covariance of the final fit (Jacobian over every parameter, residual variance)
gives each estimate's standard deviation; a mode counts only when its amplitude is ``min_snr``
standard errors or more (docs/theory.md 7).  :math:`\omega_n = \sqrt{\omega^2 + \sigma^2}`,
:math:`\zeta = \sigma/\omega_n`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Final

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

    from vib_smoother_ros.types import FloatArray

MIN_PERIODS: Final = 2.5  # a fit needs this many periods of the mode it found
MIN_SNR: Final = 20.0  # amplitude over its standard error for the first mode to count
MIN_SNR_SECOND: Final = 6.0  # the same for a second mode (white noise: never, by far)
MIN_SECOND_RATIO: Final = 0.005  # and its amplitude this share of the first's at least
DECAY_GUESS: Final = 0.3  # first guess of an aperiodic decay rate, times the mode's omega_d
POINTS_PER_PERIOD: Final = 40  # a segment is fitted on block means, this many a first period


def basis(t: FloatArray, modes: Sequence[tuple[float, float]], decays: Sequence[float] = ()
          ) -> FloatArray:
    """Columns: the constant, cos and sin of each mode (sigma, omega_d), each decay's
    exponential."""
    cols = [np.ones_like(t)]
    for sigma, wd in modes:
        e = np.exp(-sigma * t)
        cols += [e * np.cos(wd * t), e * np.sin(wd * t)]
    cols += [np.exp(-lam * t) for lam in decays]
    return np.column_stack(cols)


def fit_modes(t: FloatArray, y: FloatArray, guess: Sequence[tuple[float, float]],
              decays: Sequence[float] = ()
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]:
    """Variable-projection fit of damped modes and aperiodic decays [1/s].

    Returns (sigma, omega_d) per mode then the decays, their standard deviations, the linear
    coefficients in :func:`basis` order, theirs, and the residual rms.

    The search runs on the signal less its mean over its standard deviation: the solver's
    tolerances are absolute, and on a swing of 1e-10 rad (what a good shaper leaves) it stopped
    at the first guess (damping 0.01).  Frequencies and decays do not depend on the scale; the
    coefficients and the rms are scaled back.
    """
    offset = float(np.mean(y))
    scale = float(np.std(y)) or 1.0
    p, sd, coef, coef_sd, rms = _fit_unit(t, (y - offset) / scale, guess, decays)
    coef = coef * scale
    coef[0] += offset
    return p, sd, coef, coef_sd * scale, rms * scale


def _fit_unit(t: FloatArray, y: FloatArray, guess: Sequence[tuple[float, float]],
              decays: Sequence[float]
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]:
    """:func:`fit_modes` on a signal of unit spread."""
    n = 2 * len(guess)
    p0 = np.r_[np.ravel(guess), decays]

    def split(p: FloatArray) -> tuple[FloatArray, FloatArray]:
        return p[:n].reshape(-1, 2), p[n:]

    def solve(p: FloatArray) -> tuple[FloatArray, FloatArray]:
        b = basis(t, *split(p))
        coef, *_ = np.linalg.lstsq(b, y, rcond=None)
        return b, coef

    def resid(p: FloatArray) -> FloatArray:
        b, coef = solve(p)
        return b @ coef - y

    def jac(p: FloatArray) -> FloatArray:
        """Kaufman's variable-projection Jacobian: the model's derivatives with the linear
        coefficients held, projected off the span of the basis."""
        b, coef = solve(p)
        d = derivatives(p, coef)
        q, _ = np.linalg.qr(b)
        return d - q @ (q.T @ d)

    def derivatives(p: FloatArray, coef: FloatArray) -> FloatArray:
        """d(model)/d(sigma, omega_d per mode, then each decay), the coefficients held."""
        modes, lams = split(p)
        cols = []
        for k, (sigma, wd) in enumerate(modes):
            e = np.exp(-sigma * t)
            a, c = coef[1 + 2 * k], coef[2 + 2 * k]
            cos, sin = np.cos(wd * t), np.sin(wd * t)
            cols += [-t * e * (a * cos + c * sin), t * e * (c * cos - a * sin)]
        cols += [-t * coef[1 + n + k] * np.exp(-lam * t) for k, lam in enumerate(lams)]
        return np.column_stack(cols)

    wd0 = p0[1:n:2]
    span = max(float(t[-1] - t[0]), 1e-9)
    lo = np.r_[np.ravel([(-0.05 * w, 0.5 * w) for w in wd0]), [0.5 / span] * len(decays)]
    hi = np.r_[np.ravel([(0.5 * w, 1.5 * w) for w in wd0]), [2.0 * wd0[0]] * len(decays)]
    from scipy.optimize import least_squares  # on first use (designs.load_solvers)

    sol = least_squares(resid, np.clip(p0, lo + 1e-12, hi - 1e-12), jac=jac, bounds=(lo, hi),
                        x_scale=np.abs(p0) + 1e-3, xtol=1e-10, ftol=1e-10)
    p = sol.x
    b, coef = solve(p)
    r = b @ coef - y
    dof = max(t.size - p.size - coef.size, 1)
    s2 = float(r @ r) / dof
    # full Jacobian over linear and nonlinear parameters, for the covariance
    jac_all = np.hstack([b, derivatives(p, coef)])
    try:
        cov = np.linalg.inv(jac_all.T @ jac_all) * s2
        sd_all = np.sqrt(np.abs(np.diag(cov)))
    except np.linalg.LinAlgError:
        sd_all = np.full(jac_all.shape[1], np.inf)
    return p, sd_all[b.shape[1]:], coef, sd_all[:b.shape[1]], math.sqrt(s2)


def peak_hz(t: FloatArray, y: FloatArray, f_min: float, f_max: float) -> float | None:
    """Frequency of the largest spectral peak in [f_min, f_max] (Hann, zero-padded, refined)."""
    dt = float(np.median(np.diff(t)))
    n = 1 << math.ceil(math.log2(8 * y.size))
    spec = np.abs(np.fft.rfft((y - y.mean()) * np.hanning(y.size), n))
    f = np.fft.rfftfreq(n, dt)
    band = np.flatnonzero((f >= f_min) & (f <= f_max))
    if band.size < 3:
        return None
    k = int(band[np.argmax(spec[band])])
    shift = 0.0
    if band[0] < k < band[-1]:  # a local maximum: parabolic refinement on the log spectrum
        a, b, c = np.log(spec[k - 1:k + 2] + 1e-300)
        curvature = a - 2 * b + c
        if curvature < 0.0:
            shift = min(max(0.5 * (a - c) / curvature, -0.5), 0.5)
    return float((k + shift) * (f[1] - f[0]))


def block_means(t: FloatArray, y: FloatArray, every: int) -> tuple[FloatArray, FloatArray]:
    """Means over consecutive blocks of ``every`` samples (the last partial block dropped): the
    same short box filter on every sample keeps each mode's frequency and damping and divides
    white noise by sqrt(every)."""
    if every <= 1:
        return t, y
    n = (t.size // every) * every
    return t[:n].reshape(-1, every).mean(axis=1), y[:n].reshape(-1, every).mean(axis=1)


def fit_free_swing(t: FloatArray, y: FloatArray) -> dict[str, float] | None:
    """The first (and, when present, a second) damped mode of one free-swing stretch; None when
    the swing is too small or too short to fit."""
    t = t - t[0]
    duration = float(t[-1])
    fs = 1.0 / float(np.median(np.diff(t)))
    f1 = peak_hz(t, y, 1.5 / duration, fs / 4)
    if f1 is None:
        return None
    t, y = block_means(t, y, max(1, int(fs / (f1 * POINTS_PER_PERIOD))))
    fs = 1.0 / float(np.median(np.diff(t)))
    w = 2 * math.pi * f1
    p, sd, coef, coef_sd, rms = fit_modes(t, y, [(0.01 * w, w)])
    decays: list[float] = []
    pd, sdd, coefd, coefd_sd, rmsd = fit_modes(t, y, [tuple(p)], [DECAY_GUESS * p[1]])
    # kept when significant and not pinned at its upper bound (2 omega_d: no longer slow)
    if abs(coefd[3]) >= MIN_SNR_SECOND * coefd_sd[3] and pd[2] < 1.99 * pd[1]:
        p, sd, coef, coef_sd, rms = pd[:2], sdd[:2], coefd, coefd_sd, rmsd
        decays = [float(pd[2])]
    sigma, wd = p
    amp = math.hypot(coef[1], coef[2])
    amp_sd = math.hypot(coef_sd[1], coef_sd[2]) / math.sqrt(2)
    if duration * wd / (2 * math.pi) < MIN_PERIODS or amp < MIN_SNR * amp_sd:
        return None
    out = _mode(sigma, wd, sd, amp)
    out['mid_amplitude'] = amp * math.exp(-sigma * duration / 2)
    if decays:
        out['decay_per_s'] = decays[0]
    resid = y - basis(t, [(sigma, wd)], decays) @ coef
    f2 = peak_hz(t, resid, 1.3 * wd / (2 * math.pi), fs / 4)
    if f2 is not None:
        w2 = 2 * math.pi * f2
        p2, sd2, coef2, coef2_sd, _ = fit_modes(t, y, [(sigma, wd), (0.01 * w2, w2)], decays)
        amp2 = math.hypot(coef2[3], coef2[4])
        amp2_sd = math.hypot(coef2_sd[3], coef2_sd[4]) / math.sqrt(2)
        # on a record without noise the standard error is no floor: a simulated pendulum's
        # third harmonic (6e-5 of the first mode) counted, and a single pendulum was identified
        # as a double one; a double pendulum's second mode is 2-4 % of its first
        if amp2 >= max(MIN_SNR_SECOND * amp2_sd, MIN_SECOND_RATIO * amp) and p2[3] > 1.2 * p2[1]:
            out.update(_mode(p2[0], p2[1], sd2[:2], amp))
            second = _mode(p2[2], p2[3], sd2[2:4], amp2)
            out['second_frequency_hz'] = second['frequency_hz']
            out['second_damping_ratio'] = second['damping_ratio']
    out['rms'] = rms
    return out


def fitted(t: FloatArray, y: FloatArray, fit: dict[str, float]) -> FloatArray:
    """The fitted curve of a segment (the modes found, linear coefficients re-solved)."""
    modes = []
    for f, z in ((fit['frequency_hz'], fit['damping_ratio']),
                 (fit.get('second_frequency_hz'), fit.get('second_damping_ratio'))):
        if f is not None and z is not None:
            wn = 2 * math.pi * f
            modes.append((z * wn, wn * math.sqrt(max(1.0 - z * z, 0.0))))
    b = basis(t, modes, [fit['decay_per_s']] if 'decay_per_s' in fit else [])
    coef, *_ = np.linalg.lstsq(b, y, rcond=None)
    return b @ coef


def _mode(sigma: float, wd: float, sd: Sequence[float], amp: float) -> dict[str, float]:
    wn = math.hypot(wd, sigma)
    return {'frequency_hz': wn / (2 * math.pi), 'frequency_sd_hz': float(sd[1]) / (2 * math.pi),
            'damping_ratio': sigma / wn, 'damping_sd': float(sd[0]) / wn, 'amplitude': amp}
