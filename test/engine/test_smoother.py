"""The streaming engine under random command sequences, rates and retune schedules.

These drive :class:`CommandSmoother` tick by tick, the unit the driver runs; the driver's own
behaviour (input order, clock, faults) is in ``test_driver.py``.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.signal import lfilter

from test.engine.pendulum_oracle import residual_swing_fixed, residual_swing_hoisting
from vib_smoother_ros.engine.config import ConfigError, SmootherConfig
from vib_smoother_ros.engine.smoother import CommandSmoother
from vib_smoother_ros.shaping.designs import SHAPERS as SHAPER_DEFS
from vib_smoother_ros.shaping.discretize import fir_taps

SHAPERS = [s.name for s in SHAPER_DEFS if s.name not in ('none', 'three-hump-ei')]
FAST = {'max_acceleration': [1000.0] * 6, 'max_velocity': [10.0] * 6}


def make(**kw):
    values = {**FAST, **kw}
    return CommandSmoother(SmootherConfig.from_mapping(values))


def run(engine, commands, *, rate=None, lengths=None, start=0):
    """Feed one command per tick (x in column 0) and return the outputs (n, 6)."""
    rate = rate or engine.config.rate_hz
    dt_ns = round(1e9 / rate)
    out = []
    for k, c in enumerate(commands):
        t = (start + k) * dt_ns
        if c is not None:
            engine.set_command(t, c if np.ndim(c) else [c, 0, 0, 0, 0, 0])
        if lengths is not None and lengths[k] is not None:
            engine.set_length(t, lengths[k])
        out.append(engine.tick(t))
    return np.array(out)


profiles = st.lists(st.tuples(st.integers(1, 120), st.floats(-1.0, 1.0)), min_size=1, max_size=8)


def expand(profile, tail):
    u = np.concatenate([np.full(n, v) for n, v in profile] + [np.zeros(tail)])
    return u


@given(st.sampled_from(SHAPERS), st.floats(2.0, 40.0), st.sampled_from([50.0, 100.0, 250.0]),
       profiles)
def test_fixed_kernel_equals_lfilter_and_keeps_set_point_and_distance(shaper, length, rate, prof):
    """Fixed kernel: output == lfilter(taps, u); final value exact; integral exact (1e-9 rel)."""
    eng = make(shaper=shaper, cable_length_m=length, rate_hz=rate, synchronize_axes=False)
    taps = fir_taps(eng.config.design(shaper, eng.config.tunings[0], length), rate)
    u = expand(prof, taps.size + 5)
    y = run(eng, u)[:, 0]
    assert_allclose(y, lfilter(taps, 1.0, u), atol=1e-12)
    assert y[-1] == 0.0
    assert abs(y.sum() - u.sum()) <= 1e-9 * max(1.0, np.abs(u).sum())


@given(st.sampled_from(['two-piece', 'three-piece', 'four-piece']), st.floats(0.05, 2.0),
       st.sampled_from([50.0, 100.0]), profiles)
def test_a_lead_streams_like_lfilter_and_keeps_set_point_and_distance(shaper, lead, rate, prof):
    """With lead_time_s the kernel has negative taps; the scatter engine still equals lfilter
    with the discretiser's taps, ends exactly on the input and keeps the distance."""
    eng = make(shaper=shaper, cable_length_m=1.0, rate_hz=rate, lead_time_s=lead,
               synchronize_axes=False, max_velocity=[100.0] * 6)
    taps = fir_taps(eng.config.design(shaper, eng.config.tunings[0], 1.0), rate)
    assert taps.min() < 0.0  # the lead is really there
    u = expand(prof, taps.size + 5)
    y = run(eng, u)[:, 0]
    assert_allclose(y, lfilter(taps, 1.0, u), atol=1e-9)
    assert y[-1] == 0.0
    assert abs(y.sum() - u.sum()) <= 1e-9 * max(1.0, np.abs(u).sum())


def test_a_lead_cancels_the_sampled_loop_pole_and_needs_a_smoother():
    """The lead's taps vanish at z = exp(-dt/tau); with a shaper or a one-piece it is refused."""
    from vib_smoother_ros.shaping.discretize import discretize_factor
    from vib_smoother_ros.shaping.kernels import Lead

    taps = discretize_factor(Lead(0.867), 100.0).taps
    p = math.exp(-1.0 / 86.7)
    assert abs(taps[0] + taps[1] / p) < 1e-12
    assert math.fsum(taps) == pytest.approx(1.0, abs=1e-12)
    for shaper in ('zv', 'ei', 'one-piece'):
        with pytest.raises(ConfigError, match='lead_time_s needs a smoother'):
            SmootherConfig.from_mapping({'shaper': shaper, 'lead_time_s': 0.5})


