r"""Liquid sloshing: a tank on a drive, a tank on a crane cable, a tank on a flexible link.

**The liquid** (docs/theory.md 6.5).  Linear potential flow in a flat-bottomed tank of length
:math:`L` along the motion (a rectangular tank; or a cylinder of diameter :math:`L`) filled to
depth :math:`h` gives, per antisymmetric mode :math:`n`, a wavenumber :math:`k_n`
(:math:`(2n-1)\pi/L`; :math:`\xi_n/R` for the cylinder, :math:`J_1'(\xi_n) = 0`) and

.. math:: \omega_n^2 = g k_n\tanh(k_n h), \qquad
          \ddot q_n + 2\zeta\omega_n\dot q_n + \omega_n^2 q_n = -\Gamma_n a,

with :math:`q_n` mode n's share of the free-surface elevation at the wall, :math:`a` the tank's
acceleration, :math:`\Gamma_n = 4\tanh(k_nh)/((2n-1)\pi)` (cylinder:
:math:`2\xi_n\tanh(\xi_nh/R)/(\xi_n^2-1)`) and the equivalent modal mass
:math:`m_n = m\,8\tanh(k_nh)/(k_nh(2n-1)^2\pi^2)` (cylinder:
:math:`m\,2\tanh(\xi_nh/R)/(\xi_n(\xi_n^2-1)h/R)`).  The first mode's frequency depends on its
amplitude :math:`A` (Tadjbakhsh & Keller 1960): :math:`\omega = \omega_1(1 + c(k_1A)^2)`,
:math:`c = (9s^{-4} - 12s^{-2} - 3 - 2s^2)/64`, :math:`s = \tanh k_1h`: softening above
:math:`h/L = 0.3368`, hardening below.  ``slosh_model: duffing`` adds
:math:`\varepsilon q_1^3` with :math:`\varepsilon = \tfrac83 c\,\omega_1^2k_1^2`, which has that
backbone.

**The plants.**  :class:`SloshingTank` carries the tank on trolley and bridge drives
(``linear.x``, ``linear.y``), with ``slosh_modes`` modes per direction.  :class:`PendulumSloshing`
hangs it on a crane cable (planar): the container tilts with the cable angle :math:`\theta`, the
first slosh mode is a pendulum of length :math:`g/\omega_1^2` and mass :math:`m_1`.
:class:`LinkSloshing` carries it at the tip of a flexible link (``angular.z``).  Both coupled
models follow from Lagrange's equations (docs/theory.md 6.5) and are solved exactly for the
accelerations (2 x 2) at every step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final

import numpy as np

from vib_smoother_ros.params import ParamError, param
from vib_smoother_ros.plants.base import Compiled, DriveParams, Joints
from vib_smoother_ros.plants.kernels import (
    HungSlosh,
    LinkSlosh,
    TankModes,
)
from vib_smoother_ros.plants.simulate import DEFAULT_STEP_S
from vib_smoother_ros.types import G

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

SHAPES: Final = ('rectangular', 'cylindrical')
SLOSH_MODELS: Final = ('linear', 'duffing')
XI_1N: Final = (1.841183781, 5.331442774, 8.536316366, 11.706004903, 14.863588634)
"""Zeros of the Bessel derivative J1' (cylindrical tank modes)."""


@dataclass(frozen=True, slots=True)
class SloshMode:
    """One sloshing mode: natural frequency [rad/s], wall participation, modal mass [kg] and
    wavenumber [1/m]."""

    omega: float
    gamma: float
    mass_kg: float
    k: float


def slosh_modes(shape: str, length_m: float, depth_m: float, liquid_mass_kg: float,
                count: int) -> tuple[SloshMode, ...]:
    """The first ``count`` antisymmetric modes along a tank extent (module docstring)."""
    out = []
    for n in range(1, count + 1):
        if shape == 'rectangular':
            k = (2 * n - 1) * math.pi / length_m
            th = math.tanh(k * depth_m)
            gamma = 4.0 * th / ((2 * n - 1) * math.pi)
            mass = liquid_mass_kg * 8.0 * th / (k * depth_m * (2 * n - 1) ** 2 * math.pi ** 2)
        else:
            radius = length_m / 2
            xi = XI_1N[n - 1]
            k = xi / radius
            th = math.tanh(k * depth_m)
            gamma = 2.0 * xi * th / (xi * xi - 1.0)
            mass = liquid_mass_kg * 2.0 * th / (xi * (xi * xi - 1.0) * depth_m / radius)
        out.append(SloshMode(math.sqrt(G * k * th), gamma, mass, k))
    return tuple(out)


