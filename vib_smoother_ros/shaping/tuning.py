r"""What to tune to: natural frequencies of the plants the smoother serves [Hz].

All functions are keyword-only, take SI units and return frequencies in Hz (the design functions'
unit).  Formulas: shared/docs/theory.md section 5 (standard results, checked there).
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np

G: Final = 9.81  # gravitational acceleration [m/s^2], as in the book's examples


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f'{name} must be positive and finite, got {value}')


def pendulum_hz(*, length_m: float, rigging_offset_m: float = 0.0) -> float:
    r"""Single pendulum :math:`\omega = \sqrt{g/(L + L_0)}` [Hz]; :math:`L_0` the rigging offset."""
    total = length_m + rigging_offset_m
    _positive('cable length plus rigging offset', total)
    return math.sqrt(G / total) / (2.0 * math.pi)


def double_pendulum_hz(*, hook_length_m: float, rigging_length_m: float, mass_ratio: float
                       ) -> tuple[float, float]:
    r"""Hook-and-payload double pendulum modes [Hz], low mode first.

    :math:`\omega_{1,2}^2 = \tfrac g2[(1+R)(1/l_1+1/l_2) \mp \sqrt{(1+R)^2(1/l_1+1/l_2)^2 -
    4(1+R)/(l_1l_2)}]`, :math:`R = m_2/m_1` (Singhose, Kim & Kenison 2008; theory.md 5.1).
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

    ``mass_ratio`` is :math:`m/M` (load over vehicle); theory.md section 5.3.
    """
    _positive('cable length', length_m)
    if not (math.isfinite(mass_ratio) and mass_ratio >= 0.0):
        raise ValueError(f'mass ratio must be >= 0, got {mass_ratio}')
    return math.sqrt(G * (1.0 + mass_ratio) / length_m) / (2.0 * math.pi)


def modal_frequencies(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray | None = None
                      ) -> list[tuple[float, float]]:
    r"""Modes ``[(frequency_hz, damping_ratio), ...]`` of :math:`M\ddot x + C\dot x + Kx = 0`.

    Roots of :math:`\det(M\lambda^2 + C\lambda + K) = 0`; :math:`\omega = |\lambda|`,
    :math:`\zeta = -\mathrm{Re}\,\lambda/|\lambda|` (Huang 2023, section 1.4).
    """
    m = np.atleast_2d(np.asarray(mass, dtype=np.float64))
    k = np.atleast_2d(np.asarray(stiffness, dtype=np.float64))
    n = m.shape[0]
    c = np.zeros((n, n)) if damping is None else np.atleast_2d(np.asarray(damping, dtype=float))
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    lam = np.linalg.eigvals(a)
    lam = lam[lam.imag > 0.0]
    modes = sorted((abs(x) / (2.0 * math.pi), -x.real / abs(x)) for x in lam)
    return [(float(f), float(z)) for f, z in modes]
