r"""Kernels warped along the cable's predicted course while the hoist moves (docs/theory.md 4.6).

A kernel designed at the frequency :math:`\omega_0` of the length now cancels the swing that an
increment excites only if the frequency stays :math:`\omega_0` until the kernel has passed.  While
the hoist moves it does not: hoisting 9 m -> 4 m during a move leaves 10-12 % of the unshaped
swing after a ZV or MZV designed at the length of the moment.  With the linearised pendulum on a
hoisted cable, :math:`\psi = L\theta` obeys :math:`\ddot\psi + \omega(t)^2\psi = -a(t)`,
:math:`\omega^2 = g/L_e` (:math:`L_e` the cable plus the rigging offset).  To first order in
:math:`\dot\omega/\omega^2` (WKB), an acceleration impulse :math:`A` at :math:`\tau` leaves
:math:`\psi \propto A\,\omega(\tau)^{-1/2} \sin(\Phi(t) - \Phi(\tau))` with the phase
:math:`\Phi(t) = \int_0^t \omega`.  The taps :math:`h_k` at :math:`s_k = k/f_s` that cancel
:math:`\sum_k h_k e^{j\omega_0 s_k} = 0` at :math:`\omega_0` therefore cancel along the course
when each is moved to the time :math:`\tau_k` with :math:`\Phi(\tau_k) = \omega_0 s_k` and
weighted :math:`h_k \sqrt{\omega(\tau_k)/\omega_0}` (then split between the two ticks around it
and normalised to unit sum, so the distance is kept).

The course is predicted from the hoist command the engine itself publishes: the hoist's velocity
slews from its output now to the operator's held command at its acceleration limit and then
holds (up positive: the cable shortens), and the length stays inside the plausible range.  That
is exact while the operator holds the hoist lever; a hoist stopped or started later within the
kernel's span is not foreseen, which is why long smoothers gain less (README, the hoisting table).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Final

import numpy as np

from vib_smoother_ros.shaping.discretize import normalise_exactly

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

WARPED_TUNINGS: Final = frozenset({'pendulum'})
"""Tunings whose one mode is a pendulum on the hoisted cable, :math:`\\omega \\propto L_e^{-1/2}`."""


def hoist_course(length_m: float, velocity: float, target: float, accel: float, *,
                 rate_hz: float, ticks: int, lo_m: float, hi_m: float,
                 horizon_s: float = math.inf) -> FloatArray:
    r"""Predicted effective length [m] at ticks 0 ... ``ticks`` from now.

    The hoist's velocity slews from ``velocity`` to the held command ``target`` [m/s, up
    positive] at ``accel`` [m/s^2] and holds it for ``horizon_s`` [s] from now; then it stops,
    at ``accel`` again.  The length stays inside ``lo_m`` ... ``hi_m`` [m]; ``length_m`` is the
    effective length now (cable plus rigging offset).
    """
    tau = np.arange(ticks + 1) / rate_hz

    def slew(v0: float, v1: float, t: FloatArray) -> FloatArray:
        return np.where(t < abs(v1 - v0) / accel, v0 + math.copysign(accel, v1 - v0) * t, v1)

    v = slew(velocity, target, tau)
    if math.isfinite(horizon_s):
        at_horizon = float(slew(velocity, target, np.array(horizon_s)))
        v = np.where(tau < horizon_s, v, slew(at_horizon, 0.0, tau - horizon_s))
    risen = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1])) / rate_hz))
    return np.clip(length_m - risen, lo_m, hi_m)


def warp_taps(taps: FloatArray, course_m: FloatArray) -> FloatArray:
    r"""Taps designed for a constant length ``course_m[0]``, warped along the course (module
    docstring); unit sum exactly.

    ``course_m`` holds the effective length at every tick from now; it must reach past the
    warped kernel's end (:func:`course_ticks` says how far).
    """
    w = np.sqrt(course_m[0] / course_m)  # omega / omega_0 at each tick
    phase = np.concatenate(([0.0], np.cumsum(0.5 * (w[1:] + w[:-1]))))  # omega_0 ticks
    k = np.arange(taps.size, dtype=np.float64)
    at = np.interp(k, phase, np.arange(course_m.size, dtype=np.float64))
    weight = taps * np.sqrt(np.interp(at, np.arange(course_m.size), w))
    lower = np.floor(at).astype(np.intp)
    frac = at - lower
    out = np.zeros(int(lower[-1]) + 2)
    np.add.at(out, lower, weight * (1.0 - frac))
    np.add.at(out, lower + 1, weight * frac)
    return normalise_exactly(np.trim_zeros(out, 'b'))


def course_ticks(taps: FloatArray, length_m: float, hi_m: float) -> int:
    """Ticks of course that :func:`warp_taps` needs: the kernel stretched by the lowest frequency
    the range allows (a lowered load, :math:`\\sqrt{hi/L_e}`), plus two."""
    return math.ceil((taps.size - 1) * math.sqrt(max(hi_m / length_m, 1.0))) + 2
