r"""Aerial cranes: a quadrotor or a helicopter carrying a slung load, and a quadrotor carrying
a liquid container (docs/theory.md 3.7 and 6.7).

**The vehicle** tracks the velocity command through a model-following attitude loop
(:func:`~.kernels.flight_loop`): the outer loop asks for the tilt
:math:`(v_{cmd} - v)/(g\tau_v)` within ``max_tilt_rad`` and the thrust that holds
:math:`(M+m)(g + (v_{z,cmd} - v_z)/\tau_v)` vertical within ``max_thrust_n``; the attitude
follows its first-order reference model (time constant ``attitude_time_constant_s``).  The load
hangs from the vehicle's centre of mass and pulls back on it, so with the attitude held the swing
runs at :math:`\sqrt{g(M+m)/(Ml)}`, above :math:`\sqrt{g/l}`.  The equations are compiled
(:mod:`.kernels`).

* :class:`QuadrotorSlungLoad` -- vehicle and load as cable-constrained point masses
  (:mod:`.kernels`), 3-D or planar.  A **helicopter** near hover is this model with other
  parameters (:class:`HelicopterParams`: mass, cable, slower attitude and velocity loops); the
  registry's ``helicopter_slung_load`` is that entry.
* :class:`QuadrotorContainer` -- planar; the vehicle free in x and z, the container rigid on the
  cable (angle :math:`\theta`) with its first slosh mode as a pendulum (angle :math:`\varphi`),
  the constants of :class:`~.sloshing.HungContainer`.  Lagrange's equations in
  :math:`q = (x, z, \theta, \varphi)` with :math:`M_t` the whole mass and
  :math:`\mu = m_sl_s`:

  .. math::
      \begin{bmatrix} M_t & 0 & Sc_\theta & \mu c_\varphi \\ 0 & M_t & Ss_\theta & \mu s_\varphi
      \\ Sc_\theta & Ss_\theta & M_1 & c\cos(\theta-\varphi) \\ \mu c_\varphi & \mu s_\varphi &
      c\cos(\theta-\varphi) & \mu l_s\end{bmatrix}\ddot q =
      \begin{bmatrix} F_x + S s_\theta\dot\theta^2 + \mu s_\varphi\dot\varphi^2 \\
      F_z - M_tg - Sc_\theta\dot\theta^2 - \mu c_\varphi\dot\varphi^2 \\
      -c\sin(\theta-\varphi)\dot\varphi^2 - Sgs_\theta + c_d\dot\psi \\
      c\sin(\theta-\varphi)\dot\theta^2 - \mu gs_\varphi - c_d\dot\psi \end{bmatrix}

  (the crane-hung container's rows with the suspension point's acceleration
  :math:`(\ddot x, \ddot z)` as unknowns, and the vehicle's rows, Newton's law for the whole).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.params import ParamError, check, param
from vib_smoother_ros.plants.base import Compiled, Joints, angle_and_rate
from vib_smoother_ros.plants.kernels import (
    ContainerVehicle,
    FlightLoops,
    SlungVehicle,
    container_mass_matrix,
    flight_loop,
)
from vib_smoother_ros.plants.sloshing import (
    ContainerFields,
    HungContainer,
    LiquidFields,
    two_dof_frequencies,
)
from vib_smoother_ros.types import G

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """The vehicle and its loops (SI units); a quadrotor's by default."""

    vehicle_mass_kg: float = param(1.5, 'vehicle mass [kg]', lo=1e-3, hi=1e5)
    attitude_time_constant_s: float = param(0.1, 'time constant of the model-following '
                                            'attitude loop [s]', lo=1e-3, hi=10.0)
    velocity_time_constant_s: float = param(1.0, 'outer velocity loop: tilt = dv/(g tau) [s]',
                                            lo=1e-3, hi=1e7)
    max_tilt_rad: float = param(0.5, 'tilt limit of the attitude command [rad]', lo=1e-3,
                                hi=1.5)
    max_thrust_n: float = param(60.0, 'thrust limit [N]', lo=1e-3, hi=1e7)

    def __post_init__(self) -> None:
        check(self)

    def check_hover(self, carried_kg: float) -> None:
        """Refuse a thrust limit that cannot hold the vehicle and ``carried_kg`` [kg] up: the
        model starts in hover, and it fell (a 10 kg quadrotor to z = -787 m in 20 s, reported
        as a swing).

        Raises
        ------
        ValueError
            If ``max_thrust_n`` is at or below the weight.
        """
        weight = (self.vehicle_mass_kg + carried_kg) * G
        if self.max_thrust_n <= weight:
            raise ValueError(f'max_thrust_n ({self.max_thrust_n:g} N) must exceed the weight of '
                             f'vehicle and load ({weight:.6g} N): the vehicle cannot hold its '
                             'height, let alone tilt to fly')

    @property
    def loops(self) -> FlightLoops:
        """The constants of the vehicle's loops (:func:`~.kernels.flight_loop`)."""
        return FlightLoops(self.attitude_time_constant_s, self.velocity_time_constant_s,
                           self.max_tilt_rad, self.max_thrust_n)


