"""Aerial plants: the helicopter as the quadrotor model, the quadrotor's liquid container against
closed forms, the crane-hung container and DOP853 (docs/theory.md 6.7)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from test.plants.reference import dop853_error
from vib_smoother_ros.plants.aerial import QuadrotorSlungLoad
from vib_smoother_ros.plants.base import modes
from vib_smoother_ros.plants.registry import make_plant, plant_def, plant_defaults
from vib_smoother_ros.plants.simulate import step
from vib_smoother_ros.types import G

HELD = {'velocity_time_constant_s': 1e7}  # the attitude held level: no horizontal thrust
HEAVY = {**HELD, 'vehicle_mass_kg': 1e5, 'max_thrust_n': 1e7}  # a suspension that barely moves


def omegas(plant):
    return [2 * math.pi * f for f, _ in modes(plant).oscillatory]


def test_the_helicopter_is_the_quadrotor_model_with_other_parameters():
    """Same class; given the quadrotor's numbers it is the quadrotor state for state; with its
    own, the attitude-held swing is sqrt(g (M+m)/(M l)) for its mass ratio."""
    assert plant_def('helicopter_slung_load').make is QuadrotorSlungLoad
    quad = make_plant('quadrotor_slung_load')
    heli = make_plant('helicopter_slung_load', plant_defaults('quadrotor_slung_load'))
    x = quad.initial_state()
    x[8] += 0.1
    cmd = np.array([0.7, -0.3, 0.2, 0.0, 0.0, 0.0])
    assert_allclose(heli.rhs(0.0, x, cmd), quad.rhs(0.0, x, cmd), rtol=0, atol=0)
    for name in ('quadrotor_slung_load', 'helicopter_slung_load'):
        plant = make_plant(name, HELD)
        p = plant.p
        w = math.sqrt(G * (p.vehicle_mass_kg + p.load_mass_kg)
                      / (p.vehicle_mass_kg * p.cable_length_m))
        assert omegas(plant) == pytest.approx([w], rel=1e-6)


def test_container_modes_are_the_closed_forms():
    """Attitude held: the two coupled modes of det(K - w^2 M) with the vehicle row eliminated;
    under a vehicle too heavy to move, the crane-hung container's (coded apart)."""
    plant = make_plant('quadrotor_slung_container', HELD)
    assert omegas(plant) == pytest.approx(plant.linear_frequencies(), rel=1e-6)
    free_factor = omegas(plant)[0] / omegas(make_plant('quadrotor_slung_container', HEAVY))[0]
    assert free_factor > 1.05  # the light vehicle pulls the swing up, as for a point load
    shared = ('tank_length_m', 'liquid_depth_m', 'liquid_mass_kg', 'cable_length_m',
              'container_mass_kg', 'container_inertia_kg_m2', 'hinge_offset_m')
    for extra in ({}, {'hinge_offset_m': 0.3, 'container_inertia_kg_m2': 0.01}):
        heavy = make_plant('quadrotor_slung_container', {**HEAVY, **extra})
        crane = make_plant('pendulum_sloshing', {k: getattr(heavy.p, k) for k in shared})
        assert omegas(heavy) == pytest.approx(crane.linear_frequencies(), rel=2e-5)


def test_container_rk4_matches_solve_ivp_and_energy_is_kept():
    """A 1 m/s transport: RK4 against DOP853; undamped with the attitude held (constant
    vertical thrust M_t g), E - M_t g z is kept to 1e-5 of the swing's energy over 30 s (the
    held loop still damps the vehicle by M_t v_x^2 / tau_v: about 1e-6 of it)."""
    plant = make_plant('quadrotor_slung_container')
    rate = 50.0
    cmd = np.zeros((400, 6))
    cmd[:150, 0] = 1.0
    cmd[50:100, 2] = 0.5
    tr, err = dop853_error(plant, cmd, rate)
    assert tr.swing.max() > 0.05
    assert err < 1e-7
    assert tr.x[-1, 1] == pytest.approx(10.0 + 0.5, abs=0.05)  # climbed 0.5 m
    free = make_plant('quadrotor_slung_container', {**HELD, 'slosh_damping_ratio': 0.0})
    x0 = np.zeros(9)
    x0[[1, 5, 7, 8]] = (10.0, 0.3, 0.1, -0.5)
    gravity = free.m_t * G

    def conserved(xx):
        return free.energy(xx) - gravity * xx[1]

    swing_energy = conserved(x0) - conserved(np.r_[x0[:5], np.zeros(4)])
    xe = x0
    for k in range(3000):
        xe = step(free, k * 0.01, xe, np.zeros(6), 0.01)
    assert abs(conserved(xe) - conserved(x0)) <= 1e-5 * swing_energy
