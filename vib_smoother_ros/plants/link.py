r"""Flexible link on a rotating joint: first bending mode as a linear, Duffing or coupled oscillator.

The joint angle :math:`\gamma` follows an ``angular.z`` rate command through a drive; the link's
modal coordinates (tip deflection per mode, normalised mode shapes) obey (Huang 2023, Eqs. 1.17,
1.92; docs/theory.md 6.3)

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

from vib_smoother_ros.params import param
from vib_smoother_ros.plants.base import Compiled, DriveParams, Joints
from vib_smoother_ros.plants.kernels import LinkModes
from vib_smoother_ros.plants.simulate import DEFAULT_STEP_S

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

MODELS = ('linear', 'duffing', 'coupled_duffing')


@dataclass(frozen=True, slots=True)
class LinkParams(DriveParams):
    """Modal parameters of the link (frequencies in Hz, participation in m per rad/s^2)."""

    drive_time_constant_s: float = param(0.02, 'velocity-loop time constant of the joint drive '
                                         '[s]', lo=1e-4, hi=10.0)
    drive_max_acceleration: float = param(50.0, 'acceleration limit of the joint drive '
                                          '[rad/s^2]', lo=1e-3, hi=1e4)
    link_model: str = param('linear', 'linear, duffing or coupled_duffing', choices=MODELS)
    frequency_hz: float = param(5.0, 'first bending mode [Hz]', lo=1e-3, hi=1e3)
    damping_ratio: float = param(0.01, 'damping ratio of the first mode [-]', lo=0.0, hi=0.99)
    participation_m: float = param(0.05, 'tip deflection per joint acceleration, mode 1 '
                                   '[m/(rad/s^2)]', lo=-10.0, hi=10.0)
    epsilon: float = param(0.0, 'cubic stiffness ratio of the Duffing modes [1/m^2]', lo=-1e4,
                           hi=1e4)
    frequency2_hz: float = param(30.0, 'second bending mode (coupled_duffing) [Hz]', lo=1e-3,
                                 hi=1e4)
    damping2_ratio: float = param(0.01, 'damping ratio of the second mode [-]', lo=0.0, hi=0.99)
    participation2_m: float = param(0.01, 'tip deflection per joint acceleration, mode 2 '
                                    '[m/(rad/s^2)]', lo=-10.0, hi=10.0)
    eta: tuple[float, ...] = param((1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0), 'cubic coupling '
                                   'coefficients eta11..eta14, eta21..eta24 (coupled_duffing)',
                                   lo=-1e9, hi=1e9)


class FlexibleLink(Compiled):
    """Rotating joint (``angular.z``) and a flexible link's bending mode(s)."""

    name = 'flexible_link'
    state_labels = ('joint', 'joint_rate', 'q1', 'q1_rate', 'q2', 'q2_rate')

    def __init__(self, params: LinkParams) -> None:
        self.p = params
        self.w1 = 2 * math.pi * params.frequency_hz
        self.w2 = 2 * math.pi * params.frequency2_hz
        if params.link_model == 'duffing':
            self.eta = np.array([self.w1**2, 0, 0, 0, 0, 0, 0, 0], dtype=float)
        else:
            self.eta = np.asarray(params.eta, dtype=float)
        self.two = params.link_model == 'coupled_duffing'
        self.eps = 0.0 if params.link_model == 'linear' else params.epsilon
        f_top = max(params.frequency_hz, params.frequency2_hz if self.two else 0.0)
        self.max_step_s = min(DEFAULT_STEP_S, 1.0 / (400.0 * f_top))  # RK4 substep: 400 per period
        self.kernel = LinkModes(
            params.drive_time_constant_s, params.drive_max_acceleration, self.two, self.w1,
            self.w2, params.damping_ratio, params.damping2_ratio, params.participation_m,
            params.participation2_m, self.eps, tuple(float(v) for v in self.eta))

    def initial_state(self) -> FloatArray:
        """At rest, undeflected."""
        return np.zeros(6)

    def nonlinear_frequencies_hz(self, a1: float, a2: float = 0.0) -> tuple[float, float]:
        r"""Amplitude-corrected modal frequencies [Hz] (multiple scales, docs/theory.md 5.4).

        :math:`\Omega_1 = \omega_1 + \varepsilon(3\eta_{11}a_1^2 + 2\eta_{12}a_2^2)/(8\omega_1)`,
        :math:`\Omega_2 = \omega_2 + \varepsilon(2\eta_{23}a_1^2 + 3\eta_{24}a_2^2)/(8\omega_2)`.
        """
        e, eps = self.eta, self.eps
        o1 = self.w1 + eps * (3 * e[0] * a1**2 + 2 * e[1] * a2**2) / (8 * self.w1)
        o2 = self.w2 + eps * (2 * e[6] * a1**2 + 3 * e[7] * a2**2) / (8 * self.w2)
        return o1 / (2 * math.pi), o2 / (2 * math.pi)

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the tip deflection's magnitude |q1 + q2| [m]."""
        return abs(x[2] + x[4])

    def energy(self, x: FloatArray) -> float:
        """Modal energy per unit modal mass of the first mode (conservative for 'duffing')."""
        q1, v1 = x[2], x[3]
        return float(0.5 * v1 * v1 + 0.5 * self.w1**2 * q1 * q1 + self.eps * self.eta[0]
                     * q1**4 / 4)

    def cable_length(self, x: FloatArray) -> float | None:
        """A link has no cable."""
        return None

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """A link carries no slung load."""
        return None

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """The joint, the modal deflections and the tip deflection [rad, m]."""
        return {'joint': (float(x[0]), float(x[1])), 'q1': (float(x[2]), float(x[3])),
                'q2': (float(x[4]), float(x[5])),
                'tip_deflection': (float(x[2] + x[4]), float(x[3] + x[5]))}