@dataclass(frozen=True, slots=True)
class QuadrotorParams(VehicleParams):
    """A quadrotor with a slung load (SI units)."""

    load_mass_kg: float = param(0.3, 'slung load mass [kg]', lo=1e-3, hi=1e5)
    cable_length_m: float = param(1.0, 'cable length, vehicle centre of mass to load [m]',
                                  lo=0.01, hi=200.0)
    planar: bool = param(False, 'motion in the x-z plane only (y commands ignored)')

    def __post_init__(self) -> None:
        super(QuadrotorParams, self).__post_init__()
        self.check_hover(self.load_mass_kg)


@dataclass(frozen=True, slots=True)
class HelicopterParams(QuadrotorParams):
    """A utility helicopter with a slung load: the quadrotor's model, its own numbers."""

    vehicle_mass_kg: float = param(5000.0, 'helicopter mass [kg]', lo=1e-3, hi=1e5)
    attitude_time_constant_s: float = param(0.4, 'time constant of the model-following '
                                            'attitude loop [s]', lo=1e-3, hi=10.0)
    velocity_time_constant_s: float = param(3.0, 'outer velocity loop: tilt = dv/(g tau) [s]',
                                            lo=1e-3, hi=1e7)
    max_tilt_rad: float = param(0.3, 'tilt limit of the attitude command [rad]', lo=1e-3,
                                hi=1.5)
    max_thrust_n: float = param(9.0e4, 'rotor thrust limit [N]', lo=1e-3, hi=1e7)
    load_mass_kg: float = param(1500.0, 'slung load mass [kg]', lo=1e-3, hi=1e5)
    cable_length_m: float = param(15.0, 'cable length, helicopter centre of mass to load [m]',
                                  lo=0.01, hi=200.0)


class QuadrotorSlungLoad(Compiled):
    """A vehicle tracking a velocity command through its attitude loop, with a slung load."""

    name = 'quadrotor_slung_load'
    state_labels = ('x', 'y', 'z', 'vx', 'vy', 'vz', 'pitch', 'roll',
                    'load_x', 'load_y', 'load_z', 'load_vx', 'load_vy', 'load_vz')

    def __init__(self, params: QuadrotorParams) -> None:
        self.p = params
        self.kernel = SlungVehicle(params.loops, params.planar, params.vehicle_mass_kg,
                                   params.load_mass_kg, params.cable_length_m)

    def initial_state(self) -> FloatArray:
        """Hovering 10 m up (5 m above the load on longer cables), the load hanging still."""
        x = np.zeros(14)
        x[2] = max(10.0, self.p.cable_length_m + 5.0)
        x[10] = x[2] - self.p.cable_length_m
        return x

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the load seen from the vehicle [rad]."""
        r = x[8:11] - x[0:3]
        return math.atan2(math.hypot(r[0], r[1]), -r[2])

    def energy(self, x: FloatArray) -> float:
        """Kinetic plus potential energy of vehicle and load [J]."""
        p = self.p
        return float(0.5 * p.vehicle_mass_kg * x[3:6] @ x[3:6] + 0.5 * p.load_mass_kg
                     * x[11:14] @ x[11:14] + G * (p.vehicle_mass_kg * x[2] + p.load_mass_kg
                                                  * x[10]))

    def cable_length(self, x: FloatArray) -> float | None:
        """The (fixed) cable length [m]."""
        return self.p.cable_length_m

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """The load's position [m]."""
        return float(x[8]), float(x[9]), float(x[10])

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Vehicle position and attitude, and the load's swing seen from the vehicle."""
        d = self.rhs(0.0, x, command)
        r, rd = x[8:11] - x[0:3], x[11:14] - x[3:6]
        return {'x': (float(x[0]), float(x[3])), 'y': (float(x[1]), float(x[4])),
                'z': (float(x[2]), float(x[5])), 'pitch': (float(x[6]), float(d[6])),
                'roll': (float(x[7]), float(d[7])), 'swing_x': angle_and_rate(r, rd, 0),
                'swing_y': angle_and_rate(r, rd, 1)}