def backbone_coefficient(kh: float) -> float:
    r"""Tadjbakhsh & Keller's :math:`c(kh)` of :math:`\omega = \omega_1(1 + c(k_1A)^2)`."""
    s2 = math.tanh(kh) ** 2
    return (9.0 / s2**2 - 12.0 / s2 - 3.0 - 2.0 * s2) / 64.0


@dataclass(frozen=True)
class LiquidFields:
    """The tank and its liquid: the fields every sloshing plant's parameters share, whatever
    carries the tank (a drive, a cable, a link, a vehicle)."""

    tank_shape: str = param('rectangular', 'rectangular, or cylindrical (tank_length_m is then '
                            'the diameter)', choices=SHAPES)
    tank_length_m: float = param(1.0, 'tank extent along linear.x (diameter if cylindrical) [m]',
                                 lo=0.01, hi=100.0)
    liquid_depth_m: float = param(0.5, 'still liquid depth [m]', lo=0.001, hi=100.0)
    liquid_mass_kg: float = param(500.0, 'liquid mass [kg]', lo=1e-3, hi=1e7)
    slosh_damping_ratio: float = param(0.005, 'damping ratio of every sloshing mode [-]',
                                       lo=0.0, hi=0.5)

    def modes(self, count: int = 1, length_m: float | None = None) -> tuple[SloshMode, ...]:
        """The tank's sloshing modes along x (or along ``length_m``)."""
        return slosh_modes(self.tank_shape, length_m or self.tank_length_m, self.liquid_depth_m,
                           self.liquid_mass_kg, count)


@dataclass(frozen=True, slots=True)
class LiquidParams(DriveParams, LiquidFields):
    """The tank and its liquid, and the drive that carries it."""


@dataclass(frozen=True)
class ContainerFields:
    """A rectangular container hung on a cable (pendulum sloshing, and the aerial container)."""

    cable_length_m: float = param(5.0, 'suspension point to the centre of mass of container and '
                                  'non-sloshing liquid [m]', lo=0.1, hi=500.0)
    container_mass_kg: float = param(100.0, 'empty container mass [kg]', lo=1e-3, hi=1e6)
    container_inertia_kg_m2: float = param(0.0, 'inertia of container and non-sloshing liquid '
                                           'about their centre of mass [kg m^2]', lo=0.0,
                                           hi=1e7)
    hinge_offset_m: float = param(0.0, 'slosh pendulum hinge above that centre of mass [m]',
                                  lo=-10.0, hi=10.0)


@dataclass(frozen=True, slots=True)
class SloshingTankParams(LiquidParams):
    """A tank carried by trolley and bridge drives."""

    tank_width_m: float = param(1.0, 'tank extent along linear.y, rectangular 3-D [m]',
                                lo=0.01, hi=100.0)
    slosh_modes: int = param(3, 'sloshing modes kept per direction', lo=1, hi=5)
    slosh_model: str = param('linear', 'linear, or duffing: the amplitude-dependent first mode '
                             '(rectangular tanks)', choices=SLOSH_MODELS)
    planar: bool = param(True, 'motion along x only (linear.y ignored)')

    def __post_init__(self) -> None:
        DriveParams.__post_init__(self)
        if self.slosh_model == 'duffing' and self.tank_shape != 'rectangular':
            raise ParamError('slosh_model duffing is derived for rectangular tanks only')


