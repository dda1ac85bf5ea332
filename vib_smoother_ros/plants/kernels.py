r"""Compiled equations of motion (numba) and the one loop that advances them in machine code.

A plant with a compiled kernel carries its constants as a :class:`typing.NamedTuple` (its
``kernel`` attribute); :func:`advance` integrates it with classical RK4 (the scheme of
:func:`~.base.rk4_step`) without returning to Python between substeps, and the plant's Python
``rhs`` calls the same compiled right-hand side, so ``solve_ivp``, the linearised modes and the
fixed-step simulation all integrate one set of equations.  :data:`RHS` maps each constants type to
its right-hand side.

Every compiled right-hand side lives in this one module: numba's on-disk cache (``cache=True``,
kept in ``__pycache__``) is invalidated by a change to the file of the cached function only, so
equations split across modules could run stale machine code after an edit.

**Cables** (:func:`cable_accelerations`).  Point masses joined by cables of given (possibly
varying) length, exact nonlinear 3-D dynamics.  Cables are held taut by distance constraints
:math:`\phi_j = \tfrac12(|d_j|^2 - \ell_j^2) = 0`, :math:`d_j = p_a - p_b`.  The tensions
:math:`\lambda_j` (force :math:`-\lambda_j d_j` on :math:`a`, :math:`+\lambda_j d_j` on :math:`b`)
solve the linear system obtained from :math:`\ddot\phi_j = -2\alpha\dot\phi_j - \alpha^2\phi_j`
(Baumgarte stabilisation, critically damped, so the drift that any integrator leaves off the
constraint decays instead of growing):

.. math:: d_j\cdot\ddot d_j = -|\dot d_j|^2 + \dot\ell_j^2 + \ell_j\ddot\ell_j
          - 2\alpha\dot\phi_j - \alpha^2\phi_j.

No small-angle shortcut is taken anywhere: the spherical pendulum, its hoisting (Coriolis) term,
the double pendulum and a pivot carried by a slewing jib all come out of Newton's law in the
inertial frame.  A particle of infinite mass (``inv_mass = 0``) is a prescribed pivot whose
acceleration is given.

**Suspended loads** (:func:`suspended_rhs`, :class:`SuspendedLoad`): the bridge and tower cranes
of :mod:`.cranes`, one load particle (single pendulum) or hook and payload (double pendulum) below
a suspension point that the drives carry.

**Dual cranes** (:func:`dual_rhs`, :class:`DualBar`): the rigid bar on two cables of :mod:`.dual`.

**Aerial vehicles** (:func:`flight_loop`; :func:`slung_rhs`, :class:`SlungVehicle`;
:func:`container_flight_rhs`, :class:`ContainerVehicle`): the quadrotor or helicopter with a slung
load and the quadrotor carrying a liquid container of :mod:`.aerial`.

**Links, tanks and slung beams** (:func:`link_rhs`, :func:`tank_rhs`, :func:`hung_slosh_rhs`,
:func:`link_slosh_rhs`, :func:`beam_rhs` with their constants): the modal and Lagrangian models of
:mod:`.link`, :mod:`.sloshing` and :mod:`.payload`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from vib_smoother_ros.types import G

if TYPE_CHECKING:
    from vib_smoother_ros.types import FloatArray

BAUMGARTE_PER_S = 10.0
"""Rate :math:`\\alpha` [1/s] of the constraint stabilisation (numerical, not physical)."""


@njit(cache=True)
def drive_acceleration(command: float, velocity: float, time_constant_s: float,
                       max_acceleration: float) -> float:
    r"""Velocity drive: :math:`\mathrm{clip}((v_{cmd} - v)/\tau, -a_{max}, a_{max})` [unit/s^2]."""
    a = (command - velocity) / time_constant_s
    return min(max(a, -max_acceleration), max_acceleration)


@njit(cache=True)
def hoist_acceleration(length_m: float, rate: float, up_command: float, time_constant_s: float,
                       max_acceleration: float, min_length_m: float) -> float:
    r"""Cable length acceleration [m/s^2]: a drive tracking ``-up_command`` (an up command
    shortens the cable) that stops at ``min_length_m``, as a hoist's slow-down limit does.

    Within :math:`d = L - L_{min}` of the limit the up speed is held to
    :math:`\min(\sqrt{a_{max} d},\ d/(4\tau))`: braking at half the acceleration limit, and near
    the limit a position loop critically damped with the drive's lag, so the cable stops at the
    limit rather than :math:`\tau \dot L` past it.  At or past the limit a shortening cable
    brakes at the full limit."""
    d = max(length_m - min_length_m, 0.0)
    up = min(up_command, math.sqrt(max_acceleration * d), d / (4.0 * time_constant_s))
    acc = drive_acceleration(-up, rate, time_constant_s, max_acceleration)
    if d == 0.0 and rate < 0.0:
        acc = max_acceleration  # at the top limit: brake at once
    return acc


@njit(cache=True)
def _solve_definite(a: FloatArray, b: FloatArray) -> FloatArray:
    """x with a x = b for a small definite ``a`` (Gaussian elimination without pivoting, which
    definiteness makes stable; overwrites ``a`` and ``b``)."""
    n = b.size
    for i in range(n):
        for r in range(i + 1, n):
            f = a[r, i] / a[i, i]
            for c in range(i, n):
                a[r, c] -= f * a[i, c]
            b[r] -= f * b[i]
    for i in range(n - 1, -1, -1):
        for c in range(i + 1, n):
            b[i] -= a[i, c] * b[c]
        b[i] /= a[i, i]
    return b


@njit(cache=True)
def cable_accelerations(pos: FloatArray, vel: FloatArray, inv_mass: FloatArray,
                        free_acc: FloatArray, ends: np.ndarray, length: FloatArray,
                        rate: FloatArray, accel: FloatArray) -> FloatArray:
    """Particle accelerations (n, 3) under cable tensions (module docstring).

    ``pos``, ``vel`` and ``free_acc`` are (n, 3): positions [m], velocities [m/s] and each
    particle's acceleration without the cables [m/s^2] (gravity, drag, thrust divided by mass;
    the prescribed acceleration for a pivot with ``inv_mass`` 0).  Cable ``j`` joins particles
    ``ends[j] = (a, b)`` with length ``length[j]`` [m], its rate [m/s] and acceleration [m/s^2].
    """
    nc = ends.shape[0]
    d = np.empty((nc, 3))
    dd = np.empty((nc, 3))
    for j in range(nc):
        d[j] = pos[ends[j, 0]] - pos[ends[j, 1]]
        dd[j] = vel[ends[j, 0]] - vel[ends[j, 1]]
    a_mat = np.zeros((nc, nc))
    rhs = np.empty(nc)
    for j in range(nc):
        aj, bj = ends[j, 0], ends[j, 1]
        for k in range(nc):
            # effect of tension k on the relative acceleration of cable j's ends
            ak, bk = ends[k, 0], ends[k, 1]
            coef = 0.0
            if ak == aj:
                coef -= inv_mass[aj]
            if bk == aj:
                coef += inv_mass[aj]
            if ak == bj:
                coef += inv_mass[bj]
            if bk == bj:
                coef -= inv_mass[bj]
            a_mat[j, k] = coef * (d[j] @ d[k])
        phi = 0.5 * (d[j] @ d[j] - length[j] ** 2)
        phid = d[j] @ dd[j] - length[j] * rate[j]
        rhs[j] = (-(dd[j] @ dd[j]) + rate[j] ** 2 + length[j] * accel[j]
                  - 2 * BAUMGARTE_PER_S * phid - BAUMGARTE_PER_S ** 2 * phi
                  - d[j] @ (free_acc[aj] - free_acc[bj]))
    lam = _solve_definite(a_mat, rhs)  # a_mat = -J M^-1 J^T: negative definite
    acc = free_acc.copy()
    for j in range(nc):
        aj, bj = ends[j, 0], ends[j, 1]
        acc[aj] -= inv_mass[aj] * lam[j] * d[j]
        acc[bj] += inv_mass[bj] * lam[j] * d[j]
    return acc


class SuspendedLoad(NamedTuple):
    """Constants of :func:`suspended_rhs`: a bridge or tower crane's drives and hanging load.

    Drives are :func:`drive_acceleration` with ``time_constant_s`` [s] and ``max_acceleration``
    [m/s^2] (the slew's in rad/s^2); the hoist stops at ``min_cable_m``.  The cable reaches
    ``hook_offset_m`` [m] below its published length; ``rigging_m`` [m] > 0 hangs a payload below
    the hook (double pendulum).  Drag ``damping_per_s`` [1/s] acts on every load particle, wind
    (constant [N] plus a gust of amplitude ``gust_force_n`` and period ``gust_period_s``) on the
    payload.
    """

    tower: bool
    planar: bool
    time_constant_s: float
    max_acceleration: float
    slew_time_constant_s: float
    slew_max_acceleration: float
    min_cable_m: float
    hook_offset_m: float
    rigging_m: float
    hook_mass_kg: float
    payload_mass_kg: float
    damping_per_s: float
    wind_force_x_n: float
    wind_force_y_n: float
    gust_force_n: float
    gust_period_s: float


@njit(cache=True)
def suspension_point(x: FloatArray, command: FloatArray, p: SuspendedLoad
                     ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    r"""Suspension point position, velocity, acceleration (3,) and the drives' derivative (6,).

    Bridge crane: drive states (trolley, bridge, their rates, cable, its rate), the pivot at
    (trolley, bridge, 0).  Tower crane: (slew :math:`\gamma`, radius :math:`r`, rates, cable, its
    rate), the pivot at :math:`r e_r` with :math:`e_r = (\cos\gamma, \sin\gamma, 0)`, accelerating
    at :math:`(\ddot r - r\dot\gamma^2)e_r + (r\ddot\gamma + 2\dot r\dot\gamma)e_t`.  The hoist
    (up command positive) shortens the cable and stops at ``min_cable_m``.
    """
    s = np.zeros(3)
    sd = np.zeros(3)
    sdd = np.zeros(3)
    drive_dot = np.empty(6)
    tau, amax = p.time_constant_s, p.max_acceleration
    if p.tower:
        g, r, gd, rd = x[0], x[1], x[2], x[3]
        gdd = drive_acceleration(command[5], gd, p.slew_time_constant_s, p.slew_max_acceleration)
        rdd = drive_acceleration(command[0], rd, tau, amax)
        c, sn = math.cos(g), math.sin(g)
        radial, tangential = rdd - r * gd * gd, r * gdd + 2 * rd * gd
        s[0], s[1] = r * c, r * sn
        sd[0], sd[1] = rd * c - r * gd * sn, rd * sn + r * gd * c
        sdd[0], sdd[1] = radial * c - tangential * sn, radial * sn + tangential * c
        drive_dot[0], drive_dot[1], drive_dot[2], drive_dot[3] = gd, rd, gdd, rdd
    else:
        ax = drive_acceleration(command[0], x[2], tau, amax)
        ay = 0.0 if p.planar else drive_acceleration(command[1], x[3], tau, amax)
        s[0], s[1], sd[0], sd[1], sdd[0], sdd[1] = x[0], x[1], x[2], x[3], ax, ay
        drive_dot[0], drive_dot[1], drive_dot[2], drive_dot[3] = x[2], x[3], ax, ay
    drive_dot[4] = x[5]
    drive_dot[5] = hoist_acceleration(x[4], x[5], command[2], tau, amax, p.min_cable_m)
    return s, sd, sdd, drive_dot


@njit(cache=True)
def suspended_rhs(t_s: float, x: FloatArray, command: FloatArray, p: SuspendedLoad
                  ) -> FloatArray:
    """State derivative of a suspended load: drives (6), then the particles' velocities and
    accelerations (n x 3 each, hook first), under a 6-vector velocity command."""
    n = 2 if p.rigging_m > 0.0 else 1
    s, sd, sdd, drive_dot = suspension_point(x, command, p)
    pos = np.empty((n + 1, 3))
    vel = np.empty((n + 1, 3))
    free = np.zeros((n + 1, 3))
    inv_mass = np.zeros(n + 1)  # particle 0 is the pivot
    pos[0], vel[0], free[0] = s, sd, sdd
    for k in range(n):
        for i in range(3):
            pos[k + 1, i] = x[6 + 3 * k + i]
            vel[k + 1, i] = x[6 + 3 * n + 3 * k + i]
            free[k + 1, i] = -p.damping_per_s * vel[k + 1, i]
        free[k + 1, 2] -= G
    inv_mass[n] = 1.0 / p.payload_mass_kg
    if n == 2:
        inv_mass[1] = 1.0 / p.hook_mass_kg
    free[n, 0] += (p.wind_force_x_n + p.gust_force_n * math.sin(2 * math.pi * t_s
                                                                / p.gust_period_s)) * inv_mass[n]
    if not p.planar:
        free[n, 1] += p.wind_force_y_n * inv_mass[n]
    ends = np.array([[1, 0], [2, 1]])[:n]
    length = np.array([x[4] + p.hook_offset_m, p.rigging_m])[:n]
    rate = np.array([drive_dot[4], 0.0])[:n]
    accel = np.array([drive_dot[5], 0.0])[:n]
    acc = cable_accelerations(pos, vel, inv_mass, free, ends, length, rate, accel)
    out = np.empty(6 + 6 * n)
    out[:6] = drive_dot
    for k in range(n):
        for i in range(3):
            out[6 + 3 * k + i] = vel[k + 1, i]
            out[6 + 3 * n + 3 * k + i] = acc[k + 1, i]
    return out


class DualBar(NamedTuple):
    """Constants of :func:`dual_rhs`: a dual crane's drives, cables and bar (:mod:`.dual`).

    The trolleys' velocity loops have time constants ``time_constant_1_s``, ``_2_s`` [s] (the
    hoists the first); the cables attach at ``attach_1_m``, ``_2_m`` [m] along the bar from its
    centre; ``inertia_kgm2`` is the bar's across it.
    """

    planar: bool
    time_constant_1_s: float
    time_constant_2_s: float
    max_acceleration: float
    min_cable_m: float
    attach_1_m: float
    attach_2_m: float
    bar_mass_kg: float
    inertia_kgm2: float
    damping_per_s: float


@njit(cache=True)
def dual_rhs(t_s: float, x: FloatArray, command: FloatArray, p: DualBar) -> FloatArray:
    """State derivative of a dual crane (:mod:`.dual` docstring): drives, hoist, the bar's
    centre and direction under the two cables and :math:`|e| = 1`."""
    out = np.empty(22)
    acc_t = np.zeros((2, 3))
    pos = np.zeros((2, 3))
    vel = np.zeros((2, 3))
    for i, tau in enumerate((p.time_constant_1_s, p.time_constant_2_s)):
        acc_t[i, 0] = drive_acceleration(command[0], x[4 + 2 * i], tau, p.max_acceleration)
        if not p.planar:
            acc_t[i, 1] = drive_acceleration(command[1], x[5 + 2 * i], tau, p.max_acceleration)
        pos[i, 0], pos[i, 1] = x[2 * i], x[1 + 2 * i]
        vel[i, 0], vel[i, 1] = x[4 + 2 * i], x[5 + 2 * i]
    ell, ell_rate = x[8], x[9]
    ell_acc = hoist_acceleration(ell, ell_rate, command[2], p.time_constant_1_s,
                                 p.max_acceleration, p.min_cable_m)
    c, e, cd, ed = x[10:13], x[13:16], x[16:19], x[19:22]
    inv_mass = np.empty(6)
    q_force = np.empty(6)
    for k in range(3):
        inv_mass[k], inv_mass[3 + k] = 1.0 / p.bar_mass_kg, 1.0 / p.inertia_kgm2
        q_force[k] = -p.bar_mass_kg * p.damping_per_s * cd[k]
        q_force[3 + k] = -p.damping_per_s * p.inertia_kgm2 * ed[k]
    q_force[2] -= p.bar_mass_kg * G
    jac = np.zeros((3, 6))
    gamma = np.empty(3)
    a = BAUMGARTE_PER_S
    for i, s in enumerate((p.attach_1_m, p.attach_2_m)):
        d = c + s * e - pos[i]
        dd = cd + s * ed - vel[i]
        jac[i, :3], jac[i, 3:] = d, s * d
        phi, phid = 0.5 * (d @ d - ell * ell), d @ dd - ell * ell_rate
        gamma[i] = (d @ acc_t[i] - dd @ dd + ell_rate ** 2 + ell * ell_acc
                    - 2 * a * phid - a * a * phi)
    jac[2, 3:] = e
    gamma[2] = -(ed @ ed) - 2 * a * (e @ ed) - a * a * 0.5 * (e @ e - 1.0)
    jm = jac * inv_mass
    lam = _solve_definite(jm @ jac.T, gamma - jm @ q_force)  # J M^-1 J^T: positive definite
    qdd = inv_mass * (q_force + jac.T @ lam)
    out[0:4] = x[4:8]
    out[4], out[5], out[6], out[7] = acc_t[0, 0], acc_t[0, 1], acc_t[1, 0], acc_t[1, 1]
    out[8], out[9] = ell_rate, ell_acc
    out[10:13], out[13:16], out[16:22] = cd, ed, qdd
    if p.planar:
        out[11] = out[14] = out[17] = out[20] = 0.0
    return out


class FlightLoops(NamedTuple):
    """Constants of :func:`flight_loop`: the vehicle's attitude and velocity loops (SI units)."""

    attitude_time_constant_s: float
    velocity_time_constant_s: float
    max_tilt_rad: float
    max_thrust_n: float


