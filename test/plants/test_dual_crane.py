"""Dual crane against closed forms, an independent four-bar computation and DOP853
(docs/theory.md 6.6)."""

import math

import numpy as np
import pytest

from test.plants.reference import dop853_error
from vib_smoother_ros.plants.base import modes
from vib_smoother_ros.plants.registry import make_plant
from vib_smoother_ros.plants.simulate import simulate, step
from vib_smoother_ros.types import G


def omegas(plant):
    return [2 * math.pi * f for f, _ in modes(plant).oscillatory]


@pytest.mark.parametrize('length', [2.0, 5.0, 20.0])
def test_parallel_cables_sway_at_sqrt_g_over_l_and_twist_at_sqrt_3g_over_l(length):
    """3-D, equal parallel cables at the bar's ends: in-plane and out-of-plane sway at
    sqrt(g/l) whatever the bar, the bifilar twist at sqrt(3g/l); attached at half the bar,
    the twist falls to half; planar, the sway alone."""
    for mass in (10.0, 5000.0):
        plant = make_plant('dual_crane', {'cable_length_m': length, 'bar_mass_kg': mass})
        assert omegas(plant) == pytest.approx([math.sqrt(G / length),
                                               math.sqrt(3 * G / length)], rel=1e-6)
    half = make_plant('dual_crane', {'cable_length_m': length, 'attach_span_m': 2.0})
    assert omegas(half) == pytest.approx(sorted([math.sqrt(G / length),
                                                 0.5 * math.sqrt(3 * G / length)]), rel=1e-6)
    planar = make_plant('dual_crane', {'cable_length_m': length, 'planar': True})
    assert omegas(planar) == pytest.approx([math.sqrt(G / length)], rel=1e-6)


def four_bar_omega(span, attach, length, mass, inertia):
    """The planar trapezoid's sway frequency by the energy method on the linkage's geometry:
    cable 1 at angle t from the vertical, the bar's far end on both circles, then
    w^2 = V''(0) / T(0) with V and T's coefficient from finite differences of the positions."""
    p1, p2 = np.array([-span / 2, 0.0]), np.array([span / 2, 0.0])

    def pose(t):
        a1 = p1 + length * np.array([math.sin(t), -math.cos(t)])
        d = p2 - a1
        dist = np.linalg.norm(d)
        along = (attach**2 - length**2 + dist**2) / (2 * dist)  # circle-circle intersection
        across = math.sqrt(attach**2 - along**2)
        u = d / dist
        a2 = a1 + along * u + across * np.array([u[1], -u[0]])  # the lower intersection
        return (a1 + a2) / 2, math.atan2(*(a2 - a1)[::-1])

    t0 = math.asin((span - attach) / (2 * length))  # cable 1 leans out by this at rest
    h = 1e-4
    (cm, _), (c0, psi0), (cp, _) = pose(t0 - h), pose(t0), pose(t0 + h)
    stiffness = mass * G * (cp[1] - 2 * c0[1] + cm[1]) / h**2
    dc = (cp - cm) / (2 * h)
    dpsi = (pose(t0 + h)[1] - pose(t0 - h)[1]) / (2 * h)
    assert abs(psi0) < 1e-12
    return math.sqrt(stiffness / (mass * dc @ dc + inertia * dpsi**2))


@pytest.mark.parametrize('span', [2.0, 3.0, 6.0, 8.0])
def test_trapezoid_sway_matches_the_four_bar_linkage(span):
    """Trolleys closer or wider than the bar's attachments: the planar sway frequency moves
    off sqrt(g/l) exactly as the linkage's geometry says."""
    plant = make_plant('dual_crane', {'trolley_span_m': span, 'planar': True, 'min_cable_m': 2.5})
    p = plant.p
    ref = four_bar_omega(span, p.attach_m, p.cable_length_m, p.bar_mass_kg, p.inertia_kgm2)
    assert abs(ref / math.sqrt(G / p.cable_length_m) - 1.0) > 0.003  # it really moves
    assert omegas(plant) == pytest.approx([ref], rel=1e-5)


def test_rk4_matches_solve_ivp_and_energy_is_kept():
    """A diagonal move while hoisting: RK4 against DOP853; the cables and the bar's unit
    direction stay on their constraints; undamped free swing keeps its energy to 1e-6."""
    plant = make_plant('dual_crane', {'trolley_span_m': 5.0, 'drive_mismatch': 0.3,
                                      'min_cable_m': 1.0})
    rate = 50.0
    cmd = np.zeros((500, 6))
    cmd[:150, 0] = 1.0
    cmd[50:200, 1] = 0.6
    cmd[:100, 2] = 0.3
    tr, err = dop853_error(plant, cmd, rate)
    assert tr.swing.max() > 0.02
    assert err < 1e-6
    end = tr.x[-1]
    assert abs(np.linalg.norm(end[13:16]) - 1.0) < 1e-9
    for i, s in enumerate((plant.kernel.attach_1_m, plant.kernel.attach_2_m)):
        trolley = np.array([end[2 * i], end[2 * i + 1], 0.0])
        assert abs(np.linalg.norm(end[10:13] + s * end[13:16] - trolley) - end[8]) < 1e-8
    assert end[8] == pytest.approx(5.0 - 0.3 * 2.0, abs=0.02)  # hoisted 0.6 m
    x0 = tr.x[300]  # the drives at rest for 2 s, the bar swinging free
    assert np.abs(x0[[4, 5, 6, 7, 9]]).max() < 1e-9
    rest = make_plant('dual_crane', {'trolley_span_m': 5.0, 'cable_length_m': float(x0[8]),
                                     'min_cable_m': 1.0})
    e0, xe = plant.energy(x0), x0
    for k in range(3000):
        xe = step(plant, k * 0.01, xe, np.zeros(6), 0.01)
    assert abs(plant.energy(xe) - e0) <= 1e-6 * (e0 - rest.energy(rest.initial_state()))


def test_mismatched_drives_show_as_separation_error_and_twist():
    """One command for both trolleys: equal drives keep the separation and the bar's yaw at
    zero; a second drive 50 % slower falls behind by a (tau2^2 - tau1^2) / 2 (an acceleration-
    limited start, then the first-order lag: the deficit of a drive at speed is
    1 / (2a) + a tau^2 / 2 per m/s) and, on a cross-travel, yaws the bar."""
    cmd = np.zeros((400, 6))
    cmd[:200, 1] = 1.0
    for mismatch in (0.0, 0.5):
        plant = make_plant('dual_crane', {'drive_mismatch': mismatch})
        tr = simulate(plant, cmd, 50.0)
        joints = [plant.joints(x, c) for x, c in zip(tr.x[1:], cmd, strict=True)]
        sep = np.array([j['separation_error'][0] for j in joints])
        yaw = np.array([j['bar_yaw'][0] for j in joints])
        if mismatch == 0.0:
            assert np.abs(sep).max() < 1e-12
            assert np.abs(yaw).max() < 1e-9
        else:
            tau, a = plant.p.drive_time_constant_s, plant.p.drive_max_acceleration
            behind = a / 2 * ((1.5 * tau) ** 2 - tau**2)
            assert sep.max() == pytest.approx(math.hypot(4.0, behind) - 4.0, rel=0.01)
            assert np.abs(yaw).max() > 1e-4
