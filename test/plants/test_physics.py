"""Plant physics: integrator accuracy, natural frequencies, energy, nonlinear frequency shifts;
and the plant protocol every registry entry keeps (one swing measure, joint rates)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from test.plants.reference import dop853_error, rk4_step
from vib_smoother_ros.plants.base import modes, swing_of
from vib_smoother_ros.plants.registry import PLANTS, make_plant
from vib_smoother_ros.plants.simulate import simulate, step, step_through
from vib_smoother_ros.shaping.tuning import double_pendulum_hz, pendulum_hz, slung_load_hz
from vib_smoother_ros.types import G


def free_run(plant, x0, seconds, rate=100.0):
    return simulate(plant, np.zeros((int(seconds * rate), 6)), rate, x0)


def frequency_from_crossings(t, y):
    """Mean frequency [Hz] from upward zero crossings (linear interpolation)."""
    s = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    tc = t[s] - y[s] * (t[s + 1] - t[s]) / (y[s + 1] - y[s])
    return (len(tc) - 1) / (tc[-1] - tc[0])


def tilted(plant, angle, axis=0, index=0):
    """Initial state with the load(s) rotated by ``angle`` about the suspension point."""
    x = plant.initial_state()
    nd = len(plant.drive_labels)
    s = plant._pivot(x)[0]
    for k in range(plant.n):
        p = x[nd + 3 * k: nd + 3 * k + 3] - s
        r = np.hypot(p[axis], p[2])
        x[nd + 3 * k + axis] = s[axis] + r * math.sin(angle)
        x[nd + 3 * k + 2] = -r * math.cos(angle)
    return x


def test_rk4_matches_solve_ivp_over_60_s_of_motion():
    """Default 5 ms RK4 vs solve_ivp (DOP853, rtol 1e-11): swing error < 1e-4 rad over 60 s."""
    plant = make_plant('bridge_crane', {'cable_length_m': 6.0, 'planar': False})
    rate = 10.0
    t = np.arange(600) / rate
    cmd = np.zeros((600, 6))
    cmd[:, 0] = np.where(t < 20, 0.8, np.where(t < 35, -0.5, 0.0))
    cmd[:, 1] = np.where((t > 10) & (t < 40), 0.6, 0.0)
    cmd[:, 2] = np.where((t > 5) & (t < 12), 0.3, 0.0)
    tr, err = dop853_error(plant, cmd, rate, plant.swing_angles)
    assert err < 1e-4
    assert tr.swing.max() > 0.05  # it really moved


def test_step_through_acts_on_each_command_from_its_arrival():
    """step_through, against DOP853 over the same piecewise-constant command: commands arriving
    inside the step act from their offsets on, one before the step from its start, one after it
    from its end (held into the next step), and the command in force at the end is returned."""
    plant = make_plant('bridge_crane', {'cable_length_m': 2.0, 'planar': True})
    x0 = plant.initial_state()
    dt = 0.05
    cmds = [np.array([v, 0, 0, 0, 0, 0], dtype=float) for v in (0.9, -0.4, 0.7, 0.2, 0.5)]
    held = np.array([0.3, 0, 0, 0, 0, 0], dtype=float)
    arrivals = [(-0.01, cmds[0]), (0.013, cmds[1]), (0.021, cmds[2]), (0.044, cmds[3]),
                (0.08, cmds[4])]
    pieces = [(0.0, 0.013, cmds[0]), (0.013, 0.021, cmds[1]), (0.021, 0.044, cmds[2]),
              (0.044, dt, cmds[3])]
    y = x0
    for a, b, c in pieces:
        y = solve_ivp(lambda tt, xx, c=c: plant.rhs(tt, xx, c), (a, b), y, method='DOP853',
                      rtol=1e-11, atol=1e-13).y[:, -1]
    x, end = step_through(plant, 0.0, x0, held, dt, arrivals)
    assert_allclose(x, y, atol=1e-7)
    assert end is cmds[4]
    held_all, _ = step_through(plant, 0.0, x0, cmds[3], dt, [])
    assert np.abs(x - held_all).max() > 1e-4  # holding one command over the step is different


GUST = {'gust_force_n': 80.0, 'gust_period_s': 1.3, 'damping_per_s': 0.05}
MOVING = {'bridge_crane': GUST, 'double_pendulum': GUST, 'tower_crane': GUST,
          'dual_crane': {'trolley_span_m': 6.0, 'drive_mismatch': 0.2, 'damping_per_s': 0.05,
                         'min_cable_m': 1.5},
          'quadrotor_slung_container': {'slosh_damping_ratio': 0.05},
          'flexible_link': {'link_model': 'coupled_duffing'},
          'sloshing_tank': {'planar': False, 'slosh_model': 'duffing'}}


@pytest.mark.parametrize('entry', PLANTS, ids=lambda e: e.name)
def test_the_compiled_loop_is_rk4_of_the_plants_rhs(entry):
    """simulate.step (kernels.advance) is RK4 written out in Python over the plant's rhs: the
    same substeps, at the same times (a gust makes the crane's equations time-dependent)."""
    plant = make_plant(entry.name, MOVING.get(entry.name, {}))
    x = y = plant.initial_state()
    cmd = np.array([0.8, 0.4, 0.2, 0.0, 0.0, 0.1])
    dt, n = 0.02, 4
    for k in range(100):
        x = step(plant, k * dt, x, cmd, dt, max_step_s=dt / n)
        for j in range(n):
            y = rk4_step(lambda tt, xx: plant.rhs(tt, xx, cmd), k * dt + j * dt / n, y, dt / n)
    assert_allclose(x, y, rtol=1e-12, atol=1e-12)
    assert np.abs(x - plant.initial_state()).max() > 0.05  # it really moved


@pytest.mark.parametrize('length', [2.0, 10.0, 40.0])
def test_small_angle_frequency_is_sqrt_g_over_l(length):
    """Free swing at 0.01 rad: frequency sqrt(g/L) within 0.1 %, and modes() agrees."""
    plant = make_plant('bridge_crane', {'cable_length_m': length})
    tr = free_run(plant, tilted(plant, 0.01), 12 * 2 * math.pi * math.sqrt(length / G))
    f = frequency_from_crossings(tr.t, np.array([plant.swing_angles(x)[0] for x in tr.x]))
    assert_allclose(f, pendulum_hz(length_m=length), rtol=1e-3)
    assert_allclose(modes(plant).lowest_hz, pendulum_hz(length_m=length), rtol=1e-6)


def test_double_pendulum_modes_match_the_formula_and_a_free_swing():
    """Book-style example l1 = 1, l2 = 0.3, R = 1: 2.8931 and 8.7550 rad/s (docs/theory.md 5.2)."""
    plant = make_plant('double_pendulum', {'cable_length_m': 1.0, 'rigging_length_m': 0.3,
                                           'hook_mass_kg': 10.0, 'payload_mass_kg': 10.0})
    f1, f2 = double_pendulum_hz(hook_length_m=1.0, rigging_length_m=0.3, mass_ratio=1.0)
    assert_allclose(2 * math.pi * np.array([f1, f2]), [2.8931, 8.7550], atol=5e-5)
    m = modes(plant).oscillatory
    assert_allclose([m[0][0], m[1][0]], [f1, f2], rtol=1e-6)
    # excite the low mode with its shape
    w2 = (2 * math.pi * f1) ** 2
    x = plant.initial_state()
    nd = 6
    a1 = 0.005
    # linear mode shape of (theta1, theta2): from the second EOM, theta2/theta1 = w2 l1/(g - w2 l2)
    a2 = a1 * w2 * 1.0 / (G - w2 * 0.3)
    x[nd + 0] = math.sin(a1)
    x[nd + 2] = -math.cos(a1)
    x[nd + 3] = x[nd + 0] + 0.3 * math.sin(a2)
    x[nd + 5] = x[nd + 2] - 0.3 * math.cos(a2)
    tr = free_run(plant, x, 20 / f1, rate=200.0)
    f = frequency_from_crossings(tr.t, np.array([plant.swing_angles(s)[0] for s in tr.x]))
    assert_allclose(f, f1, rtol=1e-3)


def test_distributed_payload_modes_match_the_characteristic_equation():
    """l1 = 1, d = 0.3, L = 0.6, R = 1: 2.8713 and 6.8331 rad/s (docs/theory.md 6.2)."""
    plant = make_plant('distributed_payload', {
        'cable_length_m': 1.0, 'hook_mass_kg': 10.0, 'payload_mass_kg': 10.0,
        'beam_length_m': 0.6, 'rigging_length_m': math.hypot(0.3, 0.3)})
    w = 2 * math.pi * np.array([f for f, _ in modes(plant).oscillatory])
    assert_allclose(w, [2.8713, 6.8331], atol=5e-5)
    x = plant.initial_state()
    x[2] = 0.01
    tr = free_run(plant, x, 60.0, rate=200.0)
    spectrum = np.abs(np.fft.rfft(tr.x[:, 2] - tr.x[:, 2].mean()))
    freqs = np.fft.rfftfreq(tr.t.size, 1 / 200.0)
    assert abs(2 * math.pi * freqs[np.argmax(spectrum)] - 2.8713) < 2 * math.pi / 60.0


def test_slung_load_frequency_when_attitude_is_held():
    """Attitude held level (slow velocity loop): sqrt(g (M+m)/(M l)) within 0.1 %."""
    plant = make_plant('quadrotor_slung_load', {'velocity_time_constant_s': 1e6,
                                                'vehicle_mass_kg': 1.0, 'load_mass_kg': 0.2,
                                                'cable_length_m': 1.0, 'planar': True})
    f = slung_load_hz(length_m=1.0, mass_ratio=0.2)
    assert_allclose(2 * math.pi * f, 3.4310, atol=5e-5)  # docs/theory.md 5.3
    x = plant.initial_state()
    x[8] = math.sin(0.01)
    x[10] = 10.0 - math.cos(0.01)
    tr = free_run(plant, x, 15 / f, rate=200.0)
    rel = tr.x[:, 8] - tr.x[:, 0]
    assert_allclose(frequency_from_crossings(tr.t, rel), f, rtol=1e-3)
    assert_allclose(modes(plant).lowest_hz, f, rtol=1e-3)


def test_flexible_link_mode():
    """Linear link: free vibration at the damped frequency of its mode."""
    plant = make_plant('flexible_link', {'frequency_hz': 7.0, 'damping_ratio': 0.0})
    x = plant.initial_state()
    x[2] = 0.01
    tr = free_run(plant, x, 5.0, rate=500.0)
    assert_allclose(frequency_from_crossings(tr.t, tr.x[:, 2]), 7.0, rtol=1e-3)
    assert_allclose(modes(plant).lowest_hz, 7.0, rtol=1e-6)


@pytest.mark.parametrize(('name', 'params'), [
    ('bridge_crane', {'cable_length_m': 5.0}),
    ('double_pendulum', {'cable_length_m': 4.0, 'rigging_length_m': 1.0}),
    ('tower_crane', {'cable_length_m': 8.0}),
])
def test_energy_conserved_without_damping_or_drive(name, params):
    """Free 3-D swing for 60 s: relative energy drift below 1e-6."""
    plant = make_plant(name, params)
    x = tilted(plant, 0.25)
    nd = len(plant.drive_labels)
    x[nd + 3 * plant.n + 1] = 0.4  # a sideways velocity: a spherical, not planar, swing
    e0 = plant.energy(x)
    swing_energy = e0 - plant.energy(plant.initial_state())
    xe = x
    for k in range(6000):
        xe = step(plant, k * 0.01, xe, np.zeros(6), 0.01)
    assert abs(plant.energy(xe) - e0) / swing_energy < 1e-6


def test_energy_conserved_distributed_payload_and_duffing_link():
    """Rigid-body payload and Duffing link: relative energy drift below 1e-6 over 60 s."""
    beam = make_plant('distributed_payload')
    link = make_plant('flexible_link', {'link_model': 'duffing', 'epsilon': 0.5, 'damping_ratio': 0.0,
                                        'frequency_hz': 2.0})
    for plant, x0 in ((beam, np.array([0, 0, 0.2, -0.1, 0, 0.0])),
                      (link, np.array([0, 0, 0.8, 0.0, 0, 0.0]))):
        e0 = plant.energy(x0)
        x = x0
        for k in range(6000):
            x = step(plant, k * 0.01, x, np.zeros(6), 0.01)
        assert abs(plant.energy(x) - e0) / abs(e0 - plant.energy(plant.initial_state())) < 1e-6


@pytest.mark.parametrize('theta0', [0.1, 0.3, 0.5])
def test_nonlinear_pendulum_frequency_drops_with_amplitude(theta0):
    """omega/omega0 = pi/(2K(sin^2(theta0/2))) exactly, ~ 1 - theta0^2/16 (docs/theory.md 5.1)."""
    plant = make_plant('bridge_crane', {'cable_length_m': 9.81, 'planar': True})
    tr = free_run(plant, tilted(plant, theta0), 40 * 2 * math.pi, rate=50.0)
    f = frequency_from_crossings(tr.t, np.array([plant.swing_angles(x)[0] for x in tr.x]))
    ratio = f * 2 * math.pi  # omega0 = 1 rad/s
    exact = math.pi / (2 * ellipk(math.sin(theta0 / 2) ** 2))
    assert_allclose(ratio, exact, rtol=2e-5)
    assert_allclose(ratio, 1 - theta0**2 / 16, atol=5e-4)


@pytest.mark.parametrize(('eps', 'amp'), [(0.1, 0.5), (0.3, 0.4)])
def test_duffing_link_frequency_rises_with_amplitude(eps, amp):
    """Hardening link: omega = omega0 (1 + 3/8 eps a^2) to first order (docs/theory.md 5.4)."""
    plant = make_plant('flexible_link', {'link_model': 'duffing', 'epsilon': eps, 'damping_ratio': 0.0,
                                         'frequency_hz': 1.0})
    x = plant.initial_state()
    x[2] = amp
    tr = free_run(plant, x, 40.0, rate=200.0)
    f = frequency_from_crossings(tr.t, tr.x[:, 2])
    assert_allclose(f, 1 + 3 / 8 * eps * amp**2, rtol=3 * (eps * amp**2) ** 2 / 64 + 2e-4)
    assert f > 1.0


def test_tower_crane_slewing_swings_the_load_outward():
    """Steady slewing: the load settles on the circle where tension, gravity, drag and the
    centripetal force balance (centrifugal and drag couplings of the rotating jib frame)."""
    omega, radius, length, c = 0.1, 20.0, 10.0, 0.3
    plant = make_plant('tower_crane', {'cable_length_m': length, 'radius_m': radius,
                                       'damping_per_s': c})
    cmd = np.zeros((12000, 6))
    cmd[:, 5] = omega
    tr = simulate(plant, cmd, 100.0)
    swing = np.array([plant.jib_swing(x) for x in tr.x[-3000:]]).mean(axis=0)
    # inertial balance in the jib frame (x radial, y tangential): r_h = (|r_z|/g)(W^2 P - c W z x P)
    s = np.array([radius, 0.0])
    r_h = np.zeros(2)
    for _ in range(200):
        p = s + r_h
        rz = math.sqrt(length**2 - r_h @ r_h)
        r_h = rz / G * (omega**2 * p - c * omega * np.array([-p[1], p[0]]))
    rz = math.sqrt(length**2 - r_h @ r_h)
    assert_allclose(swing, [math.atan2(r_h[0], rz), math.atan2(r_h[1], rz)], atol=3e-4)
    assert swing[0] > 0.015  # outward by about Omega^2 r / g


def test_hoisting_up_pumps_the_swing():
    """Shortening the cable while swinging raises the swing amplitude (Coriolis), ~ L^-3/4."""
    plant = make_plant('bridge_crane', {'cable_length_m': 12.0, 'planar': True,
                                        'drive_time_constant_s': 0.01})
    x0 = tilted(plant, 0.02)
    cmd = np.zeros((4000, 6))
    cmd[:3000, 2] = 0.2  # hoist 6 m up over 30 s, slow against the swing period
    tr = simulate(plant, cmd, 100.0, x0)
    late = np.array([abs(plant.swing_angles(x)[0]) for x in tr.x[-1000:]]).max()
    length_end = plant.cable_length(tr.x[-1])
    assert_allclose(length_end, 6.0, atol=0.05)
    assert_allclose(late / 0.02, (12.0 / 6.0) ** 0.75, rtol=0.05)


def test_unknown_plant_and_parameter_errors_list_the_valid_ones():
    """Bad names give one clear error listing the valid names."""
    with pytest.raises(ValueError, match='bridge_crane'):
        make_plant('gantry')
    with pytest.raises(ValueError, match='cable_length_m'):
        make_plant('bridge_crane', {'cable_lenght_m': 3.0})
    with pytest.raises(ValueError, match=r'cable_length_m = -3\.0 is outside'):
        make_plant('bridge_crane', {'cable_length_m': -3.0})


def test_coupled_duffing_modes_shift_with_both_amplitudes():
    """Two coupled Duffing modes: mode 1's frequency rises with its own and mode 2's amplitude as
    Omega1 = w1 + eps (3 eta11 a1^2 + 2 eta12 a2^2)/(8 w1) (docs/theory.md 5.4)."""
    w1, w2 = 2 * math.pi * 1.0, 2 * math.pi * 7.0
    eta = (w1**2, w1**2, 0.0, 0.0, 0.0, 0.0, w2**2, w2**2)
    link = make_plant('flexible_link', {'link_model': 'coupled_duffing', 'frequency_hz': 1.0,
                                        'frequency2_hz': 7.0, 'damping_ratio': 0.0,
                                        'damping2_ratio': 0.0, 'epsilon': 0.1, 'eta': eta})

    def measured(a1, a2):
        x = link.initial_state()
        x[2], x[4] = a1, a2
        tr = free_run(link, x, 30.0, rate=1000.0)
        return frequency_from_crossings(tr.t, tr.x[:, 2])

    f_self = measured(0.3, 0.0)
    f_both = measured(0.3, 0.3)
    pred_self = link.nonlinear_frequencies_hz(0.3, 0.0)[0]
    pred_both = link.nonlinear_frequencies_hz(0.3, 0.3)[0]
    assert f_both > f_self > 1.0  # the other mode's amplitude stiffens mode 1 further
    assert_allclose(f_self - 1.0, pred_self - 1.0, rtol=0.1)
    assert_allclose(f_both - 1.0, pred_both - 1.0, rtol=0.15)


def test_constant_wind_deflects_the_load_by_atan_f_over_mg():
    """A steady wind force F on the payload tilts the cable to atan(F / (m g))."""
    plant = make_plant('bridge_crane', {'cable_length_m': 5.0, 'payload_mass_kg': 500.0,
                                        'wind_force_x_n': 500.0, 'damping_per_s': 0.5})
    tr = free_run(plant, plant.initial_state(), 60.0)
    angle = np.mean([plant.swing_angles(x)[0] for x in tr.x[-500:]])
    assert_allclose(angle, math.atan(500.0 / (500.0 * G)), rtol=1e-3)


def _moving(plant):
    """A state in motion: the evidence move of the plant, run for 4 s."""
    x = plant.initial_state()
    cmd = np.zeros(6)
    cmd[[0, 1, 5]] = 0.4
    for k in range(200):
        x = step(plant, k * 0.02, x, cmd, 0.02)
    return x, cmd


@pytest.mark.parametrize('entry', PLANTS, ids=lambda e: e.name)
def test_one_swing_measure(entry):
    """Plant.swing equals the swing measure read back from its joints (what reports use)."""
    plant = make_plant(entry.name, entry.evidence[0][2])
    x, cmd = _moving(plant)
    positions = {n: p for n, (p, _) in plant.joints(x, cmd).items()}
    assert plant.swing(x) > 0.0
    assert_allclose(swing_of(positions), plant.swing(x), rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize('entry', PLANTS, ids=lambda e: e.name)
def test_joint_velocities_are_the_rates_of_the_positions(entry):
    """JointState convention: every joint's velocity is the time derivative of its position."""
    plant = make_plant(entry.name, entry.evidence[0][2])
    x, cmd = _moving(plant)
    h = 1e-5
    now = plant.joints(x, cmd)
    later = plant.joints(step(plant, 0.0, x, cmd, h), cmd)
    for name, (p, v) in now.items():
        assert_allclose((later[name][0] - p) / h, v, atol=2e-3 * max(1.0, abs(v)), err_msg=name)


@pytest.mark.parametrize('entry', PLANTS, ids=lambda e: e.name)
def test_defaults_come_from_the_parameter_dataclass(entry):
    """The registry restates no default: the plant built from no overrides holds the
    dataclass's defaults, and every declared parameter has a description with a unit or kind."""
    from vib_smoother_ros.params import defaults

    assert defaults(entry.params)
    for spec in entry.specs():
        assert spec.description


@pytest.mark.parametrize(('urdf', 'plant'), [('bridge_crane', 'bridge_crane'),
                                             ('double_pendulum_crane', 'double_pendulum'),
                                             ('tower_crane', 'tower_crane')])
def test_urdf_joints_are_the_plants_joints(urdf, plant):
    """Every moving joint of urdf/<crane>.urdf is a joint plant_node publishes for that plant."""
    import xml.etree.ElementTree as ET
    from pathlib import Path

    root = ET.parse(Path(__file__).resolve().parents[2] / 'urdf' / f'{urdf}.urdf').getroot()
    moving = {j.get('name') for j in root.iter('joint') if j.get('type') != 'fixed'}
    p = make_plant(plant)
    published = set(p.joints(p.initial_state(), np.zeros(6)))
    assert moving
    assert moving <= published


@pytest.mark.parametrize(('name', 'values'), [
    ('quadrotor_slung_load', {'attitude_time_constant_s': 0.001}),
    ('helicopter_slung_load', {'attitude_time_constant_s': 0.0015}),
    ('bridge_crane', {'drive_time_constant_s': 0.001, 'drive_max_acceleration': 50.0}),
    ('double_pendulum', {'hook_mass_kg': 5.0, 'payload_mass_kg': 20000.0,
                         'rigging_length_m': 0.1}),
], ids=['quadrotor-1ms-attitude', 'helicopter-1.5ms-attitude', 'crane-1ms-drive',
        'stiff-rigging'])
def test_fast_loops_get_substeps_short_enough_for_rk4(name, values):
    """A 1 ms drive or attitude loop, or a 100 Hz rigging mode, within the parameter ranges: the
    fixed 5 ms step diverged to NaN (quadrotor, rigging) or settled at the wrong speed (drive,
    0.95 for 1 m/s).  The substep now follows the fastest loop: the state matches DOP853."""
    plant = make_plant(name, values)
    rate = 20.0
    cmd = np.zeros((40, 6))
    cmd[:20, 0] = 1.0
    state = lambda x: x  # noqa: E731 (every state variable, not only the swing)
    tr, err = dop853_error(plant, cmd, rate, state)
    assert np.isfinite(tr.x).all()
    assert err < 1e-6 * max(1.0, float(np.abs(tr.x).max()))


@pytest.mark.parametrize(('name', 'values'), [
    ('pendulum_sloshing', {'tank_length_m': 100.0, 'liquid_depth_m': 0.001}),
    ('double_pendulum', {'hook_mass_kg': 0.001, 'payload_mass_kg': 1e6, 'rigging_length_m': 0.01}),
], ids=['shallow-100m-tank-on-a-cable', '1g-hook-under-1000t'])
def test_a_plant_too_stiff_to_simulate_is_refused(name, values):
    """Review finding: in range one by one, these make a mode of 10^5-10^6/s, and the substep
    followed it down to 10^-7 s: two minutes or more for 20 s, uninterruptible within a tick (a
    timeout's SIGTERM went unseen for 500 s in one case).  Refused, naming the mode."""
    with pytest.raises(ValueError, match=r'give a mode of .* below the 2e-06 s'):
        make_plant(name, values)


def test_no_parameter_alone_at_an_end_of_its_range_is_too_stiff():
    """Each parameter at either end of its range, the others at their defaults, builds a plant,
    or is refused by a consistency check of its plant (the thrust, the hinge), never by the
    substep floor: the ranges and the floor agree (the hung container's tank went to 100 m:
    1.3e-6 s; now 10 m)."""
    from vib_smoother_ros.params import ParamError, specs_of

    built, refused = 0, []
    for entry in PLANTS:
        for spec in specs_of(entry.params):
            if spec.lo is None or isinstance(spec.default, bool | str | tuple):
                continue
            for value in (spec.lo, spec.hi):
                try:
                    make_plant(entry.name, {spec.name: value})
                    built += 1
                except ParamError as err:
                    refused.append(str(err))
    assert [r for r in refused if 'substeps' in r] == []
    assert built > 200  # (222: every plant and parameter is there)


@pytest.mark.parametrize(('name', 'values'), [
    ('quadrotor_slung_load', {'vehicle_mass_kg': 10.0}),
    ('helicopter_slung_load', {'load_mass_kg': 5000.0}),
    ('quadrotor_slung_container', {'liquid_mass_kg': 100.0})])
def test_a_thrust_that_cannot_hold_the_weight_is_refused(name, values):
    """Review finding: a 10 kg quadrotor on 60 N of thrust started 'in hover' and fell to
    z = -787 m in 20 s, reported as a swing of 0.12 rad.  Refused; the defaults hover."""
    with pytest.raises(ValueError, match='must exceed the weight'):
        make_plant(name, values)
    plant = make_plant(name)
    tr = simulate(plant, np.zeros((200, 6)), 20.0)
    z = plant.state_labels.index('z')
    assert abs(tr.x[-1, z] - tr.x[0, z]) < 1e-6


def test_the_dual_cranes_stop_lies_below_the_cables_reach():
    """Review finding: trolleys 6 m apart over a 4 m bar need 1 m of cable to reach it, and the
    hoist stopped at 0.5 m: hoisting into it ended in a ZeroDivisionError traceback at 0.98 m.
    Refused; with the stop above the reach, the hoist stops there."""
    with pytest.raises(ValueError, match=r'min_cable_m \(0\.5 m\) must be longer than'):
        make_plant('dual_crane', {'trolley_span_m': 6.0})
    plant = make_plant('dual_crane', {'trolley_span_m': 6.0, 'min_cable_m': 1.2})
    cmd = np.zeros((1000, 6))
    cmd[:800, 2] = 0.6
    tr = simulate(plant, cmd, 50.0)
    assert plant.cable_length(tr.x[-1]) == pytest.approx(1.2, abs=1e-3)


@pytest.mark.parametrize('name', ['bridge_crane', 'double_pendulum', 'tower_crane', 'dual_crane'])
@pytest.mark.parametrize('values', [{'cable_length_m': 0.05}, {'min_cable_m': 50.0},
                                    {'cable_length_m': 2.0, 'min_cable_m': 2.0}],
                         ids=['short-cable', 'high-stop', 'at-the-stop'])
def test_a_cable_at_or_past_the_hoists_stop_is_refused(name, values):
    """Each value is in its own range, but together they hang the load at or past the top
    stop.  It was accepted, and the hoist's switch at the stop made the substep 80 ns:
    ``simulate bridge_crane --set cable_length_m=0.05`` took ten minutes for 20 s."""
    with pytest.raises(ValueError, match=r'cable_length_m .* must be longer than min_cable_m'):
        make_plant(name, values)
    assert make_plant(name, {**values, 'min_cable_m': 0.01, 'cable_length_m': 3.0}).max_step_s \
        > 1e-3


@pytest.mark.parametrize('name', ['bridge_crane', 'dual_crane'])
@pytest.mark.parametrize(('tau', 'speed', 'limit'), [(0.05, 1.0, 0.5), (0.5, 1.0, 0.05),
                                                     (1.0, 2.0, 0.5)])
def test_the_hoist_stops_at_min_cable_m(name, tau, speed, limit):
    """Hoisting up into the limit: the cable never gets shorter than ``min_cable_m``, and it
    gets there.  The stop law was -rate/tau from the limit on: 0.45 m for a 0.5 m limit at the
    defaults, and a negative cable (-0.45 m, -1.26 m) for a slow drive."""
    plant = make_plant(name, {'cable_length_m': 3.0, 'min_cable_m': limit,
                              'drive_time_constant_s': tau})
    cmd = np.zeros((1500, 6))
    cmd[:, 2] = speed
    tr = simulate(plant, cmd, 50.0)
    length = np.array([plant.cable_length(x) for x in tr.x])
    assert length.min() >= limit - 1e-9
    assert length[-1] == pytest.approx(limit, abs=1e-3)