@settings(max_examples=30)
@given(st.sampled_from(['two-piece', 'three-piece', 'zvd', 'four-piece']), st.floats(3.0, 30.0),
       st.lists(st.floats(2.0, 40.0), min_size=1, max_size=6), st.floats(0.1, 1.0),
       st.floats(0.2, 3.0))
def test_retunes_no_step_exact_final_bounded_shift(shaper, l0, schedule, accel, v):
    """Live retune without the distance correction: |dy| <= 1.1 a dt, final value exact to 1e-12,
    shift reported and bounded."""
    rate = 50.0
    eng = make(shaper=shaper, cable_length_m=l0, max_acceleration=[accel] * 6,
               max_velocity=[3.0] * 6, max_length_rate_mps=1.0, min_length_m=1.0,
               max_length_m=45.0, length_timeout_s=0.0, rate_hz=rate, conserve_distance=False)
    n_move = 1500
    lengths = [None] * n_move
    for j, ell in enumerate(schedule):
        lengths[(j + 1) * n_move // (len(schedule) + 1)] = ell
    u = [v] * n_move
    # the longest admissible kernel (a three-piece tracking a measured length is designed below
    # it, on its upper zero: 2.6 T), the stop ramp, and the last retune's settle
    tail = int((eng.config.settle_s() + v / accel + 5.0) * rate)
    y = run(eng, u + [0.0] * tail, lengths=lengths + [None] * tail)[:, 0]
    dy = np.abs(np.diff(np.r_[0.0, y]))
    assert dy.max() <= 1.1 * accel / rate + 1e-12
    assert y[-1] == 0.0
    assert np.all(np.isfinite(y))
    assert np.abs(y).max() <= 3.0
    st_ = eng.status().axes[0]
    measured = (y.sum() - np.clip(np.asarray(u + [0.0] * tail), -3, 3).sum()) / rate
    assert_allclose(st_.distance_shift, measured, atol=1e-6)  # reported == measured
    # bounded by (total change of mean delay) x (speed): delays of T .. 2T, T = 2 pi sqrt(L/g)
    worst = 2 * math.pi * (math.sqrt(46 / 9.81) - math.sqrt(1 / 9.81)) * 1.0 * min(v, 3.0)
    assert abs(st_.distance_shift) <= worst


def test_fixed_kernel_reports_zero_shift():
    """Without retunes the reported shift is zero (to rounding) after the move."""
    eng = make(cable_length_m=8.0)
    run(eng, [0.5] * 800 + [0.0] * 1500)
    assert abs(eng.status().axes[0].distance_shift) < 1e-9


def test_retune_shift_is_delay_change_times_speed():
    """A length change at constant speed shifts distance by about d(delay) x v, as documented."""
    eng = make(cable_length_m=4.0, max_length_rate_mps=100.0, min_length_m=1.0,
               length_timeout_s=0.0, conserve_distance=False)
    v = 0.6
    lengths = [None] * 6000
    lengths[2000] = 9.0
    run(eng, [v] * 6000 + [0.0] * 3000, lengths=lengths + [None] * 3000)
    delay = [2 * math.pi * math.sqrt(ell / 9.81) for ell in (4.0, 9.0)]  # two-piece: T1
    # the start was spread with the short kernel, the stop with the long one: it stops later
    assert_allclose(eng.status().axes[0].distance_shift, (delay[1] - delay[0]) * v, rtol=0.02)


@given(st.lists(st.floats(-5.0, 5.0), min_size=10, max_size=400), st.floats(0.05, 2.0),
       st.floats(0.1, 2.0), st.floats(0.0, 0.3))
def test_output_inside_limits_and_finite(cmds, vmax, amax, deadband):
    """Limits before shaping keep the output within speed and acceleration limits."""
    eng = CommandSmoother(SmootherConfig.from_mapping({
        'max_velocity': [vmax] * 6, 'max_acceleration': [amax] * 6, 'deadband': [deadband] * 6,
        'cable_length_m': 3.0, 'axes': ['linear.x', 'linear.y', 'angular.z']}))
    y = run(eng, [[c, -c, c, c, 0, c] for c in cmds] + [None] * 1200)
    assert np.all(np.isfinite(y))
    assert np.abs(y).max() <= vmax + 1e-12
    assert np.abs(np.diff(y, axis=0)).max() <= amax / 100.0 * (1 + 1e-9)
    assert eng.status().output_clamped == 0


@given(st.floats(0.2, 1.0), st.integers(50, 500))
def test_timeout_gives_a_drained_shaped_stop(v, n):
    """No command for command_timeout_s: a shaped stop to zero, then zeros (no step)."""
    eng = make(cable_length_m=2.0, command_timeout_s=0.3, max_acceleration=[2.0] * 6)
    y = run(eng, [v] * n + [None] * 1500)[:, 0]
    stop = y[n:]
    assert np.abs(np.diff(y)).max() <= 2.0 / 100 + 1e-12  # never a velocity step
    assert stop[30] > 0.0  # still moving after the timeout began: shaped, not instant
    assert stop[-1] == 0.0
    assert eng.status().timed_out
    assert eng.idle


def test_estop_zeroes_at_once_latches_and_releases_only_on_zero():
    """E-stop: output 0 on the very next tick, commands ignored while latched, release needs 0."""
    eng = make(cable_length_m=2.0)
    run(eng, [0.8] * 300)
    eng.set_estop(True)
    y = run(eng, [0.8] * 50, start=300)
    assert np.all(y == 0.0)
    assert eng.status().latched
    assert eng.status().ignored_while_latched == 50
    eng.set_estop(False)
    y = run(eng, [0.8] * 20, start=350)  # release armed, but non-zero commands stay ignored
    assert np.all(y == 0.0)
    y = run(eng, [0.0] + [0.8] * 400, start=370)
    assert not eng.status().latched
    assert y[-1, 0] > 0.0


def test_estop_release_needs_the_release_first_and_restarts_from_zero():
    """Mutation review: a zero command while the e-stop is still engaged must not release it
    (only a release, then a zero, does); and the release ramps up from zero within the limits,
    never resuming the speed it had (the e-stop flushes every axis's history)."""
    eng = make(cable_length_m=2.0, max_acceleration=[0.5] * 6)
    run(eng, [0.8] * 1000)
    eng.set_estop(True)
    y = run(eng, [0.0] * 5 + [0.8] * 50, start=1000)  # a zero before the release
    assert np.all(y == 0.0)
    assert eng.status().latched
    eng.set_estop(False)
    y = run(eng, [0.0] + [0.8] * 300, start=1055)[:, 0]
    assert not eng.status().latched
    assert np.abs(np.diff(np.r_[0.0, y])).max() <= 1.1 * 0.5 / 100 + 1e-12
    assert y[-1] > 0.0


def test_the_timeout_acts_at_command_timeout_s():
    """Mutation review: the lost-operator stop must start when the last command is
    command_timeout_s old, not later."""
    eng = make(cable_length_m=2.0, command_timeout_s=0.3, max_acceleration=[0.5] * 6)
    run(eng, [0.8] * 1000)
    last = 999 * 10_000_000
    eng.tick(last + 300_000_000)
    assert not eng.status().timed_out
    eng.tick(last + 310_000_000)
    assert eng.status().timed_out


def test_commands_with_one_stamp_are_taken_in_arrival_order():
    """Mutation review: two commands stamped alike (two per /clock step in sim time) are both
    accepted and the later acts; only an earlier stamp is refused."""
    eng = make(cable_length_m=2.0, axes=['linear.y'])
    assert eng.set_command(0, [0.3, 0, 0, 0, 0, 0])
    assert eng.set_command(0, [0.6, 0, 0, 0, 0, 0])
    assert eng.tick(0)[0] == pytest.approx(0.6)  # linear.x passes through
    assert eng.status().refused_stamps == 0


def test_a_length_that_jumps_down_is_slewed_too():
    """Mutation review: the slew of max_length_rate_mps holds both ways: 15 -> 3 m at 1 m/s is
    14 m after a second, not 3 m at once."""
    eng = make(cable_length_m=15.0, min_length_m=1.0, max_length_m=30.0,
               max_length_rate_mps=1.0, length_timeout_s=0.0)
    eng.set_length(0, 3.0)
    run(eng, [0.0] * 100)
    assert_allclose(eng.status().axes[0].length_m, 14.0, atol=0.011)


def test_non_finite_and_backward_commands_are_refused_and_counted():
    """NaN/Inf commands are refused as a whole and counted; backwards stamps are refused."""
    eng = make(cable_length_m=2.0)
    assert eng.set_command(1000, [0.5, 0, 0, 0, 0, 0])
    assert not eng.set_command(2000, [float('nan'), 0, 0, 0, 0, 0])
    assert not eng.set_command(3000, [0, 0, 0, 0, 0, float('inf')])
    assert not eng.set_command(500, [0.1, 0, 0, 0, 0, 0])
    assert not eng.set_command(4000, [0.1, 0.2])
    s = eng.status()
    assert (s.refused_commands, s.refused_stamps) == (3, 1)
    y = eng.tick(5000)
    assert np.all(np.isfinite(y))


def test_length_guard_refuses_slews_and_falls_back_when_stale():
    """Bad lengths refused and counted; jumps slewed at max_length_rate; stale -> robust design."""
    eng = make(cable_length_m=5.0, min_length_m=1.0, max_length_m=30.0, max_length_rate_mps=1.0,
               length_timeout_s=1.0)
    for bad in (float('nan'), float('inf'), -2.0, 0.0, 0.5, 31.0):
        assert not eng.set_length(0, bad)
    assert eng.status().refused_lengths == 6
    eng.set_length(0, 15.0)
    run(eng, [0.0] * 100)  # 1 s at 1 m/s: the design length moves 5 -> 6 m only
    assert_allclose(eng.status().axes[0].length_m, 6.0, atol=0.011)
    run(eng, [0.0] * 100, start=100)
    s = eng.status().axes[0]
    assert s.fallback
    assert s.length_age_s > 1.0
    assert_allclose(s.frequency_hz, math.sqrt(9.81 / 30.0) / (2 * math.pi))


def test_passthrough_axis_is_limited_but_not_delayed():
    """Axes not listed in 'axes' (the hoist) pass through with limits only."""
    eng = make(cable_length_m=5.0)
    y = run(eng, [[0, 0, 0.4, 0, 0, 0]] * 10)
    assert_allclose(y[:, 2], 0.4)
    assert eng.status().axes[2].mode == 'pass-through'


def test_bypass_switch_is_bumpless():
    """shaping -> bypass -> shaping mid-motion: no step beyond the acceleration limit."""
    eng = make(cable_length_m=5.0, max_acceleration=[0.5] * 6)
    y1 = run(eng, [0.8] * 300)
    eng.reconfigure(SmootherConfig.from_mapping({**FAST, 'cable_length_m': 5.0, 'mode': 'bypass',
                                                 'max_acceleration': [0.5] * 6}))
    y2 = run(eng, [0.2] * 300, start=300)
    eng.reconfigure(SmootherConfig.from_mapping({**FAST, 'cable_length_m': 5.0,
                                                 'max_acceleration': [0.5] * 6}))
    y3 = run(eng, [0.9] * 300 + [0.0] * 1500, start=600)
    y = np.r_[y1[:, 0], y2[:, 0], y3[:, 0]]
    assert np.abs(np.diff(y)).max() <= 1.1 * 0.5 / 100 + 1e-12
    assert y[-1] == 0.0


def test_synchronized_axes_share_one_kernel():
    """synchronize_axes: a diagonal move stays on its line (x/y ratio constant at every tick)."""
    eng = make(axes=['linear.x', 'linear.y'], axis_shapers='linear.x=zv, linear.y=two-piece',
               cable_length_m=4.0)
    y = run(eng, [[0.6, 0.3, 0, 0, 0, 0]] * 500)
    moving = y[:, 0] > 1e-9
    assert_allclose(y[moving, 1] / y[moving, 0], 0.5, rtol=1e-12)


_DETERMINISM = """
import sys
import numpy as np
from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.smoother import CommandSmoother
rng = np.random.default_rng(7)
eng = CommandSmoother(SmootherConfig.from_mapping({'max_acceleration': [1000.0] * 6,
                                                   'max_velocity': [10.0] * 6}))
out = []
for k, (c, ell) in enumerate(zip(rng.uniform(-1, 1, (600, 6)), rng.uniform(2, 20, 600))):
    eng.set_command(k * 10_000_000, list(c))
    if k % 10 == 0:
        eng.set_length(k * 10_000_000, float(ell))
    out.append(eng.tick(k * 10_000_000))
sys.stdout.write(np.array(out).tobytes().hex())
"""


def test_same_inputs_give_bit_identical_outputs_in_fresh_processes():
    """Determinism: two fresh interpreters (different hash seeds, empty caches) agree bit for bit."""
    import os
    import subprocess
    import sys

    outs = [subprocess.run([sys.executable, '-c', _DETERMINISM], capture_output=True,
                           text=True, check=True, timeout=120,
                           env={**os.environ, 'PYTHONHASHSEED': str(seed)}).stdout
            for seed in (1, 2)]
    assert len(outs[0]) > 1000
    assert outs[0] == outs[1]


@pytest.mark.parametrize(('values', 'field'), [
    ({'axes': ['linear.q']}, 'axes'), ({'max_acceleration': [-1.0] * 6}, 'max_acceleration'),
    ({'damping_ratio': 1.0}, 'damping_ratio'), ({'shaper': 'zq'}, 'shaper'),
    ({'min_length_m': 10.0, 'max_length_m': 5.0}, 'min_length_m'), ({'bogus': 1}, 'bogus'),
    ({'max_velocity': [1.0] * 5}, 'max_velocity'),
    ({'axis_shapers': 'linear.z=zv'}, 'axis_shapers'),
    ({'rate_hz': 5.0, 'tuning': 'frequency', 'frequency_hz': 3.0}, 'rate_hz'),
    ({'max_acceleration': [1e-6] * 6}, 'max_acceleration 1e-06 on linear.x takes 1e.06 s to stop'),
    ({'max_velocity': [0.0, 6.1, 0, 0, 0, 0], 'max_acceleration': [0.1] * 6}, 'on linear.y'),
    # review finding: at 50 Hz every tick was a stall, and the crane never moved
    ({'rate_hz': 50.0, 'drive_timeout_s': 0.03}, r'drive_timeout_s \(0.03 s\) must be at least two')])
def test_config_errors_name_the_field(values, field):
    """A configuration error names the field before anything runs."""
    with pytest.raises(ConfigError, match=field):
        SmootherConfig.from_mapping(values)


# --- closed-loop evidence with an exact pendulum oracle ------------------------------------------

def full_speed_move(eng, v=1.0, n=1500):
    return run(eng, [v] * n + [0.0] * 4000)[:, 0]


@pytest.mark.parametrize('shaper', SHAPERS)
def test_residual_swing_at_design_length_under_one_percent(shaper):
    """Full-speed start and stop: residual swing < 1 % of unshaped at the design length.

    EI-type designs accept Vtol = 5 % at the design point by construction: they are held to it.
    """
    length = 6.0
    raw = full_speed_move(make(shaper='none', cable_length_m=length, max_acceleration=[0.8] * 6))
    shaped = full_speed_move(make(shaper=shaper, cable_length_m=length,
                                  max_acceleration=[0.8] * 6))
    ratio = residual_swing_fixed(shaped, 100.0, length) / residual_swing_fixed(raw, 100.0, length)
    assert ratio < (0.05 + 1e-3 if shaper in {'ei', 'mei', 'three-piece'} else 0.01)


@pytest.mark.parametrize('shaper', ['two-piece', 'three-piece'])
@pytest.mark.parametrize('error', [0.75, 1.25])
def test_residual_swing_with_length_25_percent_off_under_five_percent(shaper, error):
    """Two- and three-piece smoothers keep residual swing < 5 % with the length 25 % off."""
    design, actual = 6.0, 6.0 * error
    raw = full_speed_move(make(shaper='none', cable_length_m=design, max_acceleration=[5.0] * 6))
    shaped = full_speed_move(make(shaper=shaper, cable_length_m=design,
                                  max_acceleration=[5.0] * 6))
    ratio = residual_swing_fixed(shaped, 100.0, actual) / residual_swing_fixed(raw, 100.0, actual)
    assert ratio < 0.05


def test_hoisting_while_travelling_beats_a_frozen_kernel():
    """Hoisting 12 m -> 4 m during travel: the live two-piece leaves at most 0.8 x the swing of a
    kernel frozen at 12 m (issue bound), exact pendulum oracle, and keeps the distance."""
    rate, n = 50.0, 1400
    t = np.arange(n + 1200) / rate
    lengths = np.clip(12.0 - 0.5 * np.clip(t - 4.0, 0.0, None), 4.0, 12.0)
    cmds = [0.8] * n + [0.0] * 1200
    live = make(cable_length_m=12.0, rate_hz=rate, max_acceleration=[0.6] * 6,
                max_length_rate_mps=1.0)
    y_live = run(live, cmds, lengths=list(lengths))[:, 0]
    frozen = make(cable_length_m=12.0, rate_hz=rate, max_acceleration=[0.6] * 6)
    y_frozen = run(frozen, cmds)[:, 0]
    r_live = residual_swing_hoisting(y_live, lengths, rate)
    r_frozen = residual_swing_hoisting(y_frozen, lengths, rate)
    assert r_live <= 0.8 * r_frozen
    assert abs(y_live.sum() - sum(cmds)) / rate < 0.01


def test_axis_tuning_overrides_per_axis():
    """axis_tuning: a flexible joint on its own fixed mode beside a pendulum-tuned trolley."""
    eng = make(axes=['linear.x', 'angular.z'], cable_length_m=4.0,
               axis_tuning='angular.z=frequency:2.5', axis_shapers='angular.z=zvd',
               synchronize_axes=False, length_timeout_s=0.5)
    run(eng, [[0.2, 0, 0, 0, 0, 0.2]] * 10)
    axes = {a.axis: a for a in eng.status().axes}
    assert axes['angular.z'].frequency_hz == 2.5
    assert axes['angular.z'].shaper == 'zvd'
    assert_allclose(axes['linear.x'].frequency_hz, math.sqrt(9.81 / 4.0) / (2 * math.pi))
    eng.set_length(0, 4.0)
    run(eng, [[0.2, 0, 0, 0, 0, 0.2]] * 100, start=10)  # the length stream goes stale
    axes = {a.axis: a for a in eng.status().axes}
    assert axes['linear.x'].fallback
    assert not axes['angular.z'].fallback  # a fixed-frequency axis ignores cable lengths
    assert axes['angular.z'].frequency_hz == 2.5


def test_a_live_placement_that_stretches_the_kernel_is_refused():
    """Live review: three-piece at damping 0.3 on a measured length was placed with its upper zero
    (P = 96) on the mode: a 1380 s kernel at 25 m that held every tick 14 ms, so the node fell
    behind and stalled.  A placement more than twice as long is refused with the way out; the
    same damping on a fixed frequency (no placement) and a moderate one are accepted."""
    with pytest.raises(ConfigError, match=r'times as long.*two-piece'):
        SmootherConfig.from_mapping({'shaper': 'three-piece', 'damping_ratio': 0.3})
    fixed = SmootherConfig.from_mapping({'shaper': 'three-piece', 'damping_ratio': 0.3,
                                         'tuning': 'frequency', 'frequency_hz': 0.2})
    assert fixed.design('three-piece', fixed.tunings[0], 5.0).duration_s < 1.5 / 0.2
    ok = SmootherConfig.from_mapping({'shaper': 'three-piece', 'damping_ratio': 0.1})
    period = 2 * math.pi * math.sqrt(25.0 / 9.80665)
    assert ok.design('three-piece', ok.tunings[0], 25.0).duration_s < 3.2 * period


@pytest.mark.parametrize(('spec', 'word'), [('linear.x=frequency:abc', 'frequency'),
                                            ('linear.q=pendulum', 'AXIS'),
                                            ('linear.x=bogus', 'axis_tuning')])
def test_axis_tuning_errors(spec, word):
    """Malformed axis_tuning entries are configuration errors naming the problem."""
    with pytest.raises(ConfigError, match=word):
        SmootherConfig.from_mapping({'axis_tuning': spec})


def test_shortening_kernel_during_a_reversal_keeps_the_accounting():
    """A stale-length fallback kernel (31 s), then a fresh length (4 s) and a reversal: the shaped
    value overshoots the speed limit, the published command is clamped, and the output still
    ends exactly on the held input -- never stuck moving after release (review finding)."""
    eng = make(cable_length_m=1.0, max_acceleration=[5.0] * 6, max_velocity=[1.0] * 6,
               axes=['linear.x'])
    parts = [run(eng, [0.0] * 10, lengths=[1.0] * 10),
             run(eng, [0.0] * 300, start=10),  # the length goes stale: the 60 m fallback
             run(eng, [-1.0] * 100, start=310),
             run(eng, [1.0] * 6400, lengths=[1.0] * 6400, start=410)]  # fresh: 4 s kernel
    end = run(eng, [0.0] * 6000, lengths=[1.0] * 6000, start=6810)
    out = np.concatenate([*parts, end])[:, 0]
    assert eng.status().output_clamped > 0  # the overshoot really happened
    assert np.abs(out).max() <= 1.0
    assert np.abs(np.diff(out)).max() <= 1.1 * 5.0 / 100 + 1e-12
    assert parts[-1][-1, 0] == 1.0
    assert out[-1] == 0.0
    assert eng.idle


def test_lowering_the_speed_limit_mid_motion_slews_down():
    """max_velocity lowered at run time: the output slews to the new limit, no step, and ends
    exactly at zero after release (review finding)."""
    eng = make(cable_length_m=1.0, max_acceleration=[0.5] * 6, max_velocity=[1.0] * 6)
    a = run(eng, [0.95] * 800)
    eng.reconfigure(SmootherConfig.from_mapping({**FAST, 'cable_length_m': 1.0,
                                                 'max_acceleration': [0.5] * 6,
                                                 'max_velocity': [0.5] * 6}))
    b = run(eng, [0.95] * 800, start=800)
    c = run(eng, [0.0] * 1200, start=1600)
    out = np.concatenate([a, b, c])[:, 0]
    assert np.abs(np.diff(out)).max() <= 1.1 * 0.5 / 100 + 1e-12
    assert out[1599] == 0.5
    assert out[-1] == 0.0


def test_synchronize_only_axes_tuned_alike():
    """synchronize_axes shares the longest kernel within a tuning group only: a fixed-frequency
    joint keeps its own short kernel beside pendulum-tuned axes (review finding)."""
    eng = make(axes=['linear.x', 'linear.y', 'angular.z'], cable_length_m=4.0,
               axis_tuning='angular.z=frequency:2.0', axis_shapers='angular.z=zv,linear.y=zvd',
               length_timeout_s=0.5)
    eng.set_length(0, 4.0)
    run(eng, [[0.1, 0.1, 0, 0, 0, 0.1]] * 200)  # the length goes stale meanwhile
    axes = {a.axis: a for a in eng.status().axes}
    assert axes['linear.x'].shaper == axes['linear.y'].shaper == 'two-piece'  # the fallback
    assert axes['linear.x'].fallback
    assert axes['linear.x'].length_m == 60.0  # the length the fallback designs at
    assert axes['angular.z'].shaper == 'zv'
    assert axes['angular.z'].duration_s == pytest.approx(0.25)


def test_rigging_length_is_range_checked():
    """The double pendulum's rigging length is guarded like the hook cable (review finding)."""
    eng = make(tuning='double_pendulum', second_length_m=1.0)
    for bad in (1e-6, 1e5, float('nan'), -1.0):
        assert not eng.set_length(0, bad, index=1)
    assert eng.set_length(0, 2.0, index=1)
    assert eng.status().refused_lengths == 4


def test_narrowing_the_range_forgets_an_out_of_range_measurement():
    """reconfigure with a narrower length range drops a measurement now outside it."""
    eng = make(cable_length_m=5.0, max_length_m=30.0, max_length_rate_mps=100.0,
               length_timeout_s=0.0)
    eng.set_length(0, 25.0)
    run(eng, [0.0] * 30)  # slewed at 1 m per tick
    assert eng.status().axes[0].length_m == 25.0
    eng.reconfigure(SmootherConfig.from_mapping({**FAST, 'cable_length_m': 5.0,
                                                 'max_length_m': 20.0, 'length_timeout_s': 0.0}))
    run(eng, [0.0] * 5, start=30)
    assert eng.status().axes[0].length_m == 5.0


@pytest.mark.parametrize('shaper', ['two-piece', 'three-piece', 'zvd', 'four-piece'])
def test_rests_and_steady_holds_between_moves_keep_lfilter_equality(shaper):
    """Moves separated by rests and by steady holds long enough for the engine to go idle (and
    skip ticks) still equal lfilter exactly: no closing event is left behind (regression)."""
    eng = make(shaper=shaper, cable_length_m=2.0, synchronize_axes=False)
    taps = fir_taps(eng.config.design(shaper, eng.config.tunings[0], 2.0), 100.0)
    n = taps.size + 20
    u = np.concatenate([np.full(n, 0.7), np.zeros(n), np.full(n, -0.4), np.full(n, 0.3),
                        np.zeros(n)])
    y = run(eng, u)[:, 0]
    assert_allclose(y, lfilter(taps, 1.0, u), atol=1e-12)
    assert y[-1] == 0.0