@njit(cache=True)
def flight_loop(p: FlightLoops, mass_kg: float, command: FloatArray, vx: float, vy: float,
                vz: float, pitch: float, roll: float, planar: bool
                ) -> tuple[float, float, FloatArray]:
    r"""A vehicle's loops for a whole flying mass [kg] (:mod:`.aerial` docstring): the pitch and
    roll rates [rad/s] of the attitude reference model and the thrust force (3,) [N].

    Tilt command :math:`(v_{cmd} - v)/(g\tau_v)` within ``max_tilt_rad``; thrust holding
    :math:`m(g + (v_{z,cmd} - v_z)/\tau_v)` vertical within ``max_thrust_n``."""
    tv = p.velocity_time_constant_s
    vy_cmd = 0.0 if planar else command[1]
    pitch_cmd = min(max((command[0] - vx) / (G * tv), -p.max_tilt_rad), p.max_tilt_rad)
    roll_cmd = min(max(-(vy_cmd - vy) / (G * tv), -p.max_tilt_rad), p.max_tilt_rad)
    c = math.cos(pitch) * math.cos(roll)
    thrust = min(max(mass_kg * (G + (command[2] - vz) / tv) / c, 0.0), p.max_thrust_n)
    ta = p.attitude_time_constant_s
    force = np.empty(3)
    force[0] = thrust * math.sin(pitch) * math.cos(roll)
    force[1] = -thrust * math.sin(roll)
    force[2] = thrust * c
    return (pitch_cmd - pitch) / ta, 0.0 if planar else (roll_cmd - roll) / ta, force


