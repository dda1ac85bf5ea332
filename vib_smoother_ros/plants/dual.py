r"""Dual cranes: two trolleys carry a rigid bar on two cables (docs/theory.md 6.6).

**Axes.**  ``linear.x`` drives both trolleys along the bar (in-plane), ``linear.y`` both
bridges across it (out-of-plane), ``linear.z`` both hoists (up positive): one Twist axis per
direction for the pair, so one shaping kernel serves both trolleys and they stay synchronised.
``drive_mismatch`` makes the second trolley's drive slower or faster than the first, which is
what ``separation_error`` then shows.

**Geometry.**  Trolley :math:`i` at :math:`P_i`, :math:`P_{1,2} = (\mp D/2, 0, 0)` at rest
(``trolley_span_m`` :math:`D`); the cables, of length :math:`\ell`, hold the bar at
:math:`c + s_i e` with :math:`s_{1,2} = \mp a/2` (``attach_span_m`` :math:`a`, the bar's ends by
default): :math:`D = a` is the parallelogram, :math:`D \ne a` a trapezoid.

**The bar** (Newton-Euler for a slender rigid body): centre :math:`c`, unit direction :math:`e`,
mass :math:`m`, inertia :math:`I = mL^2/12` about any axis across it (spin about its own axis
carries no energy).  With :math:`q = (c, e)` the kinetic energy is
:math:`\tfrac12 m|\dot c|^2 + \tfrac12 I|\dot e|^2`, a constant diagonal mass matrix
:math:`M`; a cable force :math:`f` at :math:`c + s e` is the generalised force :math:`(f, sf)`.
The constraints :math:`\phi_i = \tfrac12(|d_i|^2 - \ell^2)`, :math:`d_i = c + s_ie - P_i`, and
:math:`\phi_e = \tfrac12(|e|^2 - 1)`, with Jacobian :math:`J`, give the multipliers from

.. math:: J M^{-1} J^T \lambda = \gamma - J M^{-1} Q, \qquad \ddot q = M^{-1}(Q + J^T\lambda),

:math:`\gamma_i = d_i\cdot\ddot P_i - |\dot d_i|^2 + \dot\ell^2 + \ell\ddot\ell
- 2\alpha\dot\phi_i - \alpha^2\phi_i`, :math:`\gamma_e = -|\dot e|^2 - 2\alpha\dot\phi_e
- \alpha^2\phi_e` (Baumgarte, as for the cables of :mod:`.kernels`, which holds these
equations compiled).  Parallel equal cables: in-plane and out-of-plane sway at
:math:`\sqrt{g/\ell}` whatever the bar, and the bifilar twist at :math:`(a/L)\sqrt{3g/\ell}`.
``planar`` keeps the bar in the x-z plane (one degree of freedom, the four-bar linkage's sway).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.params import param
from vib_smoother_ros.plants.base import Compiled, DriveParams, Joints, angle_and_rate, check_above_stop
from vib_smoother_ros.plants.kernels import DualBar
from vib_smoother_ros.types import G

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray


@dataclass(frozen=True, slots=True)
class DualCraneParams(DriveParams):
    """Trolleys, cables and bar of a dual crane (SI units)."""

    cable_length_m: float = param(5.0, 'initial length of both cables, trolley to bar [m]',
                                  lo=0.05, hi=500.0)
    bar_length_m: float = param(4.0, 'bar length [m]', lo=0.01, hi=200.0)
    bar_mass_kg: float = param(1000.0, 'bar mass (uniform) [kg]', lo=1e-3, hi=1e7)
    attach_span_m: float = param(0.0, 'distance between the cables\' attachments on the bar, '
                                 'centred (0: the bar\'s ends) [m]', lo=0.0, hi=200.0)
    trolley_span_m: float = param(0.0, 'distance between the trolleys (0: the attachment '
                                  'span, parallel cables; else a trapezoid) [m]', lo=0.0,
                                  hi=400.0)
    drive_mismatch: float = param(0.0, 'relative error of the second trolley\'s drive time '
                                  'constant [-]', lo=-0.5, hi=1.0)
    damping_per_s: float = param(0.0, 'viscous drag per unit mass on the bar [1/s]', lo=0.0,
                                 hi=100.0)
    min_cable_m: float = param(0.5, 'the hoists stop at this cable length [m]', lo=0.01,
                               hi=100.0)
    planar: bool = param(False, 'motion in the x-z plane only (y commands ignored)')

    def __post_init__(self) -> None:
        super(DualCraneParams, self).__post_init__()
        check_above_stop(self.cable_length_m, self.min_cable_m)
        if self.attach_m > self.bar_length_m:
            raise ValueError('attach_span_m must not exceed bar_length_m')
        if self.reach_m >= self.cable_length_m:
            raise ValueError('the cables cannot reach: |trolley_span_m - attach_span_m| / 2 '
                             'must be below cable_length_m')
        if self.reach_m >= self.min_cable_m:  # hoisted to the stop, the cables would pull level
            raise ValueError(f'min_cable_m ({self.min_cable_m:g} m) must be longer than '
                             f'|trolley_span_m - attach_span_m| / 2 ({self.reach_m:g} m): hoisted '
                             'to the stop, the cables would pull level with the bar')

    @property
    def attach_m(self) -> float:
        """Attachment span a [m]."""
        return self.attach_span_m or self.bar_length_m

    @property
    def span_m(self) -> float:
        """Trolley span D [m]."""
        return self.trolley_span_m or self.attach_m

    @property
    def reach_m(self) -> float:
        """Horizontal offset of each cable, |D - a| / 2 [m]: the shortest cable that reaches
        the bar."""
        return abs(self.span_m - self.attach_m) / 2

    @property
    def inertia_kgm2(self) -> float:
        """The bar's inertia about its centre, across it, I = m L^2 / 12 [kg m^2]."""
        return self.bar_mass_kg * self.bar_length_m**2 / 12.0