@dataclass(frozen=True)
class QuadrotorContainerParams(VehicleParams, LiquidFields, ContainerFields):
    """A quadrotor carrying a rectangular liquid container on a cable (planar, SI units)."""

    tank_length_m: float = param(0.1, 'container extent along linear.x [m]', lo=0.01, hi=10.0)
    liquid_depth_m: float = param(0.05, 'still liquid depth [m]', lo=0.001, hi=100.0)
    liquid_mass_kg: float = param(0.3, 'liquid mass [kg]', lo=1e-3, hi=1e7)
    cable_length_m: float = param(1.0, 'vehicle centre of mass to the centre of mass of '
                                  'container and non-sloshing liquid [m]', lo=0.1, hi=500.0)
    container_mass_kg: float = param(0.1, 'empty container mass [kg]', lo=1e-3, hi=1e6)
    container_inertia_kg_m2: float = param(5e-4, 'inertia of container and non-sloshing '
                                           'liquid about their centre of mass [kg m^2]', lo=0.0,
                                           hi=1e7)

    def __post_init__(self) -> None:
        check(self)
        if self.tank_shape != 'rectangular':
            raise ParamError('quadrotor_slung_container models a rectangular container')
        self.check_hover(self.carried_kg)

    @property
    def carried_kg(self) -> float:
        """What the vehicle carries: container and liquid [kg]."""
        return self.container_mass_kg + self.liquid_mass_kg


class QuadrotorContainer(Compiled, HungContainer):
    """A quadrotor carrying a sloshing container on a cable (module docstring)."""

    name = 'quadrotor_slung_container'
    state_labels = ('x', 'z', 'vx', 'vz', 'pitch', 'theta', 'theta_rate', 'phi', 'phi_rate')

    def __init__(self, params: QuadrotorContainerParams) -> None:
        super().__init__(params)
        self.m_t = params.vehicle_mass_kg + params.carried_kg
        self.mu = self.m_s * self.l_s
        self.kernel = ContainerVehicle(params.loops, self.m_t, self.s, self.mu, self.c, self.m1,
                                       self.l_s, self.c_d)

    def linear_frequencies(self) -> tuple[float, float]:
        """Both modes [rad/s] with the attitude held level (no horizontal thrust): the vehicle
        row eliminated, :math:`\\ddot x = -(S\\ddot\\theta + \\mu\\ddot\\varphi)/M_t`."""
        s, mu, m = self.s, self.mu, self.m_t
        return two_dof_frequencies(self.m1 - s * s / m, self.c - s * mu / m,
                                   mu * self.l_s - mu * mu / m, s * G, mu * G)

    def initial_state(self) -> FloatArray:
        """Hovering 10 m up, the container hanging still, the surface flat."""
        x = np.zeros(9)
        x[1] = 10.0
        return x

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the cable's angle from the vertical [rad]."""
        return abs(float(x[5]))

    def energy(self, x: FloatArray) -> float:
        """Kinetic energy (the mass matrix's quadratic form) plus potential energy [J]."""
        qd = x[[2, 3, 6, 8]]
        th, ph = x[5], x[7]
        return float(0.5 * qd @ container_mass_matrix(th, ph, self.kernel) @ qd + G * (
            self.m_t * x[1] - self.s * math.cos(th) - self.mu * math.cos(ph)))

    def cable_length(self, x: FloatArray) -> float | None:
        """The (fixed) cable length [m]."""
        return self.p.cable_length_m

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """The container's centre of mass [m]."""
        ell = self.p.cable_length_m
        return (float(x[0] + ell * math.sin(x[5])), 0.0, float(x[1] - ell * math.cos(x[5])))

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Vehicle position and pitch, cable swing, slosh angle and wall elevation."""
        pitch_rate, _, _ = flight_loop(self.p.loops, self.m_t,
                                       np.asarray(command, dtype=np.float64), x[2], 0.0, x[3],
                                       x[4], 0.0, True)
        return {'x': (float(x[0]), float(x[2])), 'z': (float(x[1]), float(x[3])),
                'pitch': (float(x[4]), pitch_rate), 'swing_x': (float(x[5]), float(x[6])),
                'slosh_angle': (float(x[7] - x[5]), float(x[8] - x[6])),
                'slosh_elevation': self.elevation(*x[5:9])}
