r"""Flexible link on a rotating joint: first bending mode as a linear, Duffing or coupled oscillator.

The joint angle :math:`\gamma` follows an ``angular.z`` rate command through a drive; the link's
modal coordinates (tip deflection per mode, normalised mode shapes) obey (Huang 2023, Eqs. 1.17,
1.92; theory.md 5.5)

.. math::
    \ddot q_1 + 2\zeta_1\omega_1\dot q_1 + \omega_1^2 q_1
        + \varepsilon(\eta_{11}q_1^3 + \eta_{12}q_1q_2^2 + \eta_{13}q_1^2q_2 + \eta_{14}q_2^3)
        = -\Gamma_1\ddot\gamma

    \ddot q_2 + 2\zeta_2\omega_2\dot q_2 + \omega_2^2 q_2
        + \varepsilon(\eta_{21}q_1^3 + \eta_{22}q_1q_2^2 + \eta_{23}q_1^2q_2 + \eta_{24}q_2^3)
        = -\Gamma_2\ddot\gamma

``model = 'linear'`` keeps the first mode with :math:`\varepsilon = 0`; ``'duffing'`` uses
:math:`\eta_{11} = \omega_1^2` (the book's :math:`\ddot x + \omega_0^2x + \varepsilon\omega_0^2x^3`);
``'coupled_duffing'`` keeps both modes with the given :math:`\eta`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from vib_smoother_ros.plants.base import VelocityDrive
    from vib_smoother_ros.shaping.kernels import FloatArray

MODELS = ('linear', 'duffing', 'coupled_duffing')


@dataclass(frozen=True, slots=True)
class LinkParams:
    """Modal parameters of the link (frequencies in Hz, participation in m per rad/s^2)."""

    model: str = 'linear'
    frequency_hz: float = 5.0
    damping_ratio: float = 0.01
    participation_m: float = 0.05
    epsilon: float = 0.0
    frequency2_hz: float = 30.0
    damping2_ratio: float = 0.01
    participation2_m: float = 0.01
    eta: tuple[float, ...] = (1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f'model must be one of {", ".join(MODELS)}, got {self.model!r}')
        for name in ('frequency_hz', 'frequency2_hz'):
            if not getattr(self, name) > 0.0:
                raise ValueError(f'{name} must be positive')
        if len(self.eta) != 8:
            raise ValueError('eta needs 8 coefficients (eta11..eta14, eta21..eta24)')


class FlexibleLink:
    """Rotating joint (``angular.z``) and a flexible link's bending mode(s)."""

    name = 'flexible_link'
    state_labels = ('joint', 'joint_rate', 'q1', 'q1_rate', 'q2', 'q2_rate')

    def __init__(self, params: LinkParams, drive: VelocityDrive) -> None:
        self.p = params
        self.drive = drive
        self.w1 = 2 * math.pi * params.frequency_hz
        self.w2 = 2 * math.pi * params.frequency2_hz
        if params.model == 'duffing':
            self.eta = np.array([self.w1**2, 0, 0, 0, 0, 0, 0, 0], dtype=float)
        else:
            self.eta = np.asarray(params.eta, dtype=float)
        self.two = params.model == 'coupled_duffing'
        self.eps = 0.0 if params.model == 'linear' else params.epsilon
        f_top = max(params.frequency_hz, params.frequency2_hz if self.two else 0.0)
        self.max_step_s = min(0.005, 1.0 / (400.0 * f_top))  # RK4 substep: 400 per period

    def initial_state(self) -> FloatArray:
        """At rest, undeflected."""
        return np.zeros(6)

    def rhs(self, t_s: float, x: FloatArray, command: FloatArray) -> FloatArray:
        """Joint drive and the modal equations (module docstring)."""
        p, e, eps = self.p, self.eta, self.eps
        gdd = self.drive.acceleration(float(command[5]), x[1])
        q1, v1, q2, v2 = x[2], x[3], x[4], x[5]
        c1 = eps * (e[0] * q1**3 + e[1] * q1 * q2**2 + e[2] * q1**2 * q2 + e[3] * q2**3)
        a1 = -2 * p.damping_ratio * self.w1 * v1 - self.w1**2 * q1 - c1 - p.participation_m * gdd
        if self.two:
            c2 = eps * (e[4] * q1**3 + e[5] * q1 * q2**2 + e[6] * q1**2 * q2 + e[7] * q2**3)
            a2 = (-2 * p.damping2_ratio * self.w2 * v2 - self.w2**2 * q2 - c2
                  - p.participation2_m * gdd)
        else:
            a2 = 0.0
        return np.array([x[1], gdd, v1, a1, v2, a2])

    def nonlinear_frequencies_hz(self, a1: float, a2: float = 0.0) -> tuple[float, float]:
        r"""Amplitude-corrected modal frequencies [Hz] (multiple scales, theory.md 2.7).

        :math:`\Omega_1 = \omega_1 + \varepsilon(3\eta_{11}a_1^2 + 2\eta_{12}a_2^2)/(8\omega_1)`,
        :math:`\Omega_2 = \omega_2 + \varepsilon(2\eta_{23}a_1^2 + 3\eta_{24}a_2^2)/(8\omega_2)`.
        """
        e, eps = self.eta, self.eps
        o1 = self.w1 + eps * (3 * e[0] * a1**2 + 2 * e[1] * a2**2) / (8 * self.w1)
        o2 = self.w2 + eps * (2 * e[6] * a1**2 + 3 * e[7] * a2**2) / (8 * self.w2)
        return o1 / (2 * math.pi), o2 / (2 * math.pi)

    def swing(self, x: FloatArray) -> float:
        """Tip deflection magnitude |q1 + q2| [m]."""
        return abs(x[2] + x[4])

    def energy(self, x: FloatArray) -> float:
        """Modal energy per unit modal mass of the first mode (conservative for 'duffing')."""
        q1, v1 = x[2], x[3]
        return float(0.5 * v1 * v1 + 0.5 * self.w1**2 * q1 * q1 + self.eps * self.eta[0]
                     * q1**4 / 4)

    def outputs(self, x: FloatArray) -> dict[str, float]:
        """Joint angle and rate, modal deflections, tip deflection."""
        return {'joint': x[0], 'joint_rate': x[1], 'q1': x[2], 'q2': x[4],
                'tip_deflection': x[2] + x[4]}
