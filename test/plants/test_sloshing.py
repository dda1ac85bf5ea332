"""Sloshing plants against closed forms and an independent integrator (docs/theory.md 6.5)."""

import math

import numpy as np
import pytest

from test.plants.reference import dop853_error
from vib_smoother_ros.plants.base import modes
from vib_smoother_ros.plants.registry import make_plant
from vib_smoother_ros.plants.simulate import step
from vib_smoother_ros.plants.sloshing import backbone_coefficient
from vib_smoother_ros.types import G


def omegas(plant):
    return [2 * math.pi * f for f, _ in modes(plant).oscillatory]


def test_rectangular_tank_modes_are_the_closed_forms():
    """L = 1 m, h = 0.5 m: omega_n^2 = g k_n tanh(k_n h), k_n = (2n - 1) pi / L, three modes;
    the modal masses' classic values and their sum below the liquid mass."""
    tank = make_plant('sloshing_tank', {'tank_length_m': 1.0, 'liquid_depth_m': 0.5})
    want = [math.sqrt(G * k * math.tanh(k * 0.5)) for k in (math.pi, 3 * math.pi, 5 * math.pi)]
    assert omegas(tank) == pytest.approx(want, rel=5e-3)
    assert want[:2] == pytest.approx([5.3166, 9.6147], abs=5e-5)
    masses = [m.mass_kg for m in tank.modes[:3]]
    assert masses == pytest.approx([236.64, 9.55, 2.06], abs=0.01)
    # static check: the modes' quasi-static wall elevations add up to the tilted surface L/2
    assert sum(m.gamma * G / m.omega**2 for m in tank.modes[:3]) == pytest.approx(
        0.5 * sum(8 / ((2 * n - 1) ** 2 * math.pi**2) for n in (1, 2, 3)), rel=1e-9)


def test_three_d_and_cylindrical_tanks():
    """3-D, 1 m x 0.6 m: the y family at k = pi/0.6 (7.1289 rad/s); a cylinder of radius
    0.5 m and depth 0.5 m: xi_11 = 1.8412 gives 5.8609 rad/s."""
    box = make_plant('sloshing_tank', {'tank_width_m': 0.6, 'planar': False})
    k = math.pi / 0.6
    assert math.sqrt(G * k * math.tanh(k * 0.5)) == pytest.approx(7.1289, abs=5e-5)
    assert any(abs(w - 7.1289) < 5e-4 for w in omegas(box))
    cyl = make_plant('sloshing_tank', {'tank_shape': 'cylindrical', 'tank_length_m': 1.0})
    assert omegas(cyl)[0] == pytest.approx(5.8609, abs=5e-4)


@pytest.mark.parametrize(('depth', 'sign'), [(0.25, 1.0), (0.5, -1.0)])
def test_the_duffing_tank_softens_above_h_over_l_0_3368_and_hardens_below(depth, sign):
    """Free sloshing of 2 cm: the duffing model's frequency moves by c (k A)^2 (Tadjbakhsh &
    Keller), hardening at h/L = 0.25, softening at 0.5."""
    tank = make_plant('sloshing_tank', {'slosh_model': 'duffing', 'liquid_depth_m': depth,
                                        'slosh_modes': 1, 'slosh_damping_ratio': 0.0})
    mode = tank.modes[0]
    c = backbone_coefficient(mode.k * depth)
    assert math.copysign(1.0, c) == sign
    x = tank.initial_state()
    amp = 0.02
    x[4] = amp
    t = np.arange(0.0, 30.0, 1e-3)
    xs = [x]
    for k in range(t.size - 1):
        xs.append(step(tank, t[k], xs[-1], np.zeros(6), 1e-3))
    q = np.array(xs)[:, 4]
    ups = t[1:][(q[1:] > 0) & (q[:-1] <= 0)]
    measured = 2 * math.pi / np.mean(np.diff(ups))
    assert measured / mode.omega - 1.0 == pytest.approx(c * (mode.k * amp) ** 2, rel=0.05)
    assert math.copysign(1.0, measured - mode.omega) == sign


def test_pendulum_and_link_sloshing_modes_are_the_closed_forms():
    """det(K - w^2 M) = 0: 1.38114 and 6.92861 rad/s on a 5 m cable; the link's quartic:
    11.11419 and 23.60525 rad/s; with no hinge offset and no inertia the pendulum sloshing is
    the double pendulum of docs/theory.md 5.2."""
    pend = make_plant('pendulum_sloshing')
    assert omegas(pend) == pytest.approx([1.38114, 6.92861], abs=5e-5)
    assert pend.linear_frequencies() == pytest.approx(omegas(pend), rel=1e-6)
    link = make_plant('link_sloshing')
    assert omegas(link) == pytest.approx([11.11419, 23.60525], abs=5e-4)
    assert (pend.p.hinge_offset_m, pend.p.container_inertia_kg_m2) == (0.0, 0.0)
    l1, l2, r = pend.p.cable_length_m, pend.l_s, pend.m_s / pend.m0  # the slosh pendulum hangs
    s = (1 + r) * (1 / l1 + 1 / l2)  # from the cable end: a double pendulum, l2 = g/omega_1^2
    root = math.sqrt(s * s - 4 * (1 + r) / (l1 * l2))
    double = [math.sqrt(G * (s - root) / 2), math.sqrt(G * (s + root) / 2)]
    assert omegas(pend) == pytest.approx(double, rel=1e-6)


@pytest.mark.parametrize(('name', 'params', 'axis', 'speed'), [
    ('sloshing_tank', {'planar': False}, 0, 0.2),
    ('pendulum_sloshing', {}, 0, 0.5),
    ('link_sloshing', {}, 5, 0.2),
])
def test_rk4_matches_solve_ivp_and_energy_is_kept(name, params, axis, speed):
    """The simulation's RK4 against DOP853 over a move; undamped free motion keeps its
    energy to 1e-6 over 30 s."""
    plant = make_plant(name, params)
    rate = 50.0
    cmd = np.zeros((500, 6))
    cmd[:150, axis] = speed
    if name == 'sloshing_tank':
        cmd[50:200, 1] = speed
    tr, err = dop853_error(plant, cmd, rate)
    assert tr.swing.max() > 1e-4
    assert err < 1e-6 * max(1.0, tr.swing.max() * 1e3)
    free = make_plant(name, {**params, 'slosh_damping_ratio': 0.0, **(
        {'link_damping_ratio': 0.0} if name == 'link_sloshing' else {})})
    x0 = tr.x[150].copy()
    x0[1 if name != 'sloshing_tank' else 2] = 0.0  # the drive at rest, the swing free
    if name == 'sloshing_tank':
        x0[3] = 0.0
    e0 = free.energy(x0)
    xe = x0
    for k in range(3000):
        xe = step(free, k * 0.01, xe, np.zeros(6), 0.01)
    assert abs(free.energy(xe) - e0) <= 1e-6 * abs(e0)
