r"""What to tune to: the mode frequencies of the machines the smoother serves, and their registry.

Each entry of :data:`TUNINGS` turns what the engine knows (cable lengths, masses, a fixed or
measured frequency) into the mode frequencies [Hz] that a kernel is designed for, low mode first.
A kernel for a tuning with several modes is the chosen shaper designed at each mode, convolved
(docs/theory.md 5).  All functions are keyword-only and take SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

from vib_smoother_ros.types import G

if TYPE_CHECKING:
    from collections.abc import Callable


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f'{name} must be positive and finite, got {value}')


def pendulum_hz(*, length_m: float, rigging_offset_m: float = 0.0) -> float:
    r"""Single pendulum :math:`\omega = \sqrt{g/(L + L_0)}` [Hz]; :math:`L_0` the rigging offset."""
    total = length_m + rigging_offset_m
    _positive('cable length plus rigging offset', total)
    return math.sqrt(G / total) / (2.0 * math.pi)


def pendulum_length_m(*, frequency_hz: float) -> float:
    r"""The pendulum length :math:`g/\omega^2` [m] that swings at ``frequency_hz``."""
    _positive('frequency', frequency_hz)
    return G / (2.0 * math.pi * frequency_hz) ** 2


def double_pendulum_hz(*, hook_length_m: float, rigging_length_m: float, mass_ratio: float
                       ) -> tuple[float, float]:
    r"""Hook-and-payload double pendulum modes [Hz], low mode first.

    :math:`\omega_{1,2}^2 = \tfrac g2[(1+R)(1/l_1+1/l_2) \mp \sqrt{(1+R)^2(1/l_1+1/l_2)^2 -
    4(1+R)/(l_1l_2)}]`, :math:`R = m_2/m_1` (Singhose, Kim & Kenison 2008; docs/theory.md 5.2).
    """
    for name, v in (('hook length', hook_length_m), ('rigging length', rigging_length_m),
                    ('mass ratio', mass_ratio)):
        _positive(name, v)
    s = (1.0 + mass_ratio) * (1.0 / hook_length_m + 1.0 / rigging_length_m)
    disc = math.sqrt(s * s - 4.0 * (1.0 + mass_ratio) / (hook_length_m * rigging_length_m))
    w1, w2 = math.sqrt(G / 2.0 * (s - disc)), math.sqrt(G / 2.0 * (s + disc))
    return w1 / (2.0 * math.pi), w2 / (2.0 * math.pi)


def slung_load_hz(*, length_m: float, mass_ratio: float) -> float:
    r"""Attitude-commanded vehicle with a slung load, :math:`\omega = \sqrt{g(M+m)/(Ml)}` [Hz].

    ``mass_ratio`` is :math:`m/M` (load over vehicle); docs/theory.md 5.3.
    """
    _positive('cable length', length_m)
    if not (math.isfinite(mass_ratio) and mass_ratio >= 0.0):
        raise ValueError(f'mass ratio must be >= 0, got {mass_ratio}')
    return math.sqrt(G * (1.0 + mass_ratio) / length_m) / (2.0 * math.pi)


def duffing_frequency_hz(*, frequency_hz: float, epsilon: float, amplitude: float) -> float:
    r"""Backbone frequency of a Duffing oscillator :math:`\omega_0(1 + \tfrac38\varepsilon a^2)` [Hz].

    For :math:`\ddot x + \omega_0^2 x + \varepsilon\omega_0^2 x^3 = 0` (Huang 2023, Eqs. 1.73 and
    1.91; docs/theory.md 5.4).
    """
    f_nl = frequency_hz * (1.0 + 0.375 * epsilon * amplitude * amplitude)
    _positive('Duffing backbone frequency', f_nl)
    return f_nl


@dataclass(frozen=True, slots=True)
class ModeInputs:
    """What a tuning may use: the design lengths [m] and the configured constants."""

    length_m: float  # hook cable after the length guards, rigging offset included
    second_length_m: float  # rigging of a double pendulum
    mass_ratio: float
    frequency_hz: float  # the configured (or per-axis) frequency
    duffing_epsilon: float
    duffing_amplitude: float


@dataclass(frozen=True, slots=True)
class Tuning:
    """One entry of :data:`TUNINGS`.

    ``follows_length`` tunings retune from the length channel (cable length or, for
    ``measured``, the length equivalent to the live frequency estimate) through the length guards
    (range, slew, stale fallback); the others are fixed.
    """

    name: str
    description: str
    follows_length: bool
    modes: Callable[[ModeInputs], tuple[float, ...]]


def _duffing_modes(m: ModeInputs) -> tuple[float, ...]:
    f_nl = duffing_frequency_hz(frequency_hz=m.frequency_hz, epsilon=m.duffing_epsilon,
                                amplitude=m.duffing_amplitude)
    return (m.frequency_hz,) if f_nl == m.frequency_hz else tuple(sorted((m.frequency_hz, f_nl)))


TUNINGS: Final[tuple[Tuning, ...]] = (
    Tuning('pendulum', 'sqrt(g/(L + rigging_offset_m)) from the cable length', True,
           lambda m: (pendulum_hz(length_m=m.length_m),)),
    Tuning('frequency', 'the fixed frequency_hz', False, lambda m: (m.frequency_hz,)),
    Tuning('double_pendulum', 'both modes of hook and payload (cable_length_2 or '
           'second_length_m, mass_ratio)', True,
           lambda m: double_pendulum_hz(hook_length_m=m.length_m,
                                        rigging_length_m=m.second_length_m,
                                        mass_ratio=m.mass_ratio)),
    Tuning('slung_load', 'sqrt(g(1 + mass_ratio)/L), an attitude-commanded vehicle', True,
           lambda m: (slung_load_hz(length_m=m.length_m, mass_ratio=m.mass_ratio),)),
    Tuning('duffing', 'frequency_hz and its Duffing backbone at duffing_amplitude', False,
           _duffing_modes),
    Tuning('measured', 'the live estimate from the swing input (as an equivalent pendulum)',
           True, lambda m: (pendulum_hz(length_m=m.length_m),)),
)
TUNING_BY_NAME: Final = {t.name: t for t in TUNINGS}
TUNING_NAMES: Final = tuple(TUNING_BY_NAME)
