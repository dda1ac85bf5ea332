r"""Cranes as cable-constrained point masses (:mod:`.kernels`, compiled).

* :class:`BridgeCrane` -- trolley (``linear.x``) and bridge (``linear.y``) carry the suspension
  point; the hoist (``linear.z``, up positive) changes the cable length; one load (single
  pendulum) or hook plus payload on rigging (double pendulum); planar or 3-D; viscous damping and
  wind (constant force plus gusts) on the load.
* :class:`TowerCrane` -- slewing (``angular.z``) and trolley travel along the jib (``linear.x``)
  carry the suspension point at :math:`r(\cos\gamma, \sin\gamma, 0)`; swing is reported in the
  rotating jib frame (radial, tangential), where the centrifugal and Coriolis couplings appear.

Swing angles are measured from the downward vertical: ``swing_x`` = atan2(r_x, -r_z) for the
vector r from the suspension point to the payload, and likewise in y (the swing measure of
:mod:`.base`); a double pendulum also reports its hook cable as ``hook_swing_x``/``_y``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.params import param
from vib_smoother_ros.plants.base import Compiled, DriveParams, Joints, angle_and_rate, check_above_stop
from vib_smoother_ros.plants.kernels import SuspendedLoad, suspension_point
from vib_smoother_ros.types import G

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

_AT_REST = np.zeros(6)  # the command under which the suspension point's motion is read

@dataclass(frozen=True, slots=True)
class LoadParams(DriveParams):
    """A bridge crane's hanging part: cable, masses, damping, wind (SI units)."""

    cable_length_m: float = param(5.0, 'initial cable length, suspension point to hook [m]',
                                  lo=0.05, hi=500.0)
    hook_mass_kg: float = param(50.0, 'hook mass (double pendulum) [kg]', lo=1e-3, hi=1e6)
    payload_mass_kg: float = param(500.0, 'payload mass [kg]', lo=1e-3, hi=1e6)
    hook_offset_m: float = param(0.0, 'hook block and slings below the cable end, to the load '
                                 '(not in the published cable length: what identify finds as '
                                 'the rigging offset) [m]', lo=0.0, hi=50.0)
    damping_per_s: float = param(0.0, 'viscous drag per unit mass on the load [1/s]', lo=0.0,
                                 hi=100.0)
    wind_force_x_n: float = param(0.0, 'constant wind force on the payload along x [N]',
                                  lo=-1e6, hi=1e6)
    wind_force_y_n: float = param(0.0, 'constant wind force on the payload along y [N]',
                                  lo=-1e6, hi=1e6)
    gust_force_n: float = param(0.0, 'amplitude of a sinusoidal gust along x [N]', lo=0.0,
                                hi=1e6)
    gust_period_s: float = param(7.0, 'period of the gust [s]', lo=0.01, hi=1e4)
    min_cable_m: float = param(0.5, 'the hoist stops at this cable length [m]', lo=0.01,
                               hi=100.0)
    planar: bool = param(False, 'motion in the x-z plane only (y commands ignored)')

    def __post_init__(self) -> None:
        super(LoadParams, self).__post_init__()
        check_above_stop(self.cable_length_m, self.min_cable_m)

    @property
    def rigging_m(self) -> float:
        """Hook-to-payload rigging length [m]; 0 for a single pendulum."""
        return 0.0


@dataclass(frozen=True, slots=True)
class DoublePendulumParams(LoadParams):
    """A bridge crane carrying a payload on rigging below the hook (double pendulum)."""

    hook_mass_kg: float = param(100.0, 'hook mass [kg]', lo=1e-3, hi=1e6)
    rigging_length_m: float = param(1.5, 'rigging length, hook to payload [m]', lo=0.01,
                                    hi=100.0)

    @property
    def rigging_m(self) -> float:
        """Hook-to-payload rigging length [m]."""
        return self.rigging_length_m