class SlungVehicle(NamedTuple):
    """Constants of :func:`slung_rhs`: a vehicle's loops, masses [kg] and cable [m]."""

    loops: FlightLoops
    planar: bool
    vehicle_mass_kg: float
    load_mass_kg: float
    cable_length_m: float


@njit(cache=True)
def slung_rhs(t_s: float, x: FloatArray, command: FloatArray, p: SlungVehicle) -> FloatArray:
    """State derivative of a vehicle with a slung load (:mod:`.aerial`): position, velocity,
    pitch and roll of the vehicle, then the load's position and velocity."""
    pitch_rate, roll_rate, thrust = flight_loop(
        p.loops, p.vehicle_mass_kg + p.load_mass_kg, command, x[3], x[4], x[5], x[6], x[7],
        p.planar)
    pos = np.empty((2, 3))
    vel = np.empty((2, 3))
    free = np.zeros((2, 3))
    for i in range(3):
        pos[0, i], pos[1, i] = x[i], x[8 + i]
        vel[0, i], vel[1, i] = x[3 + i], x[11 + i]
        free[0, i] = thrust[i] / p.vehicle_mass_kg
    free[0, 2] -= G
    free[1, 2] -= G
    inv_mass = np.array([1.0 / p.vehicle_mass_kg, 1.0 / p.load_mass_kg])
    acc = cable_accelerations(pos, vel, inv_mass, free, np.array([[1, 0]]),
                              np.array([p.cable_length_m]), np.zeros(1), np.zeros(1))
    out = np.empty(14)
    out[0:3], out[3:6], out[6], out[7] = x[3:6], acc[0], pitch_rate, roll_rate
    out[8:11], out[11:14] = x[11:14], acc[1]
    return out


