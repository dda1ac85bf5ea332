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
from vib_smoother_ros.engine.smoother import CommandSmoother
from vib_smoother_ros.engine.streaming import Pipeline
from vib_smoother_ros.plants.metrics import move_metrics
from vib_smoother_ros.plants.registry import make_plant
from vib_smoother_ros.shaping.designs import design
from vib_smoother_ros.shaping.discretize import fir_taps
from vib_smoother_ros.shaping.lookahead import course_ticks, hoist_course, warp_taps
from vib_smoother_ros.shaping.tuning import pendulum_hz

G = 9.80665


def test_a_still_course_leaves_the_taps_as_they_are():
    taps = fir_taps(design('two-piece', frequency_hz=0.2), 50.0)
    still = np.full(course_ticks(taps, 9.0, 20.0), 9.0)
    assert_allclose(warp_taps(taps, still), taps, atol=1e-12)


def test_the_course_slews_the_hoist_then_holds_inside_the_range():
    # 0.2 m/s up, slewing to 0.6 m/s at 0.5 m/s^2: 0.8 s of ramp, then 0.6 m/s
    course = hoist_course(9.0, 0.2, 0.6, 0.5, rate_hz=100.0, ticks=2000, lo_m=2.0, hi_m=20.0)
    t = np.arange(2001) / 100.0
    risen = np.where(t < 0.8, 0.2 * t + 0.25 * t * t, 0.2 * 0.8 + 0.16 + 0.6 * (t - 0.8))
    assert_allclose(course, np.clip(9.0 - risen, 2.0, 20.0), atol=1e-12)
    assert course[-1] == 2.0  # the range stops the prediction


def test_after_the_horizon_the_course_stops_the_hoist_at_its_acceleration_limit():
    course = hoist_course(9.0, 0.5, 0.5, 1.0, rate_hz=100.0, ticks=600, lo_m=1.0, hi_m=20.0,
                          horizon_s=2.0)
    # 0.5 m/s for 2 s, then 0.5 s of braking at 1 m/s^2 (0.125 m), then still
    assert course[200] == pytest.approx(8.0, abs=1e-12)
    assert course[250] == pytest.approx(8.0 - 0.125, abs=1e-12)
    assert_array_equal(course[250:], course[250])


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


@pytest.mark.parametrize(('shaper', 'share'), [('zv', 0.02), ('mzv', 0.02), ('zvd', 0.02),
                                               ('two-piece', 0.3)])
def test_warped_taps_cancel_the_swing_of_a_hoisted_pendulum(shaper, share):
    """Hoisting 9 m -> 5 m at 0.5 m/s while the kernel passes: the taps of 9 m leave a swing the
    warped ones cut to ``share`` of it (independent solve_ivp oracle; measured 0.010, 0.006,
    0.0006 and 0.23: the first-order warp is exact only as the hoist slows against the swing)."""
    rate = 50.0
    taps = fir_taps(design(shaper, frequency_hz=pendulum_hz(length_m=9.0)), rate)
    course = hoist_course(9.0, 0.5, 0.5, 1.0, rate_hz=rate,
                          ticks=course_ticks(taps, 9.0, 20.0) + 200, lo_m=5.0, hi_m=20.0)
    plain = _residual_after_impulses(taps, rate, course)
    warped = _residual_after_impulses(warp_taps(taps, course), rate, course)
    unshaped = _residual_after_impulses(np.ones(1), rate, course)
    assert plain > 0.01 * unshaped  # the bug: a kernel of the length now, not of its course
    assert warped < share * plain


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.0, 1.0), st.integers(2, 40)), min_size=1, max_size=30),
       st.randoms(use_true_random=False))
def test_a_retapped_pipeline_is_the_sum_of_each_increment_with_its_own_taps(pushes, rnd):
    """Every increment leaves with the taps in force when it arrived, whatever comes after,
    longer rings included; the pending moments are those of what is still to come."""
    first = np.array([0.25, 0.5, 0.25])
    pipe = Pipeline(design('zv', frequency_hz=1.0), 50.0, first)
    t_end = sum(n for _, n in pushes) + 200
    expected = np.zeros(t_end + 100)
    out = np.zeros(t_end)
    taps = first
    t = 0
    for d, n in pushes:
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


