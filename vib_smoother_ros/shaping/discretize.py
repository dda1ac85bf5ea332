r"""The one discretiser: any kernel to FIR taps at a tick rate, with its zeros kept exact.

A velocity command held between ticks (zero-order hold) makes the drive acceleration a train of
impulses at the tap times, so the discrete residual vibration is exactly
:math:`e^{-\zeta\omega t_{last}}|H(z^*)|` with :math:`H(z) = \sum_k h_k z^{-k}` and
:math:`z^* = e^{s^* \Delta t}` the sampled plant pole.  Each factor of a kernel is discretised so
that its own zero lands exactly on its own sampled pole; the factors' taps are then convolved, so the
product keeps every zero (a ZVD's double zero, both MEI zeros, all three-piece zeros).

* **Box** of length :math:`L = D/\Delta t` samples and weight :math:`r^k`, :math:`r = e^{-\lambda\Delta t}`:
  taps :math:`h_k = c\,r^k g_k` with :math:`g = [w, 1, \dots, 1, w]` over :math:`N+1` taps,
  :math:`N = \lceil L \rceil`.  The interior taps are the exact integrals of the box over each
  sample's interval :math:`[(k-\tfrac12)\Delta t, (k+\tfrac12)\Delta t)` (the common factor
  :math:`\sinh(\lambda\Delta t/2)/(\lambda\Delta t/2)` cancels in the normalisation); the edge weight
  :math:`w` replaces the partial-sample integrals so that :math:`G(e^{j\theta}) = 0` at
  :math:`\theta = 2\pi/L`:
  :math:`w = -\sin((N-1)\theta/2) / (2\sin(\theta/2)\cos(N\theta/2))`.  For whole-sample lengths this
  is :math:`w = 1/2`, the plain bin integral; otherwise it differs from it by :math:`O(\Delta t^2)`.
  Damping factors out exactly: :math:`H(z) = G(z/r)` and :math:`z^*/r` lies on the unit circle.
* **Impulse** :math:`A` at :math:`t/\Delta t = n + f`: split into :math:`a` at :math:`n` and
  :math:`b` at :math:`n+1` with :math:`a + b z^{*-1} = A z^{*-f}`, i.e.
  :math:`a = A\rho^{-f}\sin((1-f)\theta)/\sin\theta`, :math:`b = A\rho^{1-f}\sin(f\theta)/\sin\theta`
  (:math:`z^* = \rho e^{j\theta}`); both are non-negative below the Nyquist rate.  A plain linear
  split (:math:`a = A(1-f)`, :math:`b = Af`) keeps gain and centroid but moves the notch: about
  0.5 % residual at 20 samples per period.

Taps are finally normalised so that :math:`\sum h = 1` to the last bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np

from vib_smoother_ros.shaping.kernels import (
    Box,
    Factor,
    Impulses,
    Kernel,
    Lead,
    ShaperDesignError,
)

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

_WHOLE = 1e-9  # lengths within this many samples of an integer count as whole
DIRECT_PRODUCTS: Final = 10**9
"""Above this many products a factor is convolved by FFT (within about 1e-15 of the direct taps;
they are then normalised exactly alike): direct convolution is O(n m), minutes for a 0.01 Hz
four-piece at 10 kHz.  The crane configs' kernels are far below it; a node reaches it only near
the ranges' ends (smoothers for a 500 m cable at 1 kHz), where the FFT also keeps the look-ahead's
first design inside a tick (0.02 s against 0.24 s)."""


@dataclass(frozen=True, slots=True)
class DiscreteFactor:
    """Taps of one factor at one rate.

    ``uniform`` is ``(n, edge, interior)`` when the taps are ``[edge, interior, ..., interior, edge]``
    over ``n + 1`` taps with ``n >= 2`` (an undamped box): the streaming engine then runs the factor
    as a running sum in O(1) per tick instead of scattering every tap.
    """

    taps: FloatArray
    uniform: tuple[int, float, float] | None = None


def _box_edge_weight(length: float) -> tuple[int, float]:
    """Sample count ``N`` and edge weight ``w`` placing the box zero at ``2*pi/length`` rad/sample."""
    n = round(length) if abs(length - round(length)) < _WHOLE else math.ceil(length)
    theta = 2.0 * math.pi / length
    w = -math.sin((n - 1) * theta / 2.0) / (2.0 * math.sin(theta / 2.0) * math.cos(n * theta / 2.0))
    return n, w


def _box_bins(length: float) -> FloatArray:
    """Exact integrals of a unit-height box on ``[0, length]`` over centred sample bins."""
    k = np.arange(math.ceil(length + 0.5) + 1, dtype=np.float64)
    lo = np.clip(k - 0.5, 0.0, length)
    hi = np.clip(k + 0.5, 0.0, length)
    out = hi - lo
    return out[out > 0.0] if out[-1] == 0.0 else out


def undamped_box_params(box: Box, rate_hz: float) -> tuple[int, float, float] | None:
    """``(n, edge, interior)`` taps of an undamped box of at least two samples, in O(1); else None.

    The streaming engine calls this on every retune, so it never builds the tap array.
    """
    length = box.duration_s * rate_hz
    if box.decay_per_s != 0.0 or length < 2.0:
        return None
    n, w = _box_edge_weight(length)
    total = 2.0 * w + (n - 1)
    return n, w / total, 1.0 / total


def discretize_box(box: Box, rate_hz: float) -> DiscreteFactor:
    """Taps of a weighted box, exact zero at its sampled pole (module docstring)."""
    length = box.duration_s * rate_hz
    r = math.exp(-box.decay_per_s / rate_hz)
    if length < 2.0:  # the box's zero lies above half the Nyquist rate: plain bin integrals
        g = _box_bins(length)
        taps = g * r ** np.arange(g.size)
        return DiscreteFactor(taps / taps.sum())
    n, w = _box_edge_weight(length)
    g = np.ones(n + 1)
    g[0] = g[-1] = w
    taps = g * r ** np.arange(n + 1)
    return DiscreteFactor(taps / taps.sum(), undamped_box_params(box, rate_hz))


def discretize_impulses(imp: Impulses, rate_hz: float) -> DiscreteFactor:
    """Taps of an impulse sequence, reproducing it exactly at its design pole."""
    theta = imp.pole.imag / rate_hz
    log_rho = imp.pole.real / rate_hz
    exact = 0.0 < theta < math.pi
    pos = [t * rate_hz for t in imp.times_s]
    taps = np.zeros(math.floor(pos[-1] + 1e-9) + 2)
    for x, amp in zip(pos, imp.amplitudes, strict=True):
        n = math.floor(x + 1e-9)
        f = max(0.0, x - n)
        if f < 1e-9:
            taps[n] += amp
        elif exact:
            s = math.sin(theta)
            taps[n] += amp * math.exp(-f * log_rho) * math.sin((1.0 - f) * theta) / s
            taps[n + 1] += amp * math.exp((1.0 - f) * log_rho) * math.sin(f * theta) / s
        else:
            taps[n] += amp * (1.0 - f)
            taps[n + 1] += amp * f
    last = int(np.flatnonzero(taps)[-1])
    taps = taps[: last + 1]
    return DiscreteFactor(taps / taps.sum())


def discretize_lead(lead: Lead, rate_hz: float) -> DiscreteFactor:
    r"""Taps :math:`[1, -p]/(1 - p)` of a lead, :math:`p = e^{-\Delta t/\tau}`: unit gain and a
    zero exactly on the sampled pole :math:`z = p` of the loop it cancels."""
    p = math.exp(-1.0 / (lead.time_constant_s * rate_hz))
    return DiscreteFactor(np.array([1.0, -p]) / (1.0 - p))


def discretize_factor(factor: Factor, rate_hz: float) -> DiscreteFactor:
    """Discretise one factor at ``rate_hz`` [Hz]."""
    if isinstance(factor, Box):
        return discretize_box(factor, rate_hz)
    if isinstance(factor, Lead):
        return discretize_lead(factor, rate_hz)
    return discretize_impulses(factor, rate_hz)


def normalise_exactly(taps: FloatArray) -> FloatArray:
    """Scale taps to unit sum, then fix the last bits on the largest tap so ``fsum(taps) == 1``."""
    out = np.asarray(taps, dtype=np.float64) / math.fsum(taps)
    i = int(np.argmax(out))
    for _ in range(3):
        err = 1.0 - math.fsum(out)
        if err == 0.0:
            break
        out[i] += err
    return out


def fir_taps(kernel: Kernel, rate_hz: float) -> FloatArray:
    """FIR taps of ``kernel`` at ``rate_hz``: tap k acts at k/rate_hz seconds, sum exactly 1.

    Raises
    ------
    ShaperDesignError
        If the rate is not positive and finite.
    """
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ShaperDesignError(f'rate_hz must be positive and finite, got {rate_hz}')
    taps = np.ones(1)
    for f in kernel.factors:
        factor = discretize_factor(f, rate_hz).taps
        if taps.size * factor.size > DIRECT_PRODUCTS:  # a long kernel at a high rate
            positive = taps.min() >= 0.0 and factor.min() >= 0.0  # (a lead's taps are not)
            taps = fft_convolve(taps, factor)
            if positive:  # the transforms' rounding leaves -1e-17 where the product is 0
                taps = np.maximum(taps, 0.0)
        else:
            taps = np.convolve(taps, factor)
    return normalise_exactly(taps)


def fft_convolve(a: FloatArray, b: FloatArray) -> FloatArray:
    """Full linear convolution of ``a`` and ``b`` by real FFTs padded to a power of two: O(N log N)
    against ``np.convolve``'s O(n m), within about 1e-15 of it for normalised taps (numpy's
    pocketfft, the transform under scipy.signal.fftconvolve, without importing scipy.signal)."""
    n = a.size + b.size - 1
    size = 1 << (n - 1).bit_length()
    return np.fft.irfft(np.fft.rfft(a, size) * np.fft.rfft(b, size), size)[:n]


def taps_delay_s(taps: FloatArray, rate_hz: float) -> float:
    r"""Centroid :math:`\sum_k k h_k / f_s` of the taps [s]: the delay the discrete kernel adds."""
    return float(np.dot(np.arange(taps.size), taps) / rate_hz)


__all__ = ['DiscreteFactor', 'ShaperDesignError', 'discretize_factor', 'fft_convolve', 'fir_taps',
           'normalise_exactly', 'taps_delay_s', 'undamped_box_params']