class ContainerVehicle(NamedTuple):
    """Constants of :func:`container_flight_rhs` (:mod:`.aerial`, the symbols of
    :class:`~.sloshing.HungContainer`): loops, whole mass :math:`M_t` [kg], :math:`S` [kg m],
    :math:`\\mu = m_sl_s` [kg m], :math:`c` and :math:`M_1` [kg m^2], :math:`l_s` [m] and the
    slosh damping :math:`c_d` [N m s]."""

    loops: FlightLoops
    total_mass_kg: float
    s: float
    mu: float
    c: float
    m1: float
    l_s: float
    c_d: float


@njit(cache=True)
def container_mass_matrix(th: float, ph: float, p: ContainerVehicle) -> FloatArray:
    """The mass matrix of :math:`q = (x, z, \\theta, \\varphi)` (:mod:`.aerial` docstring)."""
    s, mu, m = p.s, p.mu, p.total_mass_kg
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    cc = p.c * math.cos(th - ph)
    return np.array([[m, 0.0, s * ct, mu * cp], [0.0, m, s * st, mu * sp],
                     [s * ct, s * st, p.m1, cc], [mu * cp, mu * sp, cc, mu * p.l_s]])


@njit(cache=True)
def container_flight_rhs(t_s: float, x: FloatArray, command: FloatArray, p: ContainerVehicle
                         ) -> FloatArray:
    """State derivative of a quadrotor carrying a sloshing container (:mod:`.aerial`): the
    loops of :func:`flight_loop` (planar) and Lagrange's equations."""
    vx, vz = x[2], x[3]
    th, thd, ph, phd = x[5], x[6], x[7], x[8]
    pitch_rate, _, thrust = flight_loop(p.loops, p.total_mass_kg, command, vx, 0.0, vz, x[4],
                                        0.0, True)
    s, mu, c = p.s, p.mu, p.c
    st, ct, sp, cp = math.sin(th), math.cos(th), math.sin(ph), math.cos(ph)
    sd = math.sin(th - ph)
    psid = p.c_d * (phd - thd)
    force = np.array([thrust[0] + s * st * thd ** 2 + mu * sp * phd ** 2,
                      thrust[2] - p.total_mass_kg * G - s * ct * thd ** 2 - mu * cp * phd ** 2,
                      -c * sd * phd ** 2 - s * G * st + psid,
                      c * sd * thd ** 2 - mu * G * sp - psid])
    qdd = _solve_definite(container_mass_matrix(th, ph, p), force)  # a mass matrix: definite
    return np.array([vx, vz, qdd[0], qdd[1], pitch_rate, thd, qdd[2], phd, qdd[3]])


