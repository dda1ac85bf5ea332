"""The look-ahead while the hoist moves: warped taps, the retapped pipeline, the engine with
``hoist_axis``, and the commissioned hoisting move on the bridge crane (issue 17's 1 % bound)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from scipy.integrate import solve_ivp

from test.engine.pendulum_oracle import residual_swing_hoisting
from vib_smoother_ros.engine.config import ConfigError, SmootherConfig
from vib_smoother_ros.engine.diagnostics import entries
from vib_smoother_ros.engine.driver import Driver, run_commands
from vib_smoother_ros.engine.smoother import DRIFT_REPLAN_S, CommandSmoother
from vib_smoother_ros.engine.streaming import Pipeline
from vib_smoother_ros.plants.metrics import move_metrics
from vib_smoother_ros.plants.registry import make_plant
from vib_smoother_ros.shaping.designs import design
from vib_smoother_ros.shaping.discretize import fir_taps
from vib_smoother_ros.shaping.lookahead import (
    hoist_course,
    replan,
    swing_solution,
    warp_taps,
)
from vib_smoother_ros.shaping.tuning import pendulum_hz
from vib_smoother_ros.types import G


def test_a_still_course_leaves_the_taps_as_they_are():
    taps = fir_taps(design('two-piece', frequency_hz=pendulum_hz(length_m=9.0)), 50.0)
    still = np.full(taps.size + 2, 9.0)
    w = math.sqrt(G / 9.0)
    assert_allclose(warp_taps(taps, w, 50.0, swing_solution(still, 50.0)), taps, atol=1e-12)


def test_the_free_solution_solves_the_hoisted_pendulum():
    """z along a steady hoist (9 m -> 4 m at 0.5 m/s): real and imaginary parts against
    solve_ivp of psi'' = -g/L psi (the course is linear: no L'' term), to RK4's error at the
    tick rate (about 1e-6 here)."""
    rate = 50.0
    course = hoist_course(9.0, 0.5, 0.5, 1.0, rate_hz=rate, ticks=400, lo_m=4.0, hi_m=20.0)
    swing = swing_solution(course, rate)
    w0 = math.sqrt(G / 9.0)

    def rhs(t, x):
        ell = 9.0 - 0.5 * t
        return [x[1], -G / ell * x[0], x[3], -G / ell * x[2]]
    t = np.arange(401) / rate
    sol = solve_ivp(rhs, (0.0, 8.0), [w0 ** -0.5, 0.0, 0.0, w0 ** 0.5], t_eval=t, rtol=1e-11,
                    atol=1e-13)
    z = swing.amplitude * np.exp(1j * swing.phase)
    assert_allclose(z.real, sol.y[0], atol=1e-5)
    assert_allclose(z.imag, sol.y[2], atol=1e-5)


def test_the_course_slews_the_hoist_then_holds_inside_the_range():
    # 0.2 m/s up, slewing to 0.6 m/s at 0.5 m/s^2: 0.8 s of ramp, then 0.6 m/s
    course = hoist_course(9.0, 0.2, 0.6, 0.5, rate_hz=100.0, ticks=2000, lo_m=2.0, hi_m=20.0)
    t = np.arange(2001) / 100.0
    risen = np.where(t < 0.8, 0.2 * t + 0.25 * t * t, 0.2 * 0.8 + 0.16 + 0.6 * (t - 0.8))
    assert_allclose(course, np.clip(9.0 - risen, 2.0, 20.0), atol=1e-12)
    assert course[-1] == 2.0  # the range stops the prediction


def _residual_after_impulses(taps, rate, course, g=G):
    """Swing amplitude [rad] after velocity steps ``taps`` at ticks, on a cable following
    ``course`` (linear pendulum with the Coriolis term, solve_ivp between ticks)."""
    th = om = 0.0
    dt = 1.0 / rate
    for k in range(course.size - 1):
        if k < taps.size:
            om -= taps[k] / course[k]
        l0, ldot = course[k], (course[k + 1] - course[k]) / dt

        def rhs(_t, x, l0=l0, ldot=ldot):
            ell = l0 + ldot * _t
            return [x[1], -(2.0 * ldot * x[1] + g * x[0]) / ell]
        th, om = solve_ivp(rhs, (0.0, dt), [th, om], rtol=1e-10, atol=1e-13).y[:, -1]
    return float(math.hypot(th, om / math.sqrt(g / course[-1])))


@pytest.mark.parametrize('shaper', ['zv', 'mzv', 'zvd', 'two-piece', 'four-piece'])
def test_warped_taps_cancel_the_swing_of_a_hoisted_pendulum(shaper):
    """Hoisting 9 m -> 4 m at 2 m/s (from rest, 2 m/s^2) while the kernel passes: the taps of
    9 m leave a swing the warped ones all but remove (independent solve_ivp oracle)."""
    rate = 50.0
    taps = fir_taps(design(shaper, frequency_hz=pendulum_hz(length_m=9.0)), rate)
    course = hoist_course(9.0, 0.0, 2.0, 2.0, rate_hz=rate, ticks=taps.size + 200, lo_m=4.0,
                          hi_m=20.0)
    w = math.sqrt(G / 9.0)
    plain = _residual_after_impulses(taps, rate, course)
    warped = _residual_after_impulses(warp_taps(taps, w, rate, swing_solution(course, rate)),
                                      rate, course)
    unshaped = _residual_after_impulses(np.ones(1), rate, course)
    assert plain > 0.005 * unshaped  # the bug: a kernel of the length now, not of its course
    assert warped < 0.002 * unshaped
    assert warped < 0.1 * plain


@pytest.mark.parametrize(('shaper', 'sent'), [('zv', 50), ('two-piece', 50), ('two-piece', 150),
                                               ('two-piece', 250), ('four-piece', 300)])
def test_replanned_output_cancels_the_swing_when_the_hoist_starts_midway(shaper, sent):
    """A unit increment spread at 9 m; after ``sent`` ticks the hoist starts (9 m -> 4 m in
    2.5 s).  What was pending, re-placed along the new course, cancels with what was sent; left
    where it was, it does not.  The sum stays 1 (to the rounding of a sum)."""
    rate = 50.0
    taps = fir_taps(design(shaper, frequency_hz=pendulum_hz(length_m=9.0)), rate)
    n = 3 * taps.size + 400
    still = np.full(n, 9.0)
    hoisted = hoist_course(9.0, 0.0, 2.0, 2.0, rate_hz=rate, ticks=n - sent - 1, lo_m=4.0,
                           hi_m=20.0)
    actual = np.concatenate((still[:sent], hoisted))
    new = swing_solution(hoisted, rate)
    old = swing_solution(still[sent:], rate, new.w0)
    moved = replan(taps[sent:], old, new, warp_taps(taps, new.w0, rate, new))
    sequence = np.concatenate((taps[:sent], moved))
    assert math.fsum(sequence) == pytest.approx(1.0, abs=1e-14)
    course = actual[:max(sequence.size, taps.size) + 300]
    unshaped = _residual_after_impulses(np.ones(1), rate, course)
    left = _residual_after_impulses(taps, rate, course)
    replanned = _residual_after_impulses(sequence, rate, course)
    assert replanned < 0.002 * unshaped
    assert replanned < 0.2 * left


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.0, 1.0), st.integers(2, 40), st.booleans()),
                min_size=1, max_size=30), st.randoms(use_true_random=False))
def test_a_warped_pipeline_emits_each_increment_with_its_taps_and_what_is_placed(pushes, rnd):
    """Every increment leaves with the taps in force when it arrived, longer rings included;
    output re-placed between steps replaces what was pending; the pending moments are always
    those of what is still to come (brute-force superposition)."""
    first = np.array([0.25, 0.5, 0.25])
    pipe = Pipeline(design('zv', frequency_hz=1.0), 50.0, first)
    t_end = sum(n for _, n, _ in pushes) + 400
    expected = np.zeros(t_end + 200)
    out = np.zeros(t_end)
    taps = first
    t = 0
    for d, n, move in pushes:
        if move and pipe.pending(t).size:  # re-place what is pending: reversed, a tick later
            pending = pipe.pending(t)
            assert_allclose(pending, expected[t:t + pending.size], atol=1e-12)
            placed = np.concatenate(([0.0], pending[::-1]))
            pipe.place(t, placed)
            expected[t:] = 0.0
            expected[t:t + placed.size] = placed
        if rnd.random() < 0.5:
            taps = np.array([rnd.random() + 0.01 for _ in range(n)])
            taps /= taps.sum()
            pipe.retap(t, taps)
        expected[t:t + taps.size] += d * taps
        out[t] = pipe.step(t, d)
        t += 1
        m0, m1 = pipe.pending_moments()
        rest = expected[t:]
        assert m0 == pytest.approx(rest.sum(), abs=1e-9)
        assert m1 == pytest.approx(np.dot(np.arange(1, rest.size + 1), rest), abs=1e-7)
    while t < t_end:
        out[t] = pipe.step(t, 0.0)
        t += 1
    assert_allclose(out, expected[:t_end], atol=1e-12)
    assert pipe.idle(t)


def test_only_a_warped_pipeline_takes_new_taps():
    pipe = Pipeline(design('zv', frequency_hz=1.0), 50.0)
    with pytest.raises(TypeError):
        pipe.retap(0, np.ones(1))
    with pytest.raises(TypeError):
        pipe.place(0, np.ones(1))


def test_a_shaped_hoist_axis_is_refused():
    with pytest.raises(ConfigError, match='hoist_axis'):
        SmootherConfig.from_mapping({'hoist_axis': 'linear.x'})
    with pytest.raises(ConfigError, match='hoist_axis'):
        SmootherConfig.from_mapping({'hoist_axis': 'up'})


RATE = 50.0
TRAVEL = {'rate_hz': RATE, 'axes': ['linear.x'], 'cable_length_m': 9.0, 'min_length_m': 1.0,
          'max_length_m': 20.0, 'length_timeout_s': 0.0,
          'max_velocity': [1.0, 1.0, 2.0, 1.0, 1.0, 1.0],
          'max_acceleration': [0.5, 0.5, 2.0, 0.5, 0.5, 0.5]}


def _hoisting_move(shaper, hoist_axis, hoist=(1.0, 10.0), **extra):
    """0.8 m/s for 10 s while the hoist raises the load 9 m -> 4 m over ``hoist`` (start,
    duration) [s]; the cable follows the engine's own hoist output.  Returns the trolley command,
    the cable lengths, the hoist command published and the engine."""
    eng = CommandSmoother(SmootherConfig.from_mapping({**TRAVEL, 'shaper': shaper,
                                                       'hoist_axis': hoist_axis, **extra}))
    n = int(70 * RATE)
    length = 9.0
    xs, lengths, zs = [], [], []
    for k in range(n):
        t = k / RATE
        stamp = round(t * 1e9)
        up = 5.0 / hoist[1] if hoist[0] <= t < hoist[0] + hoist[1] else 0.0
        eng.set_command(stamp, [0.8 if 1.0 <= t < 11.0 else 0.0, 0.0, up, 0.0, 0.0, 0.0])
        eng.set_length(stamp, length)
        out = eng.tick(stamp)
        assert np.all(np.isfinite(out))
        xs.append(out[0])
        lengths.append(length)
        zs.append(out[2])
        length -= out[2] / RATE
    return np.array(xs), np.array(lengths), np.array(zs), eng


@pytest.mark.parametrize(('shaper', 'hoist'), [('zv', (1.0, 10.0)), ('mzv', (1.0, 10.0)),
                                               ('two-piece', (2.0, 2.5)),
                                               ('four-piece', (6.0, 2.5))])
def test_look_ahead_removes_the_swing_hoisting_leaves_and_keeps_the_distance(shaper, hoist):
    """Hoisting 9 m -> 4 m during an 8 m move (over the whole move, or fast while the start is
    still being spread, or after it): the look-ahead leaves under 1 % of the unshaped swing and a
    tenth of the live retune's (exact pendulum oracle), with the same distance, no command step
    and the hoist untouched."""
    raw = residual_swing_hoisting(*_hoisting_move('none', '', hoist)[:2], RATE)
    x_plain, l_plain, z_plain, _ = _hoisting_move(shaper, '', hoist)
    x_look, l_look, z_look, eng = _hoisting_move(shaper, 'linear.z', hoist)
    assert_array_equal(z_look, z_plain)  # the hoist passes through untouched
    assert abs(l_look[-1] - 4.0) < 1e-6
    plain = residual_swing_hoisting(x_plain, l_plain, RATE)
    look = residual_swing_hoisting(x_look, l_look, RATE)
    assert look < 0.01 * raw
    assert look < 0.1 * plain
    assert x_look.sum() / RATE == pytest.approx(8.0, abs=0.01)
    assert np.max(np.abs(np.diff(x_look))) <= 1.1 * 0.5 / RATE + 1e-12
    assert np.max(np.abs(x_look)) <= 1.0
    assert eng.idle


def test_with_the_hoist_still_the_look_ahead_changes_nothing():
    """hoist_axis set but the hoist never moves: the same command, to rounding (one tap stage
    instead of the running sums)."""
    x_plain = _hoisting_move('two-piece', '', hoist=(100.0, 1.0))[0]
    x_look = _hoisting_move('two-piece', 'linear.z', hoist=(100.0, 1.0))[0]
    assert_allclose(x_look, x_plain, atol=1e-12)


def test_diagnostics_say_when_the_look_ahead_is_in_force():
    """look_ahead is true while the hoist moves, on the move or at rest, and false once the hoist
    is still."""
    eng = CommandSmoother(SmootherConfig.from_mapping({**TRAVEL, 'hoist_axis': 'linear.z'}))
    length = 9.0

    def tick(k, vx, up):
        nonlocal length
        eng.set_command(k * 20_000_000, [vx, 0.0, up, 0.0, 0.0, 0.0])
        eng.set_length(k * 20_000_000, length)
        length -= eng.tick(k * 20_000_000)[2] / RATE
        return eng.status().axes[0].look_ahead

    assert [tick(k, 0.5, 0.4 if k >= 5 else 0.0) for k in range(10)] == [False] * 5 + [True] * 5
    values = dict(entries(eng.status(), 'smoother')[1].values)
    assert values['look_ahead'] == 'true'
    assert all(tick(k, 0.0, 0.2) for k in range(10, 1500))  # the trolley rests, the hoist not
    assert eng.output[0] == 0.0
    still = [tick(k, 0.0, 0.0) for k in range(1500, 1600)]  # the hoist brakes in 5 ticks
    assert not any(still[10:])


def test_without_a_measured_length_the_look_ahead_stays_off():
    """No length stream: the engine cannot know where the hoisted cable is, so it designs at
    cable_length_m like an engine without hoist_axis (the same output, bit for bit) and says so;
    the first measurement turns the look-ahead on."""
    cfg = {**TRAVEL, 'shaper': 'zv'}
    look = CommandSmoother(SmootherConfig.from_mapping({**cfg, 'hoist_axis': 'linear.z'}))
    plain = CommandSmoother(SmootherConfig.from_mapping(cfg))
    for k in range(int(12 * RATE)):
        stamp = k * 20_000_000
        for eng in (look, plain):
            eng.set_command(stamp, [0.8 if k < 10 * RATE else 0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
        assert_array_equal(look.tick(stamp), plain.tick(stamp))
        assert not look.status().axes[0].look_ahead
    look.set_length(stamp + 20_000_000, 4.0)
    look.tick(stamp + 20_000_000)
    assert look.status().axes[0].look_ahead


@pytest.mark.parametrize('drift', ['noise', 'ramp'])
def test_a_wandering_length_with_the_hoist_still_lets_the_output_reach_exactly_zero(drift):
    """hoist_axis set, the hoist never commanded, the measured length wandering (3 mm of noise
    at 10 Hz, or a hoist moved by other means at 0.2 m/s): nothing is re-placed, so after the
    operator lets go the output drains to exactly zero, as without hoist_axis.  (Re-placing at
    every drift of more than REPLAN_M kept a residue of 1e-16 m/s in flight for as long as the
    length moved, and cost a replan a tick.)"""
    rng = np.random.default_rng(0)
    rest = {}
    for hoist in ('linear.z', ''):
        eng = CommandSmoother(SmootherConfig.from_mapping({
            **TRAVEL, 'shaper': 'two-piece', 'hoist_axis': hoist, 'length_timeout_s': 1.0}))
        length = 9.0
        for k in range(int(40 * RATE)):
            stamp = k * 20_000_000
            if k < 3 * RATE:
                eng.set_command(stamp, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
            length += 0.2 / RATE if drift == 'ramp' else 0.0
            if k % 5 == 0:
                eng.set_length(stamp, length + (0.003 * rng.standard_normal()
                                                if drift == 'noise' else 0.0))
            out = eng.tick(stamp)
            if out[0] != 0.0 or not eng.idle:
                rest[hoist] = k / RATE
        assert eng.output[0] == 0.0
        assert eng.idle
    assert rest['linear.z'] <= rest[''] + 0.5


def test_a_cable_lagging_its_hoist_is_replanned_at_most_every_50_ms():
    """The lever held, the measured length moving at half the commanded hoist speed: the course
    is off by more than REPLAN_M at nearly every tick, but a drift alone re-plans at most every
    DRIFT_REPLAN_S (each plan is O(course): at every tick of a 500 Hz engine it overloaded the
    tick)."""
    rate = 500.0
    eng = CommandSmoother(SmootherConfig.from_mapping({
        **TRAVEL, 'rate_hz': rate, 'shaper': 'two-piece', 'hoist_axis': 'linear.z',
        'max_length_rate_mps': 100.0}))
    plans = []
    new_plan = eng._new_plan

    def counted(*args):
        plans.append(eng._tick)
        return new_plan(*args)

    eng._new_plan = counted
    length = 9.0
    for k in range(int(2 * rate)):
        stamp = round(k / rate * 1e9)
        eng.set_command(stamp, [0.5, 0.0, -0.5, 0.0, 0.0, 0.0])
        eng.set_length(stamp, length)
        length -= 0.5 * eng.tick(stamp)[2] / rate
        assert eng.status().axes[0].look_ahead
    assert 10 <= len(plans) <= 2.0 / DRIFT_REPLAN_S + 3
    assert length == pytest.approx(9.0 + 0.5 * 0.5 * 2.0, abs=0.05)


def test_commissioned_zv_and_mzv_leave_under_one_percent_while_hoisting_on_the_bridge_crane():
    """The commissioning payoff with the hoist in the move: bridge crane with a 0.8 m hook the
    rigging offset accounts for, 9 m -> 4 m during an 8 m move, closed loop on the nonlinear
    plant; without hoist_axis the same ZV leaves about 10 %."""
    def residual(shaper, hoist_axis):
        plant = make_plant('bridge_crane', {'cable_length_m': 9.0, 'hook_offset_m': 0.8,
                                            'planar': True})
        cfg = SmootherConfig.from_mapping({**TRAVEL, 'shaper': shaper, 'hoist_axis': hoist_axis,
                                           'rigging_offset_m': 0.8})
        t = np.arange(int(60 * RATE)) / RATE
        cmd = np.zeros((t.size, 6))
        cmd[(t >= 1.0) & (t < 11.0), 0] = 0.8
        cmd[(t >= 1.0) & (t < 11.0), 2] = 0.5
        tr = run_commands(Driver(cfg, plant=plant), cmd)
        return move_metrics(tr.t, tr.command[:, 0], tr.t, tr.swing,
                            operator_end_s=11.0).residual_swing_rad
    raw = residual('none', '')
    assert residual('zv', '') > 0.05 * raw
    assert residual('zv', 'linear.z') < 0.01 * raw
    assert residual('mzv', 'linear.z') < 0.01 * raw
