r"""Cranes and slung loads as cable-constrained point masses (:mod:`.particles`).

* :class:`BridgeCrane` -- trolley (``linear.x``) and bridge (``linear.y``) carry the suspension
  point; the hoist (``linear.z``, up positive) changes the cable length; one load (single
  pendulum) or hook plus payload on rigging (double pendulum); planar or 3-D; viscous damping and
  wind (constant force plus gusts) on the load.
* :class:`TowerCrane` -- slewing (``angular.z``) and trolley travel along the jib (``linear.x``)
  carry the suspension point at :math:`r(\cos\gamma, \sin\gamma, 0)`; swing is reported in the
  rotating jib frame (radial, tangential), where the centrifugal and Coriolis couplings appear.
* :class:`QuadrotorSlungLoad` -- a vehicle tracks a velocity command through a model-following
  attitude loop (first order, time constant ``attitude_time_constant_s``, tilt and thrust limits);
  the load hangs from its centre of mass and pulls back on it.

Swing angles are measured from the downward vertical: ``swing_x`` = atan2(r_x, -r_z) for the
cable vector r (from suspension point to hook), and likewise in y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.plants.base import G, VelocityDrive, require_positive
from vib_smoother_ros.plants.particles import Cable, accelerations

if TYPE_CHECKING:
    from vib_smoother_ros.shaping.kernels import FloatArray


@dataclass(frozen=True, slots=True)
class LoadParams:
    """The hanging part: cable, optional rigging, masses, damping, wind (SI units)."""

    cable_length_m: float = 5.0
    rigging_length_m: float = 0.0  # 0: single pendulum; > 0: hook + payload double pendulum
    hook_mass_kg: float = 50.0
    payload_mass_kg: float = 500.0
    damping_per_s: float = 0.0  # viscous drag per unit mass on the load(s) [1/s]
    wind_force_n: tuple[float, float] = (0.0, 0.0)  # constant wind force on the payload
    gust_force_n: float = 0.0  # amplitude of a gust added along x [N]
    gust_period_s: float = 7.0
    min_cable_m: float = 0.5  # the hoist stops here
    planar: bool = False  # motion in the x-z plane only (y commands ignored)

    def __post_init__(self) -> None:
        require_positive(self, ('cable_length_m', 'hook_mass_kg', 'payload_mass_kg',
                                'min_cable_m', 'gust_period_s'))
        if self.rigging_length_m < 0.0 or self.damping_per_s < 0.0:
            raise ValueError('rigging_length_m and damping_per_s must be >= 0')

    @property
    def double(self) -> bool:
        """True for hook plus payload."""
        return self.rigging_length_m > 0.0


class _Suspended:
    """Shared machinery: pivot from drives, load particles hanging below it."""

    name = 'suspended'
    drive_labels: tuple[str, ...] = ()

    def __init__(self, load: LoadParams, drive: VelocityDrive) -> None:
        self.load = load
        self.drive = drive
        self.n = 2 if load.double else 1
        masses = [load.hook_mass_kg, load.payload_mass_kg] if load.double else [
            load.payload_mass_kg]
        self.masses = np.array(masses)
        self.inv_mass = np.r_[0.0, 1.0 / self.masses]  # particle 0 is the pivot
        nd = len(self.drive_labels)
        self.state_labels = (*self.drive_labels, *(
            f'{q}{k}_{ax}' for q in ('p', 'v') for k in range(1, self.n + 1) for ax in 'xyz'))
        self._nd = nd

    # -- to be provided by the crane type
    def _pivot(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        raise NotImplementedError

    def _pivot_acc_and_drive(self, x: FloatArray, command: FloatArray
                             ) -> tuple[FloatArray, FloatArray, float, float]:
        raise NotImplementedError

    def initial_state(self) -> FloatArray:
        x = np.zeros(self._nd + 6 * self.n)
        self._init_drives(x)
        s, _ = self._pivot(x)
        lens = [self.load.cable_length_m] + ([self.load.rigging_length_m] if self.n == 2 else [])
        z = s[2]
        for k, ell in enumerate(lens):
            z -= ell
            x[self._nd + 3 * k: self._nd + 3 * k + 3] = (s[0], s[1], z)
        return x

    def _init_drives(self, x: FloatArray) -> None:
        x[self._cable_index] = self.load.cable_length_m

    _cable_index = 0

    def _particles(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        nd, n = self._nd, self.n
        return (x[nd:nd + 3 * n].reshape(n, 3), x[nd + 3 * n:].reshape(n, 3))

    def rhs(self, t_s: float, x: FloatArray, command: FloatArray) -> FloatArray:
        """State derivative: drives, then particle velocities and accelerations."""
        s, sd = self._pivot(x)
        sdd, drive_dot, ell_rate, ell_acc = self._pivot_acc_and_drive(x, command)
        p, v = self._particles(x)
        pos = np.vstack([s, p])
        vel = np.vstack([sd, v])
        free = np.zeros_like(pos)
        free[0] = sdd
        free[1:, 2] = -G
        ld = self.load
        if ld.damping_per_s:
            free[1:] -= ld.damping_per_s * v
        wind = np.array([ld.wind_force_n[0] + ld.gust_force_n * math.sin(
            2 * math.pi * t_s / ld.gust_period_s), ld.wind_force_n[1], 0.0])
        if ld.planar:
            wind[1] = 0.0
        free[-1] += wind / self.masses[-1]
        cables = [Cable(1, 0, float(x[self._cable_index]), ell_rate, ell_acc)]
        if self.n == 2:
            cables.append(Cable(2, 1, ld.rigging_length_m))
        acc = accelerations(pos, vel, self.inv_mass, free, cables)
        return np.concatenate([drive_dot, v.ravel(), acc[1:].ravel()])

    def _hoist(self, x: FloatArray, command: FloatArray, i_len: int, i_rate: int
               ) -> tuple[float, float]:
        """Hoist drive: cable length rate and acceleration (up command shortens the cable)."""
        ell, rate = x[i_len], x[i_rate]
        acc = self.drive.acceleration(-float(command[2]), rate)
        if ell <= self.load.min_cable_m and rate + acc * 1e-3 < 0.0:
            acc = -rate / self.drive.time_constant_s  # stop at the top limit
        return float(rate), float(acc)

    def cable_vector(self, x: FloatArray) -> FloatArray:
        """Vector from the suspension point to the hook (first load particle) [m]."""
        s, _ = self._pivot(x)
        return self._particles(x)[0][0] - s

    def swing_angles(self, x: FloatArray) -> tuple[float, float]:
        """Swing of the upper cable from vertical, in x and y [rad]."""
        r = self.cable_vector(x)
        return math.atan2(r[0], -r[2]), math.atan2(r[1], -r[2])

    def swing(self, x: FloatArray) -> float:
        """Swing magnitude of the payload as seen from the suspension point [rad]."""
        s, _ = self._pivot(x)
        r = self._particles(x)[0][-1] - s
        return math.atan2(math.hypot(r[0], r[1]), -r[2])

    def energy(self, x: FloatArray) -> float:
        """Kinetic plus potential energy of the load particles [J]."""
        p, v = self._particles(x)
        return float(0.5 * (self.masses * (v * v).sum(axis=1)).sum() + G * (self.masses
                                                                              * p[:, 2]).sum())

    def _load_outputs(self, x: FloatArray) -> dict[str, float]:
        p, v = self._particles(x)
        sx, sy = self.swing_angles(x)
        r = self.cable_vector(x)
        _s, sd = self._pivot(x)
        rd = v[0] - sd
        h2 = r[0] ** 2 + r[2] ** 2
        out = {'swing_x': sx, 'swing_y': sy,
               'swing_x_rate': (rd[0] * -r[2] + r[0] * rd[2]) / h2 if h2 else 0.0,
               'swing_y_rate': (rd[1] * -r[2] + r[1] * rd[2]) / (r[1] ** 2 + r[2] ** 2),
               'cable_length': float(x[self._cable_index]),
               'payload_x': p[-1, 0], 'payload_y': p[-1, 1], 'payload_z': p[-1, 2]}
        if self.n == 2:
            rr = p[1] - p[0]
            out['payload_swing_x'] = math.atan2(rr[0], -rr[2])
            out['payload_swing_y'] = math.atan2(rr[1], -rr[2])
        return out


class BridgeCrane(_Suspended):
    """Bridge crane: trolley x and bridge y drives, hoist, single or double pendulum."""

    name = 'bridge_crane'
    drive_labels = ('trolley', 'bridge', 'trolley_v', 'bridge_v', 'cable', 'cable_rate')
    _cable_index = 4

    def _pivot(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.array([x[0], x[1], 0.0]), np.array([x[2], x[3], 0.0])

    def _pivot_acc_and_drive(self, x: FloatArray, command: FloatArray
                             ) -> tuple[FloatArray, FloatArray, float, float]:
        ax = self.drive.acceleration(float(command[0]), x[2])
        ay = 0.0 if self.load.planar else self.drive.acceleration(float(command[1]), x[3])
        rate, acc = self._hoist(x, command, 4, 5)
        return (np.array([ax, ay, 0.0]), np.array([x[2], x[3], ax, ay, rate, acc]), rate, acc)

    def outputs(self, x: FloatArray) -> dict[str, float]:
        """Trolley and bridge positions, swing angles and rates, cable length, payload position."""
        return {'trolley': x[0], 'bridge': x[1], **self._load_outputs(x)}


class TowerCrane(_Suspended):
    """Tower crane: slew angle and trolley radius carry the suspension point; hoist."""

    name = 'tower_crane'
    drive_labels = ('slew', 'radius', 'slew_rate', 'radius_rate', 'cable', 'cable_rate')
    _cable_index = 4

    def __init__(self, load: LoadParams, drive: VelocityDrive, *, radius_m: float = 20.0,
                 slew_drive: VelocityDrive | None = None) -> None:
        super().__init__(load, drive)
        self.radius_m = radius_m
        self.slew_drive = slew_drive or VelocityDrive(0.1, 0.5)

    def _init_drives(self, x: FloatArray) -> None:
        x[1] = self.radius_m
        x[4] = self.load.cable_length_m

    def _pivot(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        g, r, gd, rd = x[0], x[1], x[2], x[3]
        er = np.array([math.cos(g), math.sin(g), 0.0])
        et = np.array([-math.sin(g), math.cos(g), 0.0])
        return r * er, rd * er + r * gd * et

    def _pivot_acc_and_drive(self, x: FloatArray, command: FloatArray
                             ) -> tuple[FloatArray, FloatArray, float, float]:
        g, r, gd, rd = x[0], x[1], x[2], x[3]
        gdd = self.slew_drive.acceleration(float(command[5]), gd)
        rdd = self.drive.acceleration(float(command[0]), rd)
        er = np.array([math.cos(g), math.sin(g), 0.0])
        et = np.array([-math.sin(g), math.cos(g), 0.0])
        sdd = (rdd - r * gd * gd) * er + (r * gdd + 2 * rd * gd) * et
        rate, acc = self._hoist(x, command, 4, 5)
        return sdd, np.array([gd, rd, gdd, rdd, rate, acc]), rate, acc

    def jib_swing(self, x: FloatArray) -> tuple[float, float]:
        """Swing in the rotating jib frame: (radial, tangential) [rad]."""
        g = x[0]
        r = self.cable_vector(x)
        radial = r[0] * math.cos(g) + r[1] * math.sin(g)
        tangential = -r[0] * math.sin(g) + r[1] * math.cos(g)
        return math.atan2(radial, -r[2]), math.atan2(tangential, -r[2])

    def outputs(self, x: FloatArray) -> dict[str, float]:
        """Slew angle, trolley radius, jib-frame swing, cable length, payload position."""
        radial, tangential = self.jib_swing(x)
        return {'slew': x[0], 'radius': x[1], 'swing_radial': radial,
                'swing_tangential': tangential, **self._load_outputs(x)}


@dataclass(frozen=True, slots=True)
class QuadrotorParams:
    """Vehicle, load and loops of a quadrotor with a slung load (SI units)."""

    vehicle_mass_kg: float = 1.5
    load_mass_kg: float = 0.3
    cable_length_m: float = 1.0
    attitude_time_constant_s: float = 0.1
    velocity_time_constant_s: float = 1.0  # outer loop: tilt = dv / (g * tau_v)
    max_tilt_rad: float = 0.5
    max_thrust_n: float = 60.0
    planar: bool = False

    def __post_init__(self) -> None:
        require_positive(self, ('vehicle_mass_kg', 'load_mass_kg', 'cable_length_m',
                                'attitude_time_constant_s', 'velocity_time_constant_s',
                                'max_tilt_rad', 'max_thrust_n'))


class QuadrotorSlungLoad:
    """Quadrotor tracking a velocity command through its attitude loop, with a slung load."""

    name = 'quadrotor_slung_load'
    state_labels = ('x', 'y', 'z', 'vx', 'vy', 'vz', 'pitch', 'roll',
                    'load_x', 'load_y', 'load_z', 'load_vx', 'load_vy', 'load_vz')

    def __init__(self, params: QuadrotorParams) -> None:
        self.p = params
        self.inv_mass = np.array([1.0 / params.vehicle_mass_kg, 1.0 / params.load_mass_kg])

    def initial_state(self) -> FloatArray:
        """Hovering at 10 m with the load hanging still."""
        x = np.zeros(14)
        x[2] = 10.0
        x[10] = 10.0 - self.p.cable_length_m
        return x

    def rhs(self, t_s: float, x: FloatArray, command: FloatArray) -> FloatArray:
        """Vehicle and load accelerations; attitude follows its first-order reference model."""
        p = self.p
        m_tot = p.vehicle_mass_kg + p.load_mass_kg
        vy_cmd = 0.0 if p.planar else float(command[1])
        pitch_cmd = np.clip((command[0] - x[3]) / (G * p.velocity_time_constant_s),
                            -p.max_tilt_rad, p.max_tilt_rad)
        roll_cmd = np.clip(-(vy_cmd - x[4]) / (G * p.velocity_time_constant_s),
                           -p.max_tilt_rad, p.max_tilt_rad)
        pitch, roll = x[6], x[7]
        c = math.cos(pitch) * math.cos(roll)
        thrust = min(max(m_tot * (G + (command[2] - x[5]) / p.velocity_time_constant_s) / c, 0.0),
                     p.max_thrust_n)
        b = np.array([math.sin(pitch) * math.cos(roll), -math.sin(roll), c])
        pos = np.vstack([x[0:3], x[8:11]])
        vel = np.vstack([x[3:6], x[11:14]])
        free = np.zeros((2, 3))
        free[0] = thrust * b / p.vehicle_mass_kg
        free[:, 2] -= G
        acc = accelerations(pos, vel, self.inv_mass, free,
                            [Cable(1, 0, p.cable_length_m)])
        att = [(pitch_cmd - pitch) / p.attitude_time_constant_s,
               0.0 if p.planar else (roll_cmd - roll) / p.attitude_time_constant_s]
        return np.concatenate([x[3:6], acc[0], att, x[11:14], acc[1]])

    def _rel(self, x: FloatArray) -> FloatArray:
        return x[8:11] - x[0:3]

    def swing(self, x: FloatArray) -> float:
        """Load angle from the downward vertical below the vehicle [rad]."""
        r = self._rel(x)
        return math.atan2(math.hypot(r[0], r[1]), -r[2])

    def energy(self, x: FloatArray) -> float:
        """Kinetic plus potential energy of vehicle and load [J]."""
        p = self.p
        return float(0.5 * p.vehicle_mass_kg * x[3:6] @ x[3:6] + 0.5 * p.load_mass_kg
                     * x[11:14] @ x[11:14] + G * (p.vehicle_mass_kg * x[2] + p.load_mass_kg
                                                  * x[10]))

    def outputs(self, x: FloatArray) -> dict[str, float]:
        """Vehicle position and attitude, load swing angles, cable length."""
        r = self._rel(x)
        return {'x': x[0], 'y': x[1], 'z': x[2], 'pitch': x[6], 'roll': x[7],
                'swing_x': math.atan2(r[0], -r[2]), 'swing_y': math.atan2(r[1], -r[2]),
                'cable_length': self.p.cable_length_m, 'payload_x': x[8], 'payload_y': x[9],
                'payload_z': x[10]}