class LinkModes(NamedTuple):
    """Constants of :func:`link_rhs` (:mod:`.link`): the joint drive, the bending modes'
    circular frequencies [rad/s], damping ratios and participations [m], and the cubic
    stiffness ``epsilon`` x ``eta`` (eight coefficients, :class:`~.link.LinkParams`);
    ``two``: the second mode is simulated."""

    time_constant_s: float
    max_acceleration: float
    two: bool
    omega_1: float
    omega_2: float
    damping_1: float
    damping_2: float
    participation_1_m: float
    participation_2_m: float
    epsilon: float
    eta: tuple[float, float, float, float, float, float, float, float]


@njit(cache=True)
def link_rhs(t_s: float, x: FloatArray, command: FloatArray, p: LinkModes) -> FloatArray:
    """State derivative of a flexible link (:mod:`.link` docstring): joint drive, then the
    modal equations with their cubic couplings."""
    e, eps = p.eta, p.epsilon
    gdd = drive_acceleration(command[5], x[1], p.time_constant_s, p.max_acceleration)
    q1, v1, q2, v2 = x[2], x[3], x[4], x[5]
    c1 = eps * (e[0] * q1 ** 3 + e[1] * q1 * q2 ** 2 + e[2] * q1 ** 2 * q2 + e[3] * q2 ** 3)
    a1 = (-2 * p.damping_1 * p.omega_1 * v1 - p.omega_1 ** 2 * q1 - c1
          - p.participation_1_m * gdd)
    a2 = 0.0
    if p.two:
        c2 = eps * (e[4] * q1 ** 3 + e[5] * q1 * q2 ** 2 + e[6] * q1 ** 2 * q2 + e[7] * q2 ** 3)
        a2 = (-2 * p.damping_2 * p.omega_2 * v2 - p.omega_2 ** 2 * q2 - c2
              - p.participation_2_m * gdd)
    return np.array([x[1], gdd, v1, a1, v2, a2])