def test_a_shaped_hoist_axis_is_refused():
    with pytest.raises(ConfigError, match='hoist_axis'):
        SmootherConfig.from_mapping({'hoist_axis': 'linear.x'})
    with pytest.raises(ConfigError, match='hoist_axis'):
        SmootherConfig.from_mapping({'hoist_axis': 'up'})


RATE = 50.0
TRAVEL = {'rate_hz': RATE, 'axes': ['linear.x'], 'cable_length_m': 9.0, 'min_length_m': 1.0,
          'max_length_m': 20.0, 'length_timeout_s': 0.0,
          'max_velocity': [1.0, 1.0, 2.0, 1.0, 1.0, 1.0],
          'max_acceleration': [0.5, 0.5, 1.0, 0.5, 0.5, 0.5]}


def _hoisting_move(shaper, hoist_axis, hoist=(1.0, 10.0)):
    """0.8 m/s for 10 s while the hoist raises the load 9 m -> 4 m over ``hoist`` (start,
    duration) [s]; the cable follows the engine's own hoist output.  Returns the trolley command,
    the cable lengths and the hoist command published."""
    eng = CommandSmoother(SmootherConfig.from_mapping({**TRAVEL, 'shaper': shaper,
                                                       'hoist_axis': hoist_axis,
                                                       'hoist_horizon_s': 10.0}))
    n = int(60 * RATE)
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


@pytest.mark.parametrize('shaper', ['zv', 'mzv'])
def test_look_ahead_removes_the_swing_hoisting_leaves_and_keeps_the_distance(shaper):
    """Hoisting 9 m -> 4 m during an 8 m move: without the look-ahead ZV and MZV leave about a
    tenth of the unshaped swing; with it, under 1 % (exact pendulum oracle), with the same
    distance, no command step and the same hoist."""
    raw = residual_swing_hoisting(*_hoisting_move('none', '')[:2], RATE)
    x_plain, l_plain, z_plain, _ = _hoisting_move(shaper, '')
    x_look, l_look, z_look, eng = _hoisting_move(shaper, 'linear.z')
    assert_array_equal(z_look, z_plain)  # the hoist passes through untouched
    assert abs(l_look[-1] - 4.0) < 1e-6
    plain = residual_swing_hoisting(x_plain, l_plain, RATE)
    look = residual_swing_hoisting(x_look, l_look, RATE)
    assert plain > 0.05 * raw
    assert look < 0.01 * raw
    assert x_look.sum() / RATE == pytest.approx(8.0, abs=0.01)
    assert np.max(np.abs(np.diff(x_look))) <= 1.1 * 0.5 / RATE + 1e-12
    assert np.max(np.abs(x_look)) <= 1.0
    assert eng.idle
    assert not eng.status().axes[0].look_ahead  # a plain pipeline again once the hoist is still


def test_diagnostics_say_when_the_look_ahead_is_in_force():
    """look_ahead is true from the hoist's first tick, stays while the trolley comes to rest with
    the hoist still moving, and ends once the hoist is still, at rest too."""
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
    still = [tick(k, 0.0, 0.0) for k in range(1500, 1600)]  # the hoist brakes in 10 ticks
    assert not any(still[30:])


def test_with_the_hoist_still_the_look_ahead_changes_nothing():
    """hoist_axis set but the hoist never moves: the command is the same to the last bit."""
    x_plain = _hoisting_move('two-piece', '', hoist=(100.0, 1.0))[0]
    x_look = _hoisting_move('two-piece', 'linear.z', hoist=(100.0, 1.0))[0]
    assert_array_equal(x_look, x_plain)


def test_commissioned_zv_and_mzv_leave_under_one_percent_while_hoisting_on_the_bridge_crane():
    """The commissioning payoff with the hoist in the move: bridge crane with a 0.8 m hook the
    rigging offset accounts for, 9 m -> 4 m during an 8 m move, closed loop on the nonlinear
    plant; without hoist_axis the same ZV leaves about 10 %."""
    def residual(shaper, hoist_axis):
        plant = make_plant('bridge_crane', {'cable_length_m': 9.0, 'hook_offset_m': 0.8,
                                            'planar': True})
        cfg = SmootherConfig.from_mapping({**TRAVEL, 'shaper': shaper, 'hoist_axis': hoist_axis,
                                           'hoist_horizon_s': 10.0, 'rigging_offset_m': 0.8})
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