@dataclass(frozen=True, slots=True)
class TowerCraneParams(LoadParams):
    """A tower crane: jib radius and slew drive besides the load."""

    cable_length_m: float = param(10.0, 'initial cable length, trolley to hook [m]', lo=0.05,
                                  hi=500.0)
    radius_m: float = param(20.0, 'initial trolley radius along the jib [m]', lo=0.1, hi=200.0)
    slew_time_constant_s: float = param(0.1, 'velocity-loop time constant of the slew drive [s]',
                                        lo=1e-4, hi=10.0)
    slew_max_acceleration: float = param(0.5, 'acceleration limit of the slew drive [rad/s^2]',
                                         lo=1e-4, hi=100.0)


class _Suspended(Compiled):
    """Shared machinery: the drives carry the suspension point, load particles hang below it.

    The equations of motion are compiled (:func:`~.kernels.suspended_rhs` with this crane's
    :class:`~.kernels.SuspendedLoad` constants, the ``kernel`` attribute).
    """

    name = 'suspended'
    drive_labels: tuple[str, ...] = ()
    _cable_index = 4
    _tower = False

    def __init__(self, params: LoadParams) -> None:
        self.p = params
        rigging = params.rigging_m
        self.n = 2 if rigging > 0.0 else 1
        masses = [params.hook_mass_kg, params.payload_mass_kg] if self.n == 2 else [
            params.payload_mass_kg]
        self.masses = np.array(masses)
        self.state_labels = (*self.drive_labels, *(
            f'{q}{k}_{ax}' for q in ('p', 'v') for k in range(1, self.n + 1) for ax in 'xyz'))
        self._nd = len(self.drive_labels)
        self._lengths = [params.cable_length_m + params.hook_offset_m] + (
            [rigging] if self.n == 2 else [])
        slew = (params.slew_time_constant_s, params.slew_max_acceleration) if isinstance(
            params, TowerCraneParams) else (1.0, 1.0)
        self.kernel = SuspendedLoad(
            self._tower, params.planar, params.drive_time_constant_s,
            params.drive_max_acceleration, *slew, params.min_cable_m, params.hook_offset_m,
            rigging, params.hook_mass_kg, params.payload_mass_kg, params.damping_per_s,
            params.wind_force_x_n, params.wind_force_y_n, params.gust_force_n,
            params.gust_period_s)

    def _init_drives(self, x: FloatArray) -> None:
        x[self._cable_index] = self.p.cable_length_m

    def initial_state(self) -> FloatArray:
        """At rest, the load hanging straight below the suspension point."""
        x = np.zeros(self._nd + 6 * self.n)
        self._init_drives(x)
        s, _ = self._pivot(x)
        z = s[2]
        for k, ell in enumerate(self._lengths):
            z -= ell
            x[self._nd + 3 * k: self._nd + 3 * k + 3] = (s[0], s[1], z)
        return x

    def _pivot(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        s, sd, _, _ = suspension_point(x, _AT_REST, self.kernel)
        return s, sd

    def _particles(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        nd, n = self._nd, self.n
        return (x[nd:nd + 3 * n].reshape(n, 3), x[nd + 3 * n:].reshape(n, 3))

    def swing_angles(self, x: FloatArray) -> tuple[float, float]:
        """Swing of the load (its centre of mass seen from the suspension point), x and y [rad]."""
        s, _ = self._pivot(x)
        r = self._particles(x)[0][-1] - s
        return math.atan2(r[0], -r[2]), math.atan2(r[1], -r[2])

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the payload seen from the suspension point [rad]."""
        s, _ = self._pivot(x)
        r = self._particles(x)[0][-1] - s
        return math.atan2(math.hypot(r[0], r[1]), -r[2])

    def energy(self, x: FloatArray) -> float:
        """Kinetic plus potential energy of the load particles [J]."""
        p, v = self._particles(x)
        return float(0.5 * (self.masses * (v * v).sum(axis=1)).sum() + G * (self.masses
                                                                              * p[:, 2]).sum())

    def cable_length(self, x: FloatArray) -> float | None:
        """The hoist cable's length [m]."""
        return float(x[self._cable_index])

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """The payload's position [m]."""
        p = self._particles(x)[0][-1]
        return float(p[0]), float(p[1]), float(p[2])

    def _load_joints(self, x: FloatArray) -> Joints:
        p, v = self._particles(x)
        s, sd = self._pivot(x)
        r, rd = p[-1] - s, v[-1] - sd
        out = {'swing_x': angle_and_rate(r, rd, 0), 'swing_y': angle_and_rate(r, rd, 1),
               'cable': (float(x[self._cable_index]), float(x[self._cable_index + 1]))}
        if self.n == 2:
            r, rd = p[0] - s, v[0] - sd
            hx, hy = angle_and_rate(r, rd, 0), angle_and_rate(r, rd, 1)
            out['hook_swing_x'], out['hook_swing_y'] = hx, hy
            r, rd = p[1] - p[0], v[1] - v[0]  # the rigging, relative to the hook cable (URDF)
            rx, ry = angle_and_rate(r, rd, 0), angle_and_rate(r, rd, 1)
            out['rigging_swing_x'] = (rx[0] - hx[0], rx[1] - hx[1])
            out['rigging_swing_y'] = (ry[0] - hy[0], ry[1] - hy[1])
            out['rigging'] = (self._lengths[1], 0.0)
        return out


class BridgeCrane(_Suspended):
    """Bridge crane: trolley x and bridge y drives, hoist, single or double pendulum."""

    name = 'bridge_crane'
    drive_labels = ('trolley', 'bridge', 'trolley_v', 'bridge_v', 'cable', 'cable_rate')

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Trolley, bridge and hoist cable; the payload's swing (and the hook's, double)."""
        return {'trolley': (float(x[0]), float(x[2])), 'bridge': (float(x[1]), float(x[3])),
                **self._load_joints(x)}


class TowerCrane(_Suspended):
    """Tower crane: slew angle and trolley radius carry the suspension point; hoist."""

    name = 'tower_crane'
    drive_labels = ('slew', 'radius', 'slew_rate', 'radius_rate', 'cable', 'cable_rate')
    _tower = True

    def __init__(self, params: TowerCraneParams) -> None:
        if params.planar:  # the slew carries the suspension point round a circle
            raise ValueError('planar is for bridge cranes: a slewing jib moves the load in 3-D')
        super().__init__(params)
        self.radius_m = params.radius_m

    def _init_drives(self, x: FloatArray) -> None:
        x[1] = self.radius_m
        x[4] = self.p.cable_length_m

    def jib_swing(self, x: FloatArray) -> tuple[float, float]:
        """Swing of the payload in the rotating jib frame: (radial, tangential) [rad]."""
        g = x[0]
        s, _ = self._pivot(x)
        r = self._particles(x)[0][-1] - s
        radial = r[0] * math.cos(g) + r[1] * math.sin(g)
        tangential = -r[0] * math.sin(g) + r[1] * math.cos(g)
        return math.atan2(radial, -r[2]), math.atan2(tangential, -r[2])

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Slew, trolley radius and hoist cable; payload swing in the world and jib frames."""
        radial, tangential = self.jib_swing(x)
        h = 1e-6  # the jib-frame rates by a central difference along the motion
        step = h * self.rhs(0.0, x, command)
        xf, xb = x + step, x - step
        (rf, tf), (rb, tb) = self.jib_swing(xf), self.jib_swing(xb)
        return {'slew': (float(x[0]), float(x[2])), 'radius': (float(x[1]), float(x[3])),
                'swing_radial': (radial, (rf - rb) / (2 * h)),
                'swing_tangential': (tangential, (tf - tb) / (2 * h)), **self._load_joints(x)}
