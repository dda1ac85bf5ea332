r"""Kernels placed along the cable's predicted course while the hoist moves (docs/theory.md 4.6).

A kernel designed at the frequency :math:`\omega_0` of the length now cancels the swing that an
increment excites only if the frequency stays :math:`\omega_0` until the kernel has passed.  While
the hoist moves it does not: hoisting 9 m -> 4 m during a move leaves 10-17 % of the unshaped
swing after a ZV or MZV designed at the length of the moment.

*The model.*  With :math:`\psi = L\theta`, the linearised pendulum on a hoisted cable is
:math:`\ddot\psi + \omega(t)^2\psi = -a(t)`, :math:`\omega^2 = (g - \ddot L)/L_e` (:math:`L_e` the
cable plus the rigging offset, :math:`a` the trolley's acceleration).  Let :math:`z` be the complex
solution of the free equation along the course with :math:`z(0) = \omega_0^{-1/2}`,
:math:`\dot z(0) = j\omega_0^{1/2}` (:func:`swing_solution`, RK4 on the tick grid).  Velocity
increments :math:`A_k` at times :math:`\tau_k` leave no swing once they have passed exactly when
:math:`\sum_k A_k z(\tau_k) = 0`: the real and imaginary parts of :math:`z` are two independent
solutions, and the late response to each increment is a combination of them with the
coefficients :math:`A_k z(\tau_k)`.

*The warp.*  Taps :math:`h_k` at :math:`s_k = k/f_s` that cancel at :math:`\omega_0`,
:math:`\sum_k h_k e^{j\omega_0 s_k} = 0`, cancel along the course when tap :math:`k` moves to the
time :math:`\tau_k` where :math:`\arg z` has advanced by :math:`\omega_0 s_k`, with the weight
:math:`h_k |z(0)| / |z(\tau_k)|`: then :math:`A_k z(\tau_k)` is :math:`h_k e^{j\omega_0 s_k}` up to a
common factor.  Each warped tap is split between the two ticks around it, and the taps keep unit
sum (to the rounding of a sum), so the distance is kept.  On a still cable the warp is the
identity.

*The replan.*  When the predicted course changes (the operator moves the hoist lever), what is
still pending was placed along the old course.  Each pending increment moves to where the new
solution has the phase the old one had, with the amplitude ratio, both solutions started now
from the same state; that keeps :math:`\sum A_k z(\tau_k)` of what is pending, and with it the
cancellation of everything already sent.  The weights change the pending sum; it is restored
with a multiple of the kernel warped along the new course, which cancels its own swing.

*The course* is predicted from the hoist command the engine publishes itself: the hoist's
velocity slews from its output now to the operator's held command at its acceleration limit and
holds it (up positive: the cable shortens); the length stays inside the plausible range.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Final, NamedTuple

import numpy as np

from vib_smoother_ros.types import G

if TYPE_CHECKING:
    from collections.abc import Callable

    from vib_smoother_ros.types import ComplexArray, FloatArray

WARPED_TUNINGS: Final = frozenset({'pendulum'})
"""Tunings whose one mode is a pendulum on the hoisted cable."""


class Swing(NamedTuple):
    """The complex free solution along a course, at ticks 0, 1, ... from now."""

    phase: FloatArray  # unwrapped arg z [rad]
    amplitude: FloatArray  # |z|
    w0: float  # the frequency at tick 0 [rad/s], the one the kernel is designed for


def slewed(velocity: float, target: float, accel: float, tau: FloatArray) -> FloatArray:
    """The hoist's velocity [m/s] ``tau`` [s] from now, slewing from ``velocity`` to ``target``
    at ``accel`` [m/s^2]."""
    ramp = abs(target - velocity) / accel
    return np.where(tau < ramp, velocity + math.copysign(accel, target - velocity) * tau, target)


def hoist_course(length_m: float, velocity: float, target: float, accel: float, *,
                 rate_hz: float, ticks: int, lo_m: float, hi_m: float) -> FloatArray:
    """Predicted effective length [m] at ticks 0 ... ``ticks`` from now: the hoist's velocity
    slews from ``velocity`` to the held command ``target`` [m/s, up positive] at ``accel``
    [m/s^2] and holds it; the length stays inside ``lo_m`` ... ``hi_m``."""
    v = slewed(velocity, target, accel, np.arange(ticks + 1) / rate_hz)
    risen = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1])) / rate_hz))
    return np.clip(length_m - risen, lo_m, hi_m)


def _free_solution(course_m: FloatArray, dt: float, w0: float
                   ) -> ComplexArray:  # pragma: no cover (numba)
    """RK4 of :math:`\\ddot z = -(g - \\ddot L)/L_e\\, z` on the tick grid (L'' by differences),
    from :math:`z = w_0^{-1/2}`, :math:`\\dot z = j w_0^{1/2}`."""
    n = course_m.size
    w2 = np.empty(n)
    for j in range(n):
        acc = 0.0
        if 0 < j < n - 1:
            acc = (course_m[j + 1] - 2.0 * course_m[j] + course_m[j - 1]) / (dt * dt)
        w2[j] = (G - acc) / course_m[j]
    z = np.empty(n, np.complex128)
    y = complex(w0 ** -0.5)
    v = 1j * w0 ** 0.5
    z[0] = y
    for j in range(n - 1):
        a1 = w2[j]
        a2 = w2[j + 1]
        am = 0.5 * (a1 + a2)
        k1y, k1v = v, -a1 * y
        k2y, k2v = v + 0.5 * dt * k1v, -am * (y + 0.5 * dt * k1y)
        k3y, k3v = v + 0.5 * dt * k2v, -am * (y + 0.5 * dt * k2y)
        k4y, k4v = v + dt * k3v, -a2 * (y + dt * k3y)
        y = y + dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
        v = v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        z[j + 1] = y
    return z


@functools.cache
def _compiled() -> Callable[[FloatArray, float, float], ComplexArray]:
    """:func:`_free_solution` compiled by numba (imported here: a node or command without a hoist
    never pays numba's import, about 0.6 s)."""
    from numba import njit

    return njit(cache=True)(_free_solution)


def warm_up() -> None:
    """Compile (or load from numba's cache) the free solution now: at construction, not at the
    first hoist, where it would stall a tick for seconds."""
    _compiled()(np.array([4.0, 4.1, 4.2]), 0.01, 1.0)


def swing_solution(course_m: FloatArray, rate_hz: float, w0: float | None = None) -> Swing:
    """:math:`z` along ``course_m`` from the state of frequency ``w0`` [rad/s] (default: the
    course's own at tick 0; module docstring); in closed form on a still cable at that
    frequency."""
    own = math.sqrt(G / course_m[0])
    w0 = own if w0 is None else w0
    if w0 == own and np.all(course_m == course_m[0]):
        return Swing(w0 * np.arange(course_m.size) / rate_hz,
                     np.full(course_m.size, w0 ** -0.5), w0)
    z = _compiled()(np.ascontiguousarray(course_m, dtype=np.float64), 1.0 / rate_hz, w0)
    return Swing(np.unwrap(np.angle(z)), np.abs(z), w0)


def _placed(at: FloatArray, weight: FloatArray, size: int = 0) -> FloatArray:
    """Weights at fractional ticks ``at``, each split between the two ticks around it (area and
    centroid kept), over at least ``size`` ticks."""
    lower = np.floor(at).astype(np.intp)
    frac = at - lower
    n = max(int(lower[-1]) + 2, size)
    return (np.bincount(lower, weight * (1.0 - frac), n)
            + np.bincount(lower + 1, weight * frac, n))


def _trimmed(x: FloatArray) -> FloatArray:
    """``x`` without its trailing zeros."""
    nz = np.flatnonzero(x)
    return x[:nz[-1] + 1] if nz.size else x[:0]


def _with_sum(x: FloatArray, total: float) -> FloatArray:
    """``x`` with its largest entry moved so that it sums to ``total`` (to the rounding of a
    pairwise sum: these arrays run to tens of thousands of taps, too many for ``math.fsum`` in a
    tick)."""
    i = int(np.argmax(np.abs(x)))
    for _ in range(3):
        err = total - float(x.sum())
        if err == 0.0:
            break
        x[i] += err
    return x


def warp_taps(taps: FloatArray, w_design: float, rate_hz: float, swing: Swing) -> FloatArray:
    """Taps designed for a plant frequency ``w_design`` [rad/s], warped along the course of
    ``swing`` (from its tick 0: now); unit sum exactly.  ``swing`` must reach the phase
    ``w_design (taps.size - 1) / rate_hz`` past its start."""
    grid = np.arange(swing.phase.size, dtype=np.float64)
    at = np.interp(swing.phase[0] + w_design * np.arange(taps.size) / rate_hz, swing.phase,
                   grid)
    weight = taps * swing.amplitude[0] / np.interp(at, grid, swing.amplitude)
    out = _trimmed(_placed(at, weight))
    return _with_sum(out / out.sum(), 1.0)


def replan(pending: FloatArray, old: Swing, new: Swing, unit: FloatArray) -> FloatArray:
    """What is ``pending`` at ticks 0, 1, ... along the course of ``old``, moved to that of
    ``new`` (module docstring); the sum is kept exactly with ``unit`` (unit sum, cancelling its
    own swing along the new course: the kernel warped along it)."""
    grid = np.arange(new.phase.size, dtype=np.float64)
    n = pending.size
    at = np.interp(old.phase[:n], new.phase, grid)
    out = _placed(at, pending * old.amplitude[:n] / np.interp(at, grid, new.amplitude),
                  unit.size)
    total = float(pending.sum())
    out[:unit.size] += (total - float(out.sum())) * unit
    return _trimmed(_with_sum(out, total))


