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
point-mass double pendulum (docs/theory.md 6.2).  The cable length is fixed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.params import param
from vib_smoother_ros.plants.base import Compiled, DriveParams, Joints
from vib_smoother_ros.plants.kernels import SlungBeam, beam_mass_matrix
from vib_smoother_ros.types import G

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray


@dataclass(frozen=True, slots=True)
class BeamParams(DriveParams):
    """Geometry and masses of the hook and the slung beam (SI units)."""

    cable_length_m: float = param(5.0, 'cable length, trolley to hook (fixed) [m]', lo=0.05,
                                  hi=500.0)
    hook_mass_kg: float = param(50.0, 'hook mass [kg]', lo=1e-3, hi=1e6)
    payload_mass_kg: float = param(500.0, 'beam mass [kg]', lo=1e-3, hi=1e6)
    rigging_length_m: float = param(2.0, 'length of each rigging cable, hook to a beam end [m]',
                                    lo=0.01, hi=100.0)
    beam_length_m: float = param(3.0, 'beam length [m]', lo=0.01, hi=100.0)

    def __post_init__(self) -> None:
        super(BeamParams, self).__post_init__()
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


class DistributedPayloadCrane(Compiled):
    """Planar trolley (``linear.x``), hook and slung beam."""

    name = 'distributed_payload'
    state_labels = ('trolley', 'trolley_v', 'hook_angle', 'beam_angle', 'hook_rate', 'beam_rate')

    def __init__(self, params: BeamParams) -> None:
        self.p = params
        self.kernel = SlungBeam(params.drive_time_constant_s, params.drive_max_acceleration,
                                params.hook_mass_kg, params.payload_mass_kg,
                                params.cable_length_m, params.centre_distance_m,
                                params.inertia_kgm2)

    def initial_state(self) -> FloatArray:
        """At rest, hanging straight down."""
        return np.zeros(6)

    def _centre(self, x: FloatArray) -> tuple[float, float, float, float]:
        """Beam centre relative to the trolley, (hx, hz down) and their rates [m, m/s]."""
        l1, d = self.p.cable_length_m, self.p.centre_distance_m
        c1, s1, c2, s2 = math.cos(x[2]), math.sin(x[2]), math.cos(x[3]), math.sin(x[3])
        return (l1 * s1 + d * s2, l1 * c1 + d * c2, l1 * c1 * x[4] + d * c2 * x[5],
                -l1 * s1 * x[4] - d * s2 * x[5])

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the beam centre seen from the trolley [rad]."""
        hx, hz, _, _ = self._centre(x)
        return abs(math.atan2(hx, hz))

    def energy(self, x: FloatArray) -> float:
        """Kinetic plus potential energy with the trolley at rest [J]."""
        p = self.p
        m1, m2, l1, d = p.hook_mass_kg, p.payload_mass_kg, p.cable_length_m, p.centre_distance_m
        w = x[4:6]
        pot = -(m1 + m2) * G * l1 * math.cos(x[2]) - m2 * G * d * math.cos(x[3])
        return float(0.5 * w @ beam_mass_matrix(x[2], x[3], self.kernel) @ w + pot)

    def cable_length(self, x: FloatArray) -> float | None:
        """The (fixed) cable length [m]."""
        return self.p.cable_length_m

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """The beam centre's position [m] (trolley at height 0)."""
        hx, hz, _, _ = self._centre(x)
        return float(x[0] + hx), 0.0, float(-hz)

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Trolley, the beam's swing seen from the trolley, the hook cable and the beam angle."""
        hx, hz, dhx, dhz = self._centre(x)
        return {'trolley': (float(x[0]), float(x[1])),
                'swing_x': (math.atan2(hx, hz), (dhx * hz - hx * dhz) / (hx * hx + hz * hz)),
                'hook_swing_x': (float(x[2]), float(x[4])),
                'beam_angle': (float(x[3]), float(x[5])),
                'cable': (self.p.cable_length_m, 0.0)}