class SloshingTank(Compiled):
    """A tank on trolley (``linear.x``) and bridge (``linear.y``) drives (module docstring)."""

    name = 'sloshing_tank'

    def __init__(self, params: SloshingTankParams) -> None:
        self.p = p = params
        n = p.slosh_modes
        width = p.tank_length_m if p.tank_shape == 'cylindrical' else p.tank_width_m
        self.modes = (*p.modes(n), *p.modes(n, width))  # x family, then y family
        self.n = n
        duffing = p.slosh_model == 'duffing'
        self.eps = tuple(self._epsilon(m, p.liquid_depth_m) if duffing else 0.0
                         for m in (self.modes[0], self.modes[n]))
        self.state_labels = ('trolley', 'bridge', 'trolley_v', 'bridge_v', *(
            f'{c}_{ax}{k}' for ax in 'xy' for k in range(1, n + 1) for c in ('q', 'q_rate')))
        self.max_step_s = min(DEFAULT_STEP_S, 2 * math.pi / max(m.omega for m in self.modes) / 100)
        self.kernel = TankModes(p.drive_time_constant_s, p.drive_max_acceleration, p.planar, n,
                                p.slosh_damping_ratio, np.array([m.omega for m in self.modes]),
                                np.array([m.gamma for m in self.modes]), *self.eps)

    @staticmethod
    def _epsilon(mode: SloshMode, depth_m: float) -> float:
        r""":math:`\varepsilon = \tfrac83 c\,\omega_1^2 k_1^2` (module docstring)."""
        return 8.0 / 3.0 * backbone_coefficient(mode.k * depth_m) * mode.omega**2 * mode.k**2

    def initial_state(self) -> FloatArray:
        """At rest, the surface flat."""
        return np.zeros(4 + 4 * self.n)

    def wall_elevations(self, x: FloatArray) -> tuple[float, float]:
        """Free-surface elevation at the +x and at the +y wall [m]."""
        q = x[4::2]
        return float(q[:self.n].sum()), float(q[self.n:].sum())

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the highest wall elevation [m] (a rectangle's corner, a
        cylinder's crest)."""
        ex, ey = self.wall_elevations(x)
        return abs(ex) + abs(ey) if self.p.tank_shape == 'rectangular' else math.hypot(ex, ey)

    def energy(self, x: FloatArray) -> float:
        """Energy of the equivalent spring-masses relative to the tank [J]."""
        e = 0.0
        for j, m in enumerate(self.modes):
            q, v = x[4 + 2 * j], x[5 + 2 * j]
            scale = m.mass_kg / m.gamma**2  # kg per (m of wall elevation)^2
            e += scale * (0.5 * v * v + 0.5 * m.omega**2 * q * q)
            if j % self.n == 0:
                e += scale * 0.25 * self.eps[j // self.n] * q**4
        return e

    def cable_length(self, x: FloatArray) -> float | None:
        """A tank on drives has no cable."""
        return None

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """The tank's position [m]."""
        return float(x[0]), float(x[1]), 0.0

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Drives, the modal amplitudes and the wall elevation (the swing measure) [m]."""
        out: Joints = {'trolley': (float(x[0]), float(x[2])),
                       'bridge': (float(x[1]), float(x[3]))}
        for j in range(2 * self.n):
            ax, k = 'xy'[j // self.n], j % self.n + 1
            out[f'slosh_{ax}{k}'] = (float(x[4 + 2 * j]), float(x[5 + 2 * j]))
        rates = x[5::2]
        ex, ey = self.wall_elevations(x)
        dex, dey = float(rates[:self.n].sum()), float(rates[self.n:].sum())
        out['wall_elevation_x'] = (ex, dex)
        out['wall_elevation_y'] = (ey, dey)
        if self.p.tank_shape == 'rectangular':
            rate = math.copysign(1.0, ex) * dex + math.copysign(1.0, ey) * dey
        else:
            crest = math.hypot(ex, ey)
            rate = (ex * dex + ey * dey) / crest if crest > 0.0 else 0.0
        out['wall_elevation'] = (self.swing(x), rate)
        return out


@dataclass(frozen=True, slots=True)
class PendulumSloshingParams(LiquidParams, ContainerFields):
    """A rectangular liquid container hung on a crane cable (planar)."""

    def __post_init__(self) -> None:
        DriveParams.__post_init__(self)
        if self.tank_shape != 'rectangular':
            raise ParamError('pendulum_sloshing models a rectangular container')


class _SloshPendulum:
    """The first slosh mode as a pendulum: mass m_1, length g/omega_1^2 (the coupled plants)."""

    def __init__(self, params: LiquidFields) -> None:
        self.p = params
        (self.mode,) = params.modes(1)
        self.m_s = self.mode.mass_kg
        self.l_s = G / self.mode.omega**2


class HungContainer(_SloshPendulum):
    """The constants of a container on a cable with its slosh pendulum (the symbols of
    :class:`PendulumSloshing`): :math:`m_0, l_h, M_1, c, S, c_d`."""

    p: Any  # LiquidFields and ContainerFields

    def __init__(self, params: Any) -> None:
        super().__init__(params)
        p, mode = params, self.mode
        self.m0 = p.container_mass_kg + p.liquid_mass_kg - self.m_s
        ell = p.cable_length_m
        self.l_h = ell - p.hinge_offset_m
        if self.l_h < 0.0:  # the hinge above the suspension point: S < 0, an unstable hang
            raise ValueError(f'hinge_offset_m ({p.hinge_offset_m:g} m) may not exceed '
                             f'cable_length_m ({ell:g} m): the slosh hinge would sit above the '
                             'suspension point')
        self.m1 = self.m0 * ell**2 + p.container_inertia_kg_m2 + self.m_s * self.l_h**2
        self.c = self.m_s * self.l_h * self.l_s
        self.s = self.m0 * ell + self.m_s * self.l_h
        self.c_d = 2 * p.slosh_damping_ratio * mode.omega * self.m_s * self.l_s**2

    def hung_energy(self, th: float, thd: float, ph: float, phd: float) -> float:
        """Kinetic energy relative to the suspension point plus potential energy below it [J]."""
        kinetic = 0.5 * (self.m0 * self.p.cable_length_m**2
                         + self.p.container_inertia_kg_m2) * thd**2
        kinetic += 0.5 * self.m_s * (self.l_h**2 * thd**2 + self.l_s**2 * phd**2
                                     + 2 * self.l_h * self.l_s * thd * phd * math.cos(th - ph))
        return float(kinetic - G * self.s * math.cos(th) - G * self.m_s * self.l_s * math.cos(ph))

    def elevation(self, th: float, thd: float, ph: float, phd: float) -> tuple[float, float]:
        """Free-surface elevation at the container wall, in the container, and its rate [m]."""
        amp = self.mode.gamma * self.l_s
        return float(amp * math.sin(ph - th)), float(amp * math.cos(ph - th) * (phd - thd))


class PendulumSloshing(Compiled, HungContainer):
    r"""Crane-hung container: the cable pendulum and the first slosh mode (module docstring).

    With :math:`m_0` the container and non-sloshing liquid at distance :math:`l`, the slosh
    pendulum (:math:`m_s = m_1`, :math:`l_s = g/\omega_1^2`) hinged at :math:`l_h = l - d` and
    :math:`\psi = \varphi - \theta` the slosh angle in the container,
    :math:`M_1 = m_0l^2 + J_0 + m_sl_h^2`, :math:`c = m_sl_hl_s`, :math:`S = m_0l + m_sl_h`:

    .. math::
        M_1\ddot\theta + c\cos(\theta-\varphi)\ddot\varphi
            = -c\sin(\theta-\varphi)\dot\varphi^2 - S(a\cos\theta + g\sin\theta) + c_d\dot\psi

        c\cos(\theta-\varphi)\ddot\theta + m_sl_s^2\ddot\varphi
            = c\sin(\theta-\varphi)\dot\theta^2 - m_sl_s(a\cos\varphi + g\sin\varphi)
              - c_d\dot\psi

    :math:`c_d = 2\zeta_s\omega_1m_sl_s^2`.  With :math:`d = J_0 = 0` it is the double pendulum.
    """

    name = 'pendulum_sloshing'
    state_labels = ('trolley', 'trolley_v', 'theta', 'theta_rate', 'phi', 'phi_rate')

    def __init__(self, params: PendulumSloshingParams) -> None:
        super().__init__(params)
        self.kernel = HungSlosh(params.drive_time_constant_s, params.drive_max_acceleration,
                                self.m1, self.c, self.s, self.m_s * self.l_s, self.l_s, self.c_d)

    def linear_frequencies(self) -> tuple[float, float]:
        """Both modes [rad/s] from det(K - w^2 M) = 0 of the linearised equations."""
        return two_dof_frequencies(self.m1, self.c, self.m_s * self.l_s**2, self.s * G,
                                   self.m_s * self.l_s * G)

    def initial_state(self) -> FloatArray:
        """At rest, hanging, the surface flat."""
        return np.zeros(6)

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the cable's angle from the vertical [rad]."""
        return abs(float(x[2]))

    def energy(self, x: FloatArray) -> float:
        """Kinetic energy in the trolley frame plus potential energy [J]."""
        return self.hung_energy(*x[2:6])

    def cable_length(self, x: FloatArray) -> float | None:
        """The cable, fixed [m]."""
        return self.p.cable_length_m

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """The container's centre of mass [m]."""
        ell = self.p.cable_length_m
        return (float(x[0] + ell * math.sin(x[2])), 0.0, float(-ell * math.cos(x[2])))

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Trolley, cable swing, slosh angle in the container and wall elevation."""
        return {'trolley': (float(x[0]), float(x[1])), 'swing_x': (float(x[2]), float(x[3])),
                'slosh_angle': (float(x[4] - x[2]), float(x[5] - x[3])),
                'slosh_elevation': self.elevation(*x[2:6]),
                'cable': (self.p.cable_length_m, 0.0)}


@dataclass(frozen=True, slots=True)
class LinkSloshingParams(LiquidParams):
    """A rectangular liquid container at the tip of a flexible link (horizontal plane)."""

    drive_time_constant_s: float = param(0.02, 'velocity-loop time constant of the joint drive '
                                         '[s]', lo=1e-4, hi=10.0)
    drive_max_acceleration: float = param(50.0, 'acceleration limit of the joint drive '
                                          '[rad/s^2]', lo=1e-3, hi=1e4)
    tank_length_m: float = param(0.2, 'container extent along the tip motion [m]', lo=0.01,
                                 hi=100.0)
    liquid_depth_m: float = param(0.1, 'still liquid depth [m]', lo=0.001, hi=100.0)
    liquid_mass_kg: float = param(2.0, 'liquid mass [kg]', lo=1e-3, hi=1e7)
    link_frequency_hz: float = param(3.0, 'first bending mode with the liquid frozen [Hz]',
                                     lo=1e-3, hi=1e3)
    link_damping_ratio: float = param(0.01, 'damping ratio of the bending mode [-]', lo=0.0,
                                      hi=0.99)
    link_modal_mass_kg: float = param(1.0, 'modal mass of the link alone at the tip [kg]',
                                      lo=1e-3, hi=1e6)
    participation_m: float = param(1.0, 'tip deflection forcing of the link per joint '
                                   'acceleration [m/(rad/s^2)]', lo=-100.0, hi=100.0)
    tip_radius_m: float = param(1.0, 'joint axis to the container [m]', lo=1e-3, hi=100.0)
    container_mass_kg: float = param(0.5, 'empty container mass [kg]', lo=1e-3, hi=1e6)

    def __post_init__(self) -> None:
        DriveParams.__post_init__(self)
        if self.tank_shape != 'rectangular':
            raise ParamError('link_sloshing models a rectangular container')


class LinkSloshing(Compiled, _SloshPendulum):
    r"""A flexible link carrying a sloshing container at its tip (module docstring).

    Tip deflection :math:`w` (modal mass :math:`m_b` of link, container and non-sloshing
    liquid; stiffness :math:`k_b = (m_b + m_s)\omega_f^2` from the frozen-liquid frequency), the
    slosh pendulum's absolute angle :math:`\varphi`, joint acceleration :math:`\alpha`:

    .. math::
        (m_b + m_s)\ddot w + m_sl_s\cos\varphi\,\ddot\varphi = -k_bw - c_b\dot w
            + m_sl_s\sin\varphi\,\dot\varphi^2 - (m_b\Gamma_b + m_sr_t)\alpha

        m_sl_s\cos\varphi\,\ddot w + m_sl_s^2\ddot\varphi = -m_sgl_s\sin\varphi
            - c_s\dot\varphi - m_sl_sr_t\cos\varphi\,\alpha

    Linearised, with :math:`\omega_b^2 = k_b/m_b`, :math:`\omega_s^2 = g/l_s`,
    :math:`R = m_s/m_b`: :math:`\omega^4 - (\omega_b^2 + (1+R)\omega_s^2)\omega^2
    + \omega_b^2\omega_s^2 = 0`.
    """

    name = 'link_sloshing'
    state_labels = ('joint', 'joint_rate', 'w', 'w_rate', 'phi', 'phi_rate')

    def __init__(self, params: LinkSloshingParams) -> None:
        super().__init__(params)
        p, mode = params, self.mode
        self.m_b = p.link_modal_mass_kg + p.container_mass_kg + p.liquid_mass_kg - self.m_s
        w_frozen = 2 * math.pi * p.link_frequency_hz
        self.k_b = (self.m_b + self.m_s) * w_frozen**2
        self.c_b = 2 * p.link_damping_ratio * w_frozen * (self.m_b + self.m_s)
        self.c_s = 2 * p.slosh_damping_ratio * mode.omega * self.m_s * self.l_s**2
        self.f_w = self.m_b * p.participation_m + self.m_s * p.tip_radius_m
        self.f_phi = self.m_s * self.l_s * p.tip_radius_m
        self.max_step_s = min(DEFAULT_STEP_S, 2 * math.pi / max(self.linear_frequencies()) / 200)
        self.kernel = LinkSlosh(p.drive_time_constant_s, p.drive_max_acceleration, self.m_b,
                                self.k_b, self.c_b, self.m_s, self.l_s, self.c_s, self.f_w,
                                self.f_phi)

    def linear_frequencies(self) -> tuple[float, float]:
        """Both modes [rad/s] (class docstring, the quartic)."""
        wb2, ws2 = self.k_b / self.m_b, G / self.l_s
        b = wb2 + (1 + self.m_s / self.m_b) * ws2
        root = math.sqrt(b * b - 4 * wb2 * ws2)
        return math.sqrt(0.5 * (b - root)), math.sqrt(0.5 * (b + root))

    def initial_state(self) -> FloatArray:
        """At rest, undeflected, the surface flat."""
        return np.zeros(6)

    def swing(self, x: FloatArray) -> float:
        """The swing measure: the tip deflection's magnitude [m]."""
        return abs(float(x[2]))

    def energy(self, x: FloatArray) -> float:
        """Link and slosh energy in the frame of the rigid joint motion [J]."""
        wd, ph, phd = x[3], x[4], x[5]
        vh = wd + self.l_s * math.cos(ph) * phd
        vv = self.l_s * math.sin(ph) * phd
        return float(0.5 * self.m_b * wd * wd + 0.5 * self.k_b * x[2] ** 2
                     + 0.5 * self.m_s * (vh * vh + vv * vv)
                     + self.m_s * G * self.l_s * (1 - math.cos(ph)))

    def cable_length(self, x: FloatArray) -> float | None:
        """A link has no cable."""
        return None

    def payload_position(self, x: FloatArray) -> tuple[float, float, float] | None:
        """The container at the tip, in the horizontal plane [m]."""
        r, g = self.p.tip_radius_m, x[0]
        return (float(r * math.cos(g) - x[2] * math.sin(g)),
                float(r * math.sin(g) + x[2] * math.cos(g)), 0.0)

    def joints(self, x: FloatArray, command: FloatArray) -> Joints:
        """Joint, tip deflection (the swing measure), slosh angle and wall elevation."""
        return {'joint': (float(x[0]), float(x[1])),
                'tip_deflection': (float(x[2]), float(x[3])),
                'slosh_angle': (float(x[4]), float(x[5])),
                'slosh_elevation': (self.mode.gamma * self.l_s * math.sin(x[4]),
                                    self.mode.gamma * self.l_s * math.cos(x[4]) * float(x[5]))}


def two_dof_frequencies(m11: float, m12: float, m22: float, k11: float, k22: float
             ) -> tuple[float, float]:
    """Both roots [rad/s] of det(K - w^2 M) = 0, M = [[m11, m12], [m12, m22]], K = diag."""
    a = m11 * m22 - m12 * m12
    b = m11 * k22 + m22 * k11
    root = math.sqrt(b * b - 4 * a * k11 * k22)
    return math.sqrt((b - root) / (2 * a)), math.sqrt((b + root) / (2 * a))