class DualCrane(Compiled):
    """Two trolleys with hoists and a slung bar (module docstring)."""

    name = 'dual_crane'
    state_labels = ('trolley_1', 'bridge_1', 'trolley_2', 'bridge_2', 'trolley_1_v',
                    'bridge_1_v', 'trolley_2_v', 'bridge_2_v', 'cable', 'cable_rate',
                    'bar_x', 'bar_y', 'bar_z', 'dir_x', 'dir_y', 'dir_z',
                    'bar_vx', 'bar_vy', 'bar_vz', 'dir_vx', 'dir_vy', 'dir_vz')

    def __init__(self, params: DualCraneParams) -> None:
        self.p = params
        self.kernel = DualBar(
            params.planar, params.drive_time_constant_s,
            params.drive_time_constant_s * (1.0 + params.drive_mismatch),
            params.drive_max_acceleration, params.min_cable_m, -params.attach_m / 2,
            params.attach_m / 2, params.bar_mass_kg, params.inertia_kgm2, params.damping_per_s)

    def initial_state(self) -> FloatArray:
        """At rest, the bar hanging level below the trolleys."""
        p = self.p
        x = np.zeros(22)
        x[0], x[2] = -p.span_m / 2, p.span_m / 2
        x[8] = p.cable_length_m
        x[12] = -math.sqrt(p.cable_length_m**2 - p.reach_m**2)
        x[13] = 1.0
        return x

    def _trolleys(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Trolley positions and velocities, (2, 3) each [m, m/s]."""
        pos = np.array([[x[0], x[1], 0.0], [x[2], x[3], 0.0]])
        vel = np.array([[x[4], x[5], 0.0], [x[6], x[7], 0.0]])
        return pos, vel

    def _hang(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The bar's centre seen from the trolleys' midpoint, and its rate [m, m/s]."""
        pos, vel = self._trolleys(x)
        return x[10:13] - pos.mean(axis=0), x[16:19] - vel.mean(axis=0)

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the bar's centre seen from the trolleys' midpoint [rad]."""
        r, _ = self._hang(x)
        return math.atan2(math.hypot(r[0], r[1]), -r[2])

    def energy(self, x: FloatArray) -> float:
        """Kinetic plus potential energy of the bar [J]."""
        p = self.p
        return float(0.5 * p.bar_mass_kg * x[16:19] @ x[16:19] + 0.5 * p.inertia_kgm2
                     * x[19:22] @ x[19:22] + G * p.bar_mass_kg * x[12])

    def cable_length(self, x: FloatArray) -> float | None:
        """Both cables' length [m]."""
        return float(x[8])

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """The bar's centre [m]."""
        return float(x[10]), float(x[11]), float(x[12])

    def attitude(self, x: FloatArray) -> tuple[float, float, float, float]:
        """The bar's yaw and pitch [rad] and their rates [rad/s] (x along the bar at rest)."""
        e, ed = x[13:16], x[19:22]
        h2 = e[0] * e[0] + e[1] * e[1]
        h = math.sqrt(h2)
        yaw_rate = (e[0] * ed[1] - e[1] * ed[0]) / h2
        pitch_rate = (ed[2] * h2 - e[2] * (e[0] * ed[0] + e[1] * ed[1])) / (h * (h2 + e[2]**2))
        return math.atan2(e[1], e[0]), math.atan2(e[2], h), yaw_rate, pitch_rate

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Both trolleys and bridges, the cables, the bar's swing, yaw and pitch, and the
        trolleys' separation error (distance minus ``trolley_span_m``)."""
        pos, vel = self._trolleys(x)
        r, rd = self._hang(x)
        yaw, pitch, yaw_rate, pitch_rate = self.attitude(x)
        sep = pos[1] - pos[0]
        dist = float(np.linalg.norm(sep))
        return {'trolley_1': (float(x[0]), float(x[4])), 'bridge_1': (float(x[1]), float(x[5])),
                'trolley_2': (float(x[2]), float(x[6])), 'bridge_2': (float(x[3]), float(x[7])),
                'cable': (float(x[8]), float(x[9])),
                'swing_x': angle_and_rate(r, rd, 0), 'swing_y': angle_and_rate(r, rd, 1),
                'bar_yaw': (yaw, yaw_rate), 'bar_pitch': (pitch, pitch_rate),
                'separation_error': (dist - self.p.span_m,
                                     float(sep @ (vel[1] - vel[0])) / dist)}
