r"""Bridge crane carrying a distributed-mass payload: a slender beam slung from the hook (planar).

Hook mass :math:`m_1` on a cable :math:`l_1` (angle :math:`\theta_1`); a uniform beam of mass
:math:`m_2`, length :math:`L` hangs from the hook by two rigging cables of length :math:`l_2` to its
ends, so it pivots rigidly about the hook with its centre at :math:`d = \sqrt{l_2^2 - L^2/4}` and
centroidal inertia :math:`J_c = m_2L^2/12` (angle :math:`\theta_2`).  Lagrange's equations with the
trolley acceleration :math:`a` prescribed:

.. math::
    (m_1+m_2)l_1^2\ddot\theta_1 + m_2l_1d\cos(\theta_1-\theta_2)\ddot\theta_2
      + m_2l_1d\sin(\theta_1-\theta_2)\dot\theta_2^2 + (m_1+m_2)gl_1\sin\theta_1
      = -(m_1+m_2)l_1a\cos\theta_1

    m_2l_1d\cos(\theta_1-\theta_2)\ddot\theta_1 + (m_2d^2+J_c)\ddot\theta_2
      - m_2l_1d\sin(\theta_1-\theta_2)\dot\theta_1^2 + m_2gd\sin\theta_2 = -m_2da\cos\theta_2

Both the pendulum mode and the payload's pitching mode matter; with :math:`J_c = 0` this is the
point-mass double pendulum (theory.md section 5.1, item 3.3).  The cable length is fixed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.plants.base import G, VelocityDrive, require_positive

if TYPE_CHECKING:
    from vib_smoother_ros.shaping.kernels import FloatArray


@dataclass(frozen=True, slots=True)
class BeamParams:
    """Geometry and masses of the hook and the slung beam (SI units)."""

    cable_length_m: float = 5.0
    hook_mass_kg: float = 50.0
    payload_mass_kg: float = 500.0
    rigging_length_m: float = 2.0
    beam_length_m: float = 3.0

    def __post_init__(self) -> None:
        require_positive(self, ('cable_length_m', 'hook_mass_kg', 'payload_mass_kg',
                                'rigging_length_m', 'beam_length_m'))
        if self.beam_length_m >= 2.0 * self.rigging_length_m:
            raise ValueError('beam_length_m must be shorter than twice rigging_length_m')

    @property
    def centre_distance_m(self) -> float:
        """Hook to beam centre, d [m]."""
        return math.sqrt(self.rigging_length_m**2 - self.beam_length_m**2 / 4.0)

    @property
    def inertia_kgm2(self) -> float:
        """Centroidal inertia of the uniform beam in its plane, J_c [kg m^2]."""
        return self.payload_mass_kg * self.beam_length_m**2 / 12.0


class DistributedPayloadCrane:
    """Planar trolley (``linear.x``), hook and slung beam."""

    name = 'distributed_payload'
    state_labels = ('trolley', 'trolley_v', 'hook_angle', 'beam_angle', 'hook_rate', 'beam_rate')

    def __init__(self, params: BeamParams, drive: VelocityDrive) -> None:
        self.p = params
        self.drive = drive

    def initial_state(self) -> FloatArray:
        """At rest, hanging straight down."""
        return np.zeros(6)

    def _matrices(self, x: FloatArray) -> tuple[FloatArray, float, float, float, float]:
        p = self.p
        m1, m2, l1, d = p.hook_mass_kg, p.payload_mass_kg, p.cable_length_m, p.centre_distance_m
        c = math.cos(x[2] - x[3])
        mass = np.array([[(m1 + m2) * l1 * l1, m2 * l1 * d * c],
                         [m2 * l1 * d * c, m2 * d * d + p.inertia_kgm2]])
        return mass, m1, m2, l1, d

    def rhs(self, t_s: float, x: FloatArray, command: FloatArray) -> FloatArray:
        """Trolley drive and Lagrange's equations (module docstring)."""
        a = self.drive.acceleration(float(command[0]), x[1])
        mass, m1, m2, l1, d = self._matrices(x)
        th1, th2, w1, w2 = x[2], x[3], x[4], x[5]
        s = math.sin(th1 - th2)
        f = np.array([
            -m2 * l1 * d * s * w2 * w2 - (m1 + m2) * G * l1 * math.sin(th1)
            - (m1 + m2) * l1 * a * math.cos(th1),
            m2 * l1 * d * s * w1 * w1 - m2 * G * d * math.sin(th2) - m2 * d * a * math.cos(th2)])
        acc = np.linalg.solve(mass, f)
        return np.array([x[1], a, w1, w2, acc[0], acc[1]])

    def swing(self, x: FloatArray) -> float:
        """Angle of the beam centre seen from the trolley [rad]."""
        l1, d = self.p.cable_length_m, self.p.centre_distance_m
        hx = l1 * math.sin(x[2]) + d * math.sin(x[3])
        hz = l1 * math.cos(x[2]) + d * math.cos(x[3])
        return abs(math.atan2(hx, hz))

    def energy(self, x: FloatArray) -> float:
        """Kinetic plus potential energy with the trolley at rest [J]."""
        mass, m1, m2, l1, d = self._matrices(x)
        w = x[4:6]
        pot = -(m1 + m2) * G * l1 * math.cos(x[2]) - m2 * G * d * math.cos(x[3])
        return float(0.5 * w @ mass @ w + pot)

    def outputs(self, x: FloatArray) -> dict[str, float]:
        """Trolley position, hook and beam angles and rates, cable length."""
        return {'trolley': x[0], 'swing_x': x[2], 'swing_x_rate': x[4], 'beam_angle': x[3],
                'beam_rate': x[5], 'cable_length': self.p.cable_length_m,
                'payload_x': x[0] + self.p.cable_length_m * math.sin(x[2])
                + self.p.centre_distance_m * math.sin(x[3])}