class TankModes(NamedTuple):
    """Constants of :func:`tank_rhs` (:mod:`.sloshing`): the drives, ``modes_per_axis`` slosh
    modes along x then as many along y, their circular frequencies [rad/s] and participations
    ``gamma`` [-], one damping ratio, and the cubic coefficients of each family's first mode
    [1/(m^2 s^2)] (0: linear)."""

    time_constant_s: float
    max_acceleration: float
    planar: bool
    modes_per_axis: int
    damping_ratio: float
    omega: FloatArray
    gamma: FloatArray
    epsilon_x: float
    epsilon_y: float


@njit(cache=True)
def tank_rhs(t_s: float, x: FloatArray, command: FloatArray, p: TankModes) -> FloatArray:
    """State derivative of a sloshing tank (:mod:`.sloshing` docstring): drives, then every
    mode's equation driven by its family's acceleration."""
    tau, amax, n = p.time_constant_s, p.max_acceleration, p.modes_per_axis
    ax = drive_acceleration(command[0], x[2], tau, amax)
    ay = 0.0 if p.planar else drive_acceleration(command[1], x[3], tau, amax)
    out = np.empty_like(x)
    out[0], out[1], out[2], out[3] = x[2], x[3], ax, ay
    for j in range(2 * n):
        i = 4 + 2 * j
        q, v, w = x[i], x[i + 1], p.omega[j]
        acc = -2.0 * p.damping_ratio * w * v - w * w * q - p.gamma[j] * (ax if j < n else ay)
        if j == 0:
            acc -= p.epsilon_x * q ** 3
        elif j == n:
            acc -= p.epsilon_y * q ** 3
        out[i], out[i + 1] = v, acc
    return out


@njit(cache=True)
def solve2(a11: float, a12: float, a22: float, r1: float, r2: float) -> tuple[float, float]:
    """The symmetric 2 x 2 system [[a11, a12], [a12, a22]] x = r, by Cramer's rule."""
    det = a11 * a22 - a12 * a12
    return (r1 * a22 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det


class HungSlosh(NamedTuple):
    """Constants of :func:`hung_slosh_rhs`: the trolley drive and the crane-hung container's
    :math:`M_1, c` [kg m^2], :math:`S` [kg m], :math:`m_sl_s` [kg m], :math:`l_s` [m] and
    :math:`c_d` [N m s] (:class:`~.sloshing.PendulumSloshing`)."""

    time_constant_s: float
    max_acceleration: float
    m1: float
    c: float
    s: float
    ms_ls: float
    l_s: float
    c_d: float


@njit(cache=True)
def hung_slosh_rhs(t_s: float, x: FloatArray, command: FloatArray, p: HungSlosh) -> FloatArray:
    """State derivative of a crane-hung liquid container: trolley drive, then Lagrange's
    equations in the cable angle and the slosh pendulum's angle."""
    a = drive_acceleration(command[0], x[1], p.time_constant_s, p.max_acceleration)
    th, thd, ph, phd = x[2], x[3], x[4], x[5]
    d = th - ph
    cos_d, sin_d = math.cos(d), math.sin(d)
    psid = phd - thd
    r1 = (-p.c * sin_d * phd * phd - p.s * (a * math.cos(th) + G * math.sin(th))
          + p.c_d * psid)
    r2 = (p.c * sin_d * thd * thd - p.ms_ls * (a * math.cos(ph) + G * math.sin(ph))
          - p.c_d * psid)
    thdd, phdd = solve2(p.m1, p.c * cos_d, p.ms_ls * p.l_s, r1, r2)
    return np.array([x[1], a, thd, thdd, phd, phdd])


class LinkSlosh(NamedTuple):
    """Constants of :func:`link_slosh_rhs` (:class:`~.sloshing.LinkSloshing`): the joint drive,
    the link's modal mass, stiffness and damping, the slosh mass and length, its damping, and
    the participations of the joint acceleration in both equations (SI units)."""

    time_constant_s: float
    max_acceleration: float
    m_b: float
    k_b: float
    c_b: float
    m_s: float
    l_s: float
    c_s: float
    f_w: float
    f_phi: float


@njit(cache=True)
def link_slosh_rhs(t_s: float, x: FloatArray, command: FloatArray, p: LinkSlosh) -> FloatArray:
    """State derivative of a flexible link carrying a liquid container: joint drive, then
    Lagrange's equations in the tip deflection and the slosh angle."""
    alpha = drive_acceleration(command[5], x[1], p.time_constant_s, p.max_acceleration)
    w, wd, ph, phd = x[2], x[3], x[4], x[5]
    c, s = math.cos(ph), math.sin(ph)
    ms_ls = p.m_s * p.l_s
    r1 = -p.k_b * w - p.c_b * wd + ms_ls * s * phd * phd - p.f_w * alpha
    r2 = -ms_ls * G * s - p.c_s * phd - p.f_phi * c * alpha
    wdd, phdd = solve2(p.m_b + p.m_s, ms_ls * c, ms_ls * p.l_s, r1, r2)
    return np.array([x[1], alpha, wd, wdd, phd, phdd])


class SlungBeam(NamedTuple):
    """Constants of :func:`beam_rhs` (:mod:`.payload`): the trolley drive, hook and beam masses
    [kg], cable :math:`l_1` and hook-to-centre distance :math:`d` [m], the beam's centroidal
    inertia [kg m^2]."""

    time_constant_s: float
    max_acceleration: float
    hook_mass_kg: float
    beam_mass_kg: float
    cable_m: float
    centre_m: float
    inertia_kgm2: float


@njit(cache=True)
def beam_mass_matrix(th1: float, th2: float, p: SlungBeam) -> FloatArray:
    """The mass matrix of the hook and beam angles (:mod:`.payload` docstring)."""
    m1, m2, l1, d = p.hook_mass_kg, p.beam_mass_kg, p.cable_m, p.centre_m
    c = math.cos(th1 - th2)
    return np.array([[(m1 + m2) * l1 * l1, m2 * l1 * d * c],
                     [m2 * l1 * d * c, m2 * d * d + p.inertia_kgm2]])


@njit(cache=True)
def beam_rhs(t_s: float, x: FloatArray, command: FloatArray, p: SlungBeam) -> FloatArray:
    """State derivative of a trolley carrying a hook and a slung beam: drive, then Lagrange's
    equations in both angles."""
    a = drive_acceleration(command[0], x[1], p.time_constant_s, p.max_acceleration)
    m1, m2, l1, d = p.hook_mass_kg, p.beam_mass_kg, p.cable_m, p.centre_m
    th1, th2, w1, w2 = x[2], x[3], x[4], x[5]
    mass = beam_mass_matrix(th1, th2, p)
    s = math.sin(th1 - th2)
    f1 = (-m2 * l1 * d * s * w2 * w2 - (m1 + m2) * G * l1 * math.sin(th1)
          - (m1 + m2) * l1 * a * math.cos(th1))
    f2 = m2 * l1 * d * s * w1 * w1 - m2 * G * d * math.sin(th2) - m2 * d * a * math.cos(th2)
    acc1, acc2 = solve2(mass[0, 0], mass[0, 1], mass[1, 1], f1, f2)
    return np.array([x[1], a, w1, w2, acc1, acc2])


RHS = {SuspendedLoad: suspended_rhs, DualBar: dual_rhs, SlungVehicle: slung_rhs,
       ContainerVehicle: container_flight_rhs, LinkModes: link_rhs, TankModes: tank_rhs,
       HungSlosh: hung_slosh_rhs, LinkSlosh: link_slosh_rhs, SlungBeam: beam_rhs}


def rhs(t_s: float, x: FloatArray, command: FloatArray, p: NamedTuple) -> FloatArray:
    """The compiled right-hand side for the constants ``p`` (:data:`RHS`)."""
    return RHS[type(p)](t_s, x, command, p)


@overload(rhs, strict=False)
def _rhs_for(t_s: object, x: object, command: object, p: object) -> object:
    """In compiled code, :func:`rhs` resolves to the right-hand side of ``p``'s type.

    Not cached by itself (it is compiled into :func:`advance`, which is): a cached overload would
    write its entries under the right-hand side's own cache name, and a later direct call could
    load that foreign entry and crash.
    """
    return RHS[p.instance_class].py_func


@njit(cache=True)
def advance(t_s: float, x: FloatArray, command: FloatArray, p: NamedTuple, h: float, n: int
            ) -> FloatArray:
    """``n`` classical RK4 steps of size ``h`` [s] from time ``t_s`` holding ``command``."""
    for k in range(n):
        t = t_s + k * h
        k1 = rhs(t, x, command, p)
        k2 = rhs(t + h / 2, x + h / 2 * k1, command, p)
        k3 = rhs(t + h / 2, x + h / 2 * k2, command, p)
        k4 = rhs(t + h, x + h * k3, command, p)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x
