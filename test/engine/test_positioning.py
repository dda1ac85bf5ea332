"""Positioning: exact stop prediction, distance kept across retunes, target moves, soft limits.

The oracles are the engine's own future made real: a deep copy of the engine released at that
instant and run to rest, and the integral of the limited input.
"""

import copy
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.moves import exact_sum, trapezoid, trapezoid_duration_s
from vib_smoother_ros.engine.smoother import CORRECTION_DONE, CommandSmoother
from vib_smoother_ros.shaping.designs import SHAPERS

P = 10_000_000
DT = 0.01
SHAPED = [s.name for s in SHAPERS if s.name != 'none']


def engine(**kw):
    base = {'axes': ('linear.x',), 'cable_length_m': 3.0, 'length_timeout_s': 0.0,
            'max_acceleration': (0.5,) * 6, 'max_velocity': (1.0,) * 6,
            'command_timeout_s': 60.0, 'min_length_m': 1.0, 'max_length_m': 20.0}
    return CommandSmoother(SmootherConfig.from_mapping({**base, **kw}))


def released_travel(eng, start_tick):
    """The distance a copy of ``eng`` travels from its next tick on if released (oracle)."""
    twin = copy.deepcopy(eng)
    travelled, k = 0.0, start_tick
    while True:
        twin.set_command(k * P, [0.0] * 6)
        travelled += twin.tick(k * P)[0] * DT
        k += 1
        if twin.idle:
            return travelled


@settings(max_examples=40)
@given(st.sampled_from(SHAPED), st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=8),
       st.integers(1, 60))
def test_stop_distance_is_exact(shaper, levels, hold):
    """At any instant, stop_distance is the travel still to come if the command went to zero:
    equal (1e-9) to a copy of the engine released there and run to rest."""
    eng = engine(shaper=shaper, conserve_distance=False)
    k = 0
    for v in levels:
        for _ in range(hold):
            eng.set_command(k * P, [v, 0, 0, 0, 0, 0])
            eng.tick(k * P)
            k += 1
        predicted = eng.stop_distances()[0] - eng.output[0] * DT
        assert predicted == pytest.approx(released_travel(eng, k), abs=1e-9)


@settings(max_examples=30)
@given(st.sampled_from(['zv', 'zvd', 'ei', 'two-piece', 'three-piece', 'four-piece']),
       st.lists(st.floats(1.5, 18.0), min_size=1, max_size=6), st.floats(0.2, 0.9))
def test_distance_is_kept_across_live_retunes(shaper, schedule, v):
    """Whatever lengths arrive during a move, the output integrates to the limited input's
    integral (0.5 % of the move or 1 cm, and in fact 0.1 mm), never steps, stays in the limits."""
    eng = engine(shaper=shaper, max_length_rate_mps=1.0)
    n_move, n = 1200, 6000
    lengths = {(j + 1) * n_move // (len(schedule) + 1): ell for j, ell in enumerate(schedule)}
    out, u = [], []
    for k in range(n):
        if k in lengths:
            eng.set_length(k * P, lengths[k])
        eng.set_command(k * P, [v if k < n_move else 0.0, 0, 0, 0, 0, 0])
        out.append(eng.tick(k * P)[0])
        u.append(eng._axes[0].u)
        if k > max(lengths) and k > n_move and eng.idle:
            break  # at rest for good: the zeros to come add nothing
    out = np.array(out)
    assert eng.idle
    moved = np.sum(u) * DT
    assert abs(out.sum() * DT - moved) <= max(0.005 * moved, 0.01)
    assert abs(out.sum() * DT - moved) < 1e-3
    assert np.abs(np.diff(out)).max() <= 1.1 * 0.5 * DT + 1e-12
    assert np.abs(out).max() <= 1.0 + 1e-12


def test_without_the_correction_the_retune_moves_the_stop_point():
    """Negative control: conserve_distance false, hoisting 9 m -> 4 m mid-move loses travel."""
    result = {}
    for conserve in (True, False):
        eng = engine(shaper='two-piece', cable_length_m=9.0, conserve_distance=conserve,
                     max_length_rate_mps=1.0)
        total = 0.0
        for k in range(5000):
            if 300 <= k < 800:
                eng.set_length(k * P, 9.0 - (k - 300) * DT)
            eng.set_command(k * P, [0.8 if k < 1000 else 0.0, 0, 0, 0, 0, 0])
            total += eng.tick(k * P)[0] * DT
        result[conserve] = total
    assert result[True] == pytest.approx(8.0, abs=1e-3)
    assert result[False] < 7.5


@pytest.mark.parametrize('shaper', ['zv', 'two-piece', 'three-piece'])
@pytest.mark.parametrize('distance', [0.05, 2.5, -7.0])
def test_move_by_ends_exactly_within_limits_and_time(shaper, distance):
    """move_by: the output integrates to D within 1 mm (1e-9 here), within the limits, no longer
    than the time-optimal trapezoid plus the kernel (a tick each for discretisation)."""
    eng = engine(shaper=shaper, max_velocity=(0.8,) * 6, max_acceleration=(0.4,) * 6)
    assert eng.move_by(0, distance) == ''
    out = []
    k = 0
    while k < 3 or not eng.idle:
        out.append(eng.tick(k * P)[0])
        k += 1
    out = np.array(out)
    assert out.sum() * DT == pytest.approx(distance, abs=1e-9)
    assert np.abs(out).max() <= 0.8 + 1e-12
    assert np.abs(np.diff(out)).max() <= 0.4 * DT * (1 + 1e-9) + 1e-15
    kernel = eng.config.design(shaper, eng.config.tunings[0], 3.0)
    moving = np.flatnonzero(np.abs(out) > 1e-12)
    limit = trapezoid_duration_s(distance, 0.8, 0.4) + kernel.duration_s + 2 * len(
        kernel.factors) * DT + 2 * DT
    assert (moving[-1] + 1) * DT <= limit


def test_operator_command_preempts_a_move_with_a_shaped_transition():
    """A non-zero operator command cancels the move; the transition is slewed, not stepped."""
    eng = engine(shaper='two-piece')
    eng.move_by(0, 10.0)
    out = []
    for k in range(3000):
        if k >= 500:
            eng.set_command(k * P, [-0.3, 0, 0, 0, 0, 0])
        out.append(eng.tick(k * P)[0])
    out = np.array(out)
    assert np.abs(np.diff(out)).max() <= 1.1 * 0.5 * DT + 1e-12
    assert out[-1] == pytest.approx(-0.3)
    assert eng.status().axes[0].distance_to_go == 0.0


def run_with_feedback(eng, ticks, *, drive_gain=1.0, operator=0.0, start=0):
    """A drive that travels ``drive_gain`` x the command, reported as position feedback."""
    x = 0.0 if not hasattr(eng, '_x') else eng._x
    out = []
    for k in range(start, start + ticks):
        eng.set_position(k * P, 0, x)
        if operator is not None:
            eng.set_command(k * P, [operator, 0, 0, 0, 0, 0])
        y = eng.tick(k * P)[0]
        x += drive_gain * y * DT
        out.append(x)
    eng._x = x
    return np.array(out)


def test_move_to_corrects_the_final_error_in_closed_loop():
    """move_to with position feedback: a drive that travels 2 % short still ends within the move
    tolerance of the target, through closed-loop corrections."""
    eng = engine(shaper='two-piece', move_tolerance=0.005)
    run_with_feedback(eng, 10, drive_gain=0.98)
    assert eng.move_to(0, 6.0) == ''
    pos = run_with_feedback(eng, 12000, drive_gain=0.98, start=10)
    assert abs(pos[-1] - 6.0) <= 0.005 + 1e-9


def test_soft_limit_holds_a_full_speed_approach():
    """Soft limit at 10 m: a full-speed approach is stopped, shaped, before it, and a command
    toward the limit is held; away from it is allowed."""
    eng = engine(shaper='two-piece', soft_limits='linear.x=-1.0:10.0', soft_limit_margin=0.05)
    pos = run_with_feedback(eng, 6000, operator=1.0)
    assert pos.max() <= 10.0 - 0.05 + 1e-6
    assert pos[-1] > 8.0  # it got close, not stopped early
    assert eng.status().axes[0].holding
    back = run_with_feedback(eng, 500, operator=-0.5, start=6000)
    assert back[-1] < pos[-1]  # away from the limit: allowed


@pytest.mark.parametrize('sign', [1.0, -1.0], ids=['upper limit', 'lower limit'])
@pytest.mark.parametrize('debt', ['speed limit lowered', 'hoisted up'])
def test_a_debt_paid_after_the_release_stays_inside_the_soft_limit(debt, sign):
    """Review finding: a debt run up during travel (the speed limit lowered, a hoist from 12 m to
    5 m: the kernel's delay shortens) cannot be paid while the operator holds the speed limit,
    so the correction pays it later -- also where the soft limit held the command: the axis
    ended 0.56 m past a limit at 30 m after the release.  The part that would cross the limit
    (less the margin) is forgiven."""
    eng = engine(shaper='two-piece', cable_length_m=12.0 if debt == 'hoisted up' else 5.0,
                 soft_limits='linear.x=-30.0:30.0', soft_limit_margin=0.05,
                 max_length_rate_mps=50.0)
    run_with_feedback(eng, 400, operator=sign)
    if debt == 'hoisted up':
        eng.set_length(400 * P, 5.0)
    else:
        eng.reconfigure(eng.config.replace(max_velocity=(0.6,) + (1.0,) * 5))
    held = run_with_feedback(eng, 1500, operator=sign, start=400)
    assert abs(eng.status().axes[0].distance_shift) > 0.1  # a debt, the speed limit held
    held = np.concatenate([held, run_with_feedback(eng, 4100, operator=sign, start=1900)])
    assert eng.status().axes[0].holding
    rest = run_with_feedback(eng, 6000, operator=0.0, start=6000)
    assert eng.idle
    assert max(abs(held).max(), abs(rest).max()) <= 30.0 - 0.05 + 1e-9
    assert abs(rest[-1]) == pytest.approx(29.95, abs=2 * CORRECTION_DONE)  # paid up to it


@pytest.mark.parametrize(('config', 'change'), [
    ({'shaper': 'mzv', 'cable_length_m': 1.7, 'max_length_rate_mps': 50.0,
      'soft_limits': 'linear.x=-1.0:2.0'}, {'length': 9.042}),
    ({'shaper': 'zv', 'cable_length_m': 3.87, 'soft_limits': 'linear.x=-5.8:5.4'},
     {'shaper': 'two-piece'}),
    ({'shaper': 'mzv', 'cable_length_m': 7.25, 'mode': 'bypass',
      'soft_limits': 'linear.x=-4.5:3.092'}, {'mode': 'shaping'}),
], ids=['cable lengthened', 'longer shaper', 'bypass to shaping'])
def test_a_stop_lengthened_near_the_soft_limit_comes_back_inside(config, change):
    """Review finding (a seeded search): a change that lengthens the stop at speed near the
    limit (a longer cable, a longer shaper, shaping turned on) put the predicted stop past it.
    The hold stopped the correction that would have paid the debt back (and bypass to shaping
    forgave it), so the axis rested 0.75-1.1 m past the limit while the lever pushed on.  The
    stop cannot fit any more, but the debt is paid back and the axis ends inside."""
    eng = engine(**{'max_velocity': (2.0,) * 6, **config})
    hi = eng.config.travel_limits[0][1] - eng.config.soft_limit_margin
    at = {'length': 269, 'shaper': 579, 'mode': 400}[next(iter(change))]
    speed = {'length': 1.68, 'shaper': 2.0, 'mode': 1.668}[next(iter(change))]
    run_with_feedback(eng, at, operator=speed)
    if 'length' in change:
        eng.set_length(at * P, change['length'])
    else:
        eng.reconfigure(eng.config.replace(**change))
    x = run_with_feedback(eng, 6000 - at, operator=speed, start=at)
    assert eng.status().axes[0].holding
    assert x[-1] <= hi + 2 * CORRECTION_DONE  # was 0.75, 1.1 and 1.03 m past
    assert np.ptp(x[-200:]) < 1e-9  # at rest there


def test_a_stop_of_a_lost_operator_ends_as_it_began():
    """Review finding (a seeded search): shaping switched on while a lost operator's stop ran
    in bypass let the kernel take over at 1.2 m/s, adding its delay x the speed to the stop,
    and a stop on the engine's own account pays no debt back: the axis rested 2.34 m past a
    soft limit.  Such a stop ends as it began; the kernel takes over at rest."""
    eng = engine(shaper='ei', cable_length_m=11.98, mode='bypass', command_timeout_s=0.5,
                 max_velocity=(2.0,) * 6, soft_limits='linear.x=-2.742:5.438')
    x, peak = 0.0, 0.0
    for k in range(4000):
        if k == 520:  # the operator fell silent at tick 391
            eng.reconfigure(eng.config.replace(mode='shaping'))
        eng.set_position(k * P, 0, x)
        if k < 391:
            eng.set_command(k * P, [1.614, 0, 0, 0, 0, 0])
        x += eng.tick(k * P)[0] * DT
        peak = max(peak, x)
    assert peak <= 5.438 - 0.05 + 1e-9  # was 2.34 m past
    assert eng.idle
    assert eng.status().axes[0].shaper == 'ei'  # shaping, once at rest


def test_a_hold_lasts_while_the_command_points_at_the_limit():
    """Review finding (a seeded search, shrunk): a debt paid back during a hold moved the stop
    away from the limit, the hold let go, the held lever brought the stop back, and the hold
    rose again: 555 times in a minute, a WARN flickering at 25 Hz.  A hold lasts while the
    command points at the limit."""
    eng = engine(shaper='two-piece', cable_length_m=5.76, max_length_rate_mps=50.0,
                 soft_limits='linear.x=-4.411:4.421', max_velocity=(2.0,) * 6,
                 max_acceleration=(0.3,) * 6)
    x, lever, rises, was, lowest = 0.0, 0.0, 0, False, 0.0
    for k in range(6725):
        if k == 6:
            eng.reconfigure(eng.config.replace(max_length_rate_mps=0.2))
        if k in (365, 1036):
            eng.set_length(k * P, {365: 2.219, 1036: 6.308}[k])
        if k == 1383:
            lever = -1.593
        eng.set_position(k * P, 0, x)
        eng.set_command(k * P, [lever, 0, 0, 0, 0, 0])
        x += eng.tick(k * P)[0] * DT
        lowest = min(lowest, x)
        holding = eng.status().axes[0].holding
        rises += holding and not was
        was = holding
    assert rises == 1
    assert lowest >= -4.411 + 0.05
    eng._x = x  # (run_with_feedback's drive goes on from here)
    run_with_feedback(eng, 10, operator=0.0, start=6725)
    assert not eng.status().axes[0].holding  # released with the lever


def test_a_move_sent_after_a_hold_is_judged_on_its_own():
    """Review finding: the latched hold caught the first sample of a move sent the tick after
    the lever was released, toward the same limit and inside it, and cancelled the accepted move
    without a word.  A move is judged on its own."""
    eng = engine(shaper='two-piece', soft_limits='linear.x=-10.0:1.0')  # held short of it
    run_with_feedback(eng, 3000, operator=1.0)
    assert eng.status().axes[0].holding
    x = eng._x
    room = 1.0 - eng.config.soft_limit_margin - x
    assert room > 1e-3
    eng.set_command(3000 * P, [0.0] * 6)  # released, and a move toward the limit the same tick
    assert eng.move_by(0, room / 2) == ''
    run_with_feedback(eng, 4000, operator=None, start=3000)
    assert eng._x == pytest.approx(x + room / 2, abs=1e-9)
    assert eng.status().refused_moves == 0


@pytest.mark.parametrize(('config', 'limit'), [
    ({'shaper': 'two-piece'}, 1.0),
    ({'mode': 'bypass', 'max_velocity': (2.0,) * 6, 'max_acceleration': (1.0,) * 6}, 1.98)],
    ids=['two-piece', 'bypass'])
def test_an_accelerating_approach_stops_inside_the_margin(config, limit):
    """Review finding: the hold looked one tick ahead at the speed alone, but an accelerating
    input also lengthens its ramp, so an approach from rest close to the limit ended 2 mm past
    the margin."""
    eng = engine(**config, soft_limits=f'linear.x=-10.0:{limit}')
    x = run_with_feedback(eng, 3000, operator=config.get('max_velocity', (1.0,))[0])
    assert eng.status().axes[0].holding
    assert x.max() <= limit - eng.config.soft_limit_margin + 1e-9  # was 2.2 mm and 2.1 mm past


@pytest.mark.parametrize(('call', 'value', 'feedback', 'why'), [
    ('move_by', math.nan, True, 'not finite'),
    ('move_by', 20.0, False, 'larger than its configured travel'),
    ('move_by', 10.5, True, 'beyond its soft limits'),
    ('move_to', 12.0, True, 'beyond its soft limits'), ('move_to', math.inf, True, 'not finite'),
    ('move_to', 5.0, False, 'needs position feedback')])
def test_infeasible_moves_are_refused_with_a_reason(call, value, feedback, why):
    """NaN targets, targets beyond a soft limit, moves larger than the travel: refused, counted,
    with the reason in the status; never truncated."""
    eng = engine(shaper='two-piece', soft_limits='linear.x=0.0:10.0')
    if feedback:
        run_with_feedback(eng, 10)
    reason = getattr(eng, call)(0, value)
    assert why in reason
    st_ = eng.status()
    assert st_.refused_moves == 1
    assert why in st_.last_refusal
    assert st_.axes[0].distance_to_go == 0.0


def test_a_move_longer_than_the_longest_planned_is_refused_at_once():
    """A wild move_by (1e9 m) is refused with its duration, never planned tick by tick (the
    planning loop would hold the tick for hours)."""
    eng = engine(shaper='zv')
    reason = eng.move_by(0, 1e9)
    assert 'longer than the longest move planned' in reason
    assert eng.status().refused_moves == 1
    assert eng.tick(0)[0] == 0.0


@settings(max_examples=200, deadline=None)
@given(runs=st.lists(st.tuples(st.floats(-1e290, 1e290, allow_subnormal=True),
                               st.integers(1, 400)), max_size=30))
def test_exact_sum_is_fsum_bit_for_bit(runs):
    """The move planner's run-length sum against math.fsum, the correctly rounded sum: runs of
    equal values (a cruise) and values that never repeat (the fsum branch)."""
    values = np.array([v for v, n in runs for _ in range(n)], dtype=np.float64)
    assert exact_sum(values) == math.fsum(values.tolist())
    singles = np.array([v for v, _ in runs], dtype=np.float64)
    assert exact_sum(singles) == math.fsum(singles.tolist())


@settings(max_examples=80, deadline=None)
@given(distance=st.floats(1e-6, 50.0), sign=st.sampled_from([1.0, -1.0]),
       vmax=st.floats(0.1, 3.0), amax=st.floats(0.05, 5.0),
       dt=st.sampled_from([0.002, 0.01, 0.02, 1 / 30]))
def test_the_move_profile_is_the_shortest_within_the_limits(distance, sign, vmax, amax, dt):
    """By definition (docs/theory.md 4.5): N is the fewest ticks whose envelope
    min(vmax, k a dt, (N + 1 - k) a dt) holds the distance, the samples stay under it, and they
    add up to the distance."""
    d = sign * distance
    samples = trapezoid(d, vmax, amax, dt)
    n, a = len(samples), amax * dt

    def envelope_area(m):
        return math.fsum(min(vmax, k * a, (m + 1 - k) * a) for k in range(1, m + 1))

    assert envelope_area(n) >= distance / dt
    assert n == 1 or envelope_area(n - 1) < distance / dt
    p = np.array(samples)
    env = np.minimum(vmax, np.minimum(np.arange(1, n + 1) * a, np.arange(n, 0, -1) * a))
    assert np.all(np.sign(p) == sign)
    assert np.all(np.abs(p) <= env * (1 + 1e-9) + 1e-12)
    assert math.fsum(samples) * dt == pytest.approx(d, rel=1e-12, abs=1e-15)


def test_a_move_is_refused_while_halted():
    """Mutation review: a move_by during a lifecycle deactivate (halt) would drive the crane; it
    is refused with the reason, counted, and the output stays at zero."""
    eng = engine()
    eng.set_halt(True)
    why = eng.move_by(0, 1.0)
    assert 'halted' in why
    assert eng.status().refused_moves == 1
    out = [eng.tick(k * P)[0] for k in range(300)]
    assert not any(out)


def test_an_operator_timeout_cancels_a_move_with_a_shaped_stop():
    """Mutation survivor: a move_by went on to its end after the operator's command stream was
    lost.  The timeout cancels it: the output stops shaped (never stepped) well short of the
    10 m, and nothing is left to go."""
    eng = engine(shaper='two-piece', command_timeout_s=0.5)
    assert eng.move_by(0, 10.0) == ''
    out = []
    for k in range(4000):
        if k < 100:  # the operator's zeros, then silence
            eng.set_command(k * P, [0.0] * 6)
        out.append(eng.tick(k * P)[0])
    out = np.array(out)
    assert eng.idle
    assert 0.0 < out.sum() * DT < 5.0
    assert np.abs(np.diff(out)).max() <= 0.5 * DT * (1 + 1e-9) + 1e-15
    assert eng.status().axes[0].distance_to_go == 0.0


@pytest.mark.parametrize('lost', ['timeout', 'halt'])
def test_after_a_timeout_or_a_halt_the_operators_zeros_move_nothing(lost):
    """Mutation review: the debt a retune leaves (here a hoist from 3 m to 12 m during travel)
    was forgiven only on the tick of the timeout; the correction still in flight and the stop
    added more, which the engine paid back when the operator came back with zeros, moving the
    crane 1.8 m on a zero command.  After a halt (lifecycle deactivate, then activate) it moved
    0.59 m.  While timed out or halted, every debt is forgiven."""
    eng = engine(shaper='two-piece', command_timeout_s=0.5, max_length_rate_mps=50.0)
    out = []
    for k in range(6000):
        if k == 150:
            eng.set_length(k * P, 12.0)
        if lost == 'halt' and k in (300, 3000):
            eng.set_halt(k == 300)
        if k < 300:
            eng.set_command(k * P, [0.8, 0, 0, 0, 0, 0])
        elif k >= 3000 or lost == 'halt':  # the operator's zeros (after the timeout: returning)
            eng.set_command(k * P, [0.0] * 6)
        out.append(eng.tick(k * P)[0])
        if k == 299:
            assert abs(eng.status().axes[0].distance_shift) > 1.0  # a debt was there to forgive
    assert not any(out[3000:])
    assert eng.idle


def test_a_move_without_an_operator_stream_keeps_its_distance_across_a_hoist():
    """Review finding: a move_by with no cmd_vel at all (the engine timed out throughout, as a
    move sent alone is) paid nothing back for a 5 m hoist during it and ended 2.2 m long; the
    debt, reported, was then paid when an operator came, a move on a zero command.  A target
    move is a command of its own: its correction runs to its end, at its displacement."""
    eng = engine(shaper='two-piece', command_timeout_s=0.5, max_length_rate_mps=1.0)
    eng.tick(0)
    assert eng.move_by(0, 10.0) == ''
    out = []
    for k in range(1, 12000):
        if 400 <= k < 900:
            eng.set_length(k * P, 3.0 + (k - 400) * 0.01)
        out.append(eng.tick(k * P)[0])
    assert eng.status().timed_out
    assert eng.idle
    assert sum(out) * DT == pytest.approx(10.0, abs=1e-3)
    assert np.abs(np.diff(out)).max() <= 1.1 * 0.5 * DT + 1e-12


@pytest.mark.parametrize('operator', [False, True])
def test_move_to_retries_after_a_hoist_without_the_distance_correction(operator):
    """Review finding: with conserve_distance off nothing pays a hoist's debt, and the axis was
    never "at rest" while a debt was reported, so move_to's closed-loop retry never ran (the
    move ended 2.2 m past its target, with or without an operator's zeros).  At rest is at rest:
    the retry brings it to the target."""
    eng = engine(shaper='two-piece', command_timeout_s=0.5, max_length_rate_mps=1.0,
                 conserve_distance=False)
    eng.set_position(0, 0, 0.0)
    eng.tick(0)
    assert eng.move_to(0, 10.0) == ''
    x = 0.0
    for k in range(1, 20000):
        if operator:
            eng.set_command(k * P, [0.0] * 6)
        if 400 <= k < 900:
            eng.set_length(k * P, 3.0 + (k - 400) * 0.01)
        x += eng.tick(k * P)[0] * DT
        eng.set_position(k * P, 0, x)
    assert x == pytest.approx(10.0, abs=eng.config.move_tolerance)
    assert eng.idle


@pytest.mark.parametrize(('off', 'on'), [
    ({'mode': 'bypass'}, {'mode': 'shaping'}),
    ({'axes': ()}, {'axes': ('linear.x',)}),
    ({'conserve_distance': False}, {'conserve_distance': True}),
], ids=['bypass', 'axis not shaped', 'conserve_distance off'])
def test_a_debt_run_up_while_the_correction_was_off_is_not_paid_when_it_comes_back(off, on):
    """Review finding: with the correction off (bypass, the axis not shaped, conserve_distance
    false) the debt of a change mid-move (the switch to bypass dropped 3 m of shaped output in
    flight; a hoist from 3 m to 12 m) stayed on the books, and turning the correction back on
    paid it at once: the idle crane moved 2.7-3 m on a zero command.  It is forgiven then."""
    eng = engine(shaper='two-piece', max_length_rate_mps=50.0)
    base = eng.config
    out = []
    for k in range(6000):
        if k == 150:
            eng.reconfigure(base.replace(**off))
            eng.set_length(k * P, 12.0)
        if k == 3000:
            assert eng.idle
            assert abs(eng.status().axes[0].distance_shift) > 1.0  # a debt to forgive
            eng.reconfigure(base.replace(**on))
        eng.set_command(k * P, [0.8 if k < 500 else 0.0, 0, 0, 0, 0, 0])
        out.append(eng.tick(k * P)[0])
    assert not any(out[3000:])
    assert eng.status().axes[0].distance_shift == 0.0


@pytest.mark.parametrize('shaper', ['two-piece', 'zv'])
@pytest.mark.parametrize('limit', [1.0, 0.6], ids=['limit kept', 'limit lowered'])
@pytest.mark.parametrize('off', [{'mode': 'bypass'}, {'shaper': 'none'}, {'axes': ()}],
                         ids=['bypass', 'shaper none', 'axis not shaped'])
def test_a_kernel_taking_over_a_moving_axis_does_not_slow_the_held_command(shaper, limit, off):
    """Review finding: switched from bypass to shaping while the operator held 1.0 m/s, the
    first shaped tick booked the kernel's delay x the speed (4.5 m at 5 m of cable) as a debt,
    since a move begun unshaped stops with the kernel's delay; the correction paid it by slowing
    the held axis to 0.31 m/s (two-piece; zv 0.70) for seconds.  That debt was run up with the
    correction off, and is forgiven: the output holds the command, or slews to a lowered limit
    and holds that."""
    eng = engine(**{'shaper': shaper, 'cable_length_m': 5.0, **off})
    on = eng.config.replace(mode='shaping', shaper=shaper, axes=('linear.x',),
                            max_velocity=(limit,) + (1.0,) * 5)
    out = []
    for k in range(2500):
        if k == 500:  # at full speed, held
            eng.reconfigure(on)
        eng.set_command(k * P, [1.0, 0, 0, 0, 0, 0])
        out.append(eng.tick(k * P)[0])
    assert out[499] == 1.0  # unshaped, at the held speed
    assert min(out[600:]) == pytest.approx(limit, abs=1e-12)  # past the slew to a lower limit
    assert eng.status().axes[0].correction == 0.0


def test_a_kernel_taking_over_a_target_move_keeps_its_distance():
    """Review finding: the debt a kernel books when it takes over a moving axis was forgiven
    for a target move too, which is kept to its end: a move_by of 6 m in bypass, switched to
    shaping at full speed, ended 4.5 m long."""
    eng = engine(shaper='two-piece', cable_length_m=5.0, mode='bypass')
    assert eng.move_by(0, 6.0) == ''
    x = 0.0
    for k in range(6000):
        if k == 500:
            eng.reconfigure(eng.config.replace(mode='shaping'))
        x += eng.tick(k * P)[0] * DT
    assert eng.idle
    assert x == pytest.approx(6.0, abs=1e-3)


@pytest.mark.parametrize('switch', [1000, 1100, 1200])
def test_a_kernel_taking_over_the_correction_lets_it_pay_on(switch):
    """Review finding: under ``shaper: none`` the correction stays on, and after the release it
    moves the axis to pay a debt; a kernel taking over then forgave the correction's own delay x
    speed, and the axis ended 0.57-1.03 m from where the operator's input integrates to.  Only
    the operator's share of the speed in flight is forgiven."""
    eng = engine(shaper='two-piece', cable_length_m=5.0)
    x = integral = 0.0
    for k in range(9000):
        if k == 500:  # a debt: the kernel's delay gone at speed
            eng.reconfigure(eng.config.replace(shaper='none'))
        if k == switch:  # released at 700: the correction is paying it
            assert eng.status().axes[0].correction != 0.0
            eng.reconfigure(eng.config.replace(shaper='zv'))
        eng.set_command(k * P, [0.8 if k < 700 else 0.0, 0, 0, 0, 0, 0])
        x += eng.tick(k * P)[0] * DT
        integral += 0.8 * DT if k < 700 else 0.0
    assert eng.idle
    assert x == pytest.approx(integral, abs=2 * CORRECTION_DONE)  # was 1.03, 0.98, 0.57 m off


def test_a_kernel_taking_over_forgives_only_the_debt_it_books():
    """Review finding: a kernel taking over a moving axis forgave the whole debt, also what was
    owed before it (``shaper: none`` keeps the correction on: a lowered speed limit's debt)."""
    eng = engine(shaper='none', cable_length_m=5.0)
    for k in range(600):
        if k == 400:
            eng.reconfigure(eng.config.replace(max_velocity=(0.5,) + (1.0,) * 5))
        eng.set_command(k * P, [1.0, 0, 0, 0, 0, 0])
        eng.tick(k * P)
    owed = eng.status().axes[0].distance_shift
    assert abs(owed) > 1e-3
    eng.reconfigure(eng.config.replace(shaper='zv'))
    eng.set_command(600 * P, [1.0, 0, 0, 0, 0, 0])
    eng.tick(600 * P)
    assert eng.status().axes[0].distance_shift == pytest.approx(owed, abs=1e-3 * abs(owed))


def test_an_axis_in_bypass_with_a_debt_rests_and_rereads_its_position():
    """Review finding: an axis in bypass with a debt on the books (bypass switched on mid-move)
    never counted as at rest, so its position offset was never read again at rest (nor would a
    move_to retry).  A crane pushed 5 m while at rest: the predicted stop follows it."""
    eng = engine(shaper='two-piece')
    eng.set_position(0, 0, 0.0)
    x = 0.0
    for k in range(3000):
        if k == 300:
            eng.reconfigure(eng.config.replace(mode='bypass'))
        eng.set_command(k * P, [0.8 if k < 500 else 0.0, 0, 0, 0, 0, 0])
        x += eng.tick(k * P)[0] * DT
        eng.set_position(k * P, 0, x + (5.0 if k >= 2500 else 0.0))
    assert eng.idle
    assert abs(eng.status().axes[0].distance_shift) > 1.0
    assert eng.stop_positions()[0] == pytest.approx(x + 5.0, abs=1e-9)


@pytest.mark.parametrize('lost', ['timeout', 'halt'])
def test_a_lost_operator_or_a_halt_stops_where_the_stop_distance_said(lost):
    """Review finding (a seeded search): a retune during travel (5 m -> 15 m of cable) leaves a
    debt, which the correction pays while the operator holds -0.8 m/s.  When the commands
    stopped, the debt was forgiven but the correction in force was not: frozen while the stop
    took the whole acceleration budget, then played out by the kernel, it paid the debt and
    1.6 m more, backwards (+0.17 m/s after a -0.8 m/s move), and the load stopped 2 m short.
    Now the stop ends exactly where the tick before it said (``stop_distance``), and nothing
    runs backwards but what the kernel already held."""
    eng = engine(shaper='two-piece', cable_length_m=5.0, command_timeout_s=0.5,
                 max_length_rate_mps=50.0)  # (the retune done at once: no new debt in the stop)
    out, predicted = [], None
    for k in range(4000):
        if k == 1000:
            eng.reconfigure(eng.config.replace(cable_length_m=15.0))
        if k < 1200:
            eng.set_command(k * P, [-0.8, 0, 0, 0, 0, 0])
        if lost == 'halt' and k == 1200:
            eng.set_halt(True)
        # (stop_distance counts the output of the tick that reported it: out[-1] once)
        before = (sum(out[:-1]) * DT + eng.stop_distances()[0],
                  eng.status().axes[0].correction)
        out.append(eng.tick(k * P)[0])
        if predicted is None and (eng.status().timed_out or eng.status().halted):
            predicted, correction = before  # said by the last tick before the stop
            assert abs(correction) > 0.5  # a correction in force when the stop began
    assert eng.idle
    assert sum(out) * DT == pytest.approx(predicted, abs=1e-9)  # (2.0 m short before)
    assert max(out[1200:]) < 0.01  # (0.17 m/s before)


def test_the_correction_never_drives_against_a_held_command():
    """Review finding (a seeded search, shrunk to these nine events): a debt run up by retunes
    while the operator reversed (a 5 m -> 20 m hoist, EI, a lower acceleration limit, then a
    raised speed limit) was paid against the command the operator then held: 0.35 m/s
    backwards (0.77 m/s in the full history) while the lever held +0.87 m/s, 30 s and more into
    the hold.  With a command held, the correction at most holds the axis still; the rest is
    paid after the release."""
    eng = CommandSmoother(SmootherConfig.from_mapping({
        'axes': ('linear.x', 'linear.y'), 'cable_length_m': 5.0, 'min_length_m': 1.0,
        'max_length_m': 30.0, 'command_timeout_s': 0.5}))
    events = {1113: ('cmd', 1.171781910650208), 1258: ('len', 5.17324566583137),
              1438: ('shaper', 'ei'), 1649: ('len', 20.371484044936484),
              1661: ('cmd', -0.4125845504448288), 2268: ('amax', 0.2),
              2762: ('len', 19.296662151786727), 2894: ('len', 19.453008124611582),
              2978: ('vmax', 1.5)}
    command, held = 0.0, 0.8737924228365591
    out = []
    for k in range(9000):
        kind, value = events.get(k, (None, None))
        if kind == 'cmd':
            command = value
        elif kind == 'len':
            eng.set_length(k * P, value)
        elif kind == 'shaper':
            eng.reconfigure(eng.config.replace(shaper=value))
        elif kind in ('amax', 'vmax'):
            name = {'amax': 'max_acceleration', 'vmax': 'max_velocity'}[kind]
            eng.reconfigure(eng.config.replace(**{name: (value,) * 6}))
        eng.set_command(k * P, [0.0, command if k < 3000 else held, 0, 0, 0, 0])
        out.append(eng.tick(k * P)[1])
    assert min(out[6000:]) >= 0.0  # (-0.35 m/s before)
    assert out[-1] == pytest.approx(held, rel=1e-3)  # the debt paid by slowing, not reversing


@pytest.mark.parametrize('back', ['reconfigure', 'length_back'])
def test_a_kernel_handing_back_gives_back_what_its_takeover_forgave(back):
    """Review finding (a seeded search, shrunk): on a ``shaper: none`` axis at 1 m/s a kernel
    takes over (``two-piece``, or the stale-length fallback) and forgives its delay x speed;
    when ``none`` came back while the axis moved, the stop shortened by that same amount, which
    was booked as a debt and paid after the release: the axis ran on at full speed on a zero
    command and rested 4.49 m (9.0 m, the fallback at 20 m) past the operator's integral."""
    eng = engine(shaper='none', cable_length_m=5.0, length_timeout_s=2.0)
    x = u_int = 0.0
    for k in range(8000):
        if back == 'reconfigure':
            eng.set_length(k * P, 5.0)
            if k in (300, 600):
                eng.reconfigure(eng.config.replace(shaper={300: 'two-piece', 600: 'none'}[k]))
        elif k == 0 or k >= 500:  # the length stream pauses 5 s: stale from 2 s to 5 s
            eng.set_length(k * P, 5.0)
        if k == 450:
            assert eng.status().axes[0].delay_s > 1.0  # a kernel had taken over
        eng.set_command(k * P, [1.0 if k < 900 else 0.0, 0, 0, 0, 0, 0])
        x += eng.tick(k * P)[0] * DT
        u_int += eng._axes[0].u * DT
    assert eng.idle
    assert x == pytest.approx(u_int, abs=1e-3)  # (4.49 m and 8.98 m past before)


def test_a_lost_operators_stop_keeps_its_kernel_when_the_length_goes_stale():
    """Review finding (a seeded search): one outage silenced the commands and the cable length
    while the axis ran at 1 m/s toward a soft limit; the command timeout began a shaped stop,
    and 2 s later the stale-length fallback (a two-piece at max_length_m, 35 m) took over the
    rest of it: the stop lengthened, nothing paid that back, and the axis rested 2.59 m past
    the limit (2.69 m further than the same stop without the fallback, away from any limit).
    The stop ends with the kernel it began with, where it would without the fallback; the
    fallback takes over at rest."""
    def outage(length_timeout_s, quiet):
        eng = engine(shaper='zv', cable_length_m=5.0, length_timeout_s=length_timeout_s,
                     max_length_m=35.0, command_timeout_s=0.5, soft_limits='linear.x=-20.0:10.0')
        x, peak = 0.0, 0.0
        for k in range(8000):
            if k < quiet:
                eng.set_length(k * P, 5.0)
                eng.set_command(k * P, [1.0, 0, 0, 0, 0, 0])
            eng.set_position(k * P, 0, x)
            x += eng.tick(k * P)[0] * DT
            peak = max(peak, x)
        assert eng.idle
        assert eng.status().axes[0].fallback == (length_timeout_s > 0.0)  # in force at rest
        return x, peak

    x, peak = outage(2.0, 940)
    assert peak <= 10.0 - 0.05 + 1e-9  # (12.59 m before)
    assert x == pytest.approx(outage(0.0, 940)[0], abs=1e-9)
    assert outage(2.0, 300)[0] == pytest.approx(outage(0.0, 300)[0], abs=1e-9)  # (+2.69 m)


def test_an_operator_push_after_a_moves_profile_cancels_its_closed_loop():
    """Review finding (a seeded search): a lever pushed after a ``move_to``'s profile had played
    into the kernel did not cancel the move (only a push while profile samples remained did), so
    half a second after the axis rested the closed loop drove it back to the old target over
    the operator's 4 m, at up to 0.68 m/s on a zero command."""
    eng = engine(shaper='two-piece', cable_length_m=5.0)
    x, rest = 0.0, None
    for k in range(6000):
        eng.set_position(k * P, 0, x)
        if k == 1:
            assert eng.move_to(0, 2.0) == ''
        eng.set_command(k * P, [1.0 if 450 <= k < 850 else 0.0, 0, 0, 0, 0, 0])
        x += eng.tick(k * P)[0] * DT
        if k > 850 and rest is None and eng.idle:
            rest = x
    assert rest == pytest.approx(6.0, abs=1e-3)
    assert x == pytest.approx(rest, abs=1e-9)  # (driven back to 2.0 m before)
    assert eng.status().axes[0].distance_to_go == 0.0


@pytest.mark.parametrize(('start', 'change', 'delay_s'), [
    ({}, {'shaper': 'two-piece'}, 4.49), ({}, {'cable_length_m': 20.0}, 2.24),
    ({'mode': 'bypass'}, {'mode': 'shaping'}, 1.12)])
def test_a_kernel_that_would_carry_the_stop_past_a_soft_limit_takes_over_at_rest(
        start, change, delay_s):
    """A change that lengthens the stop at 1 m/s, 1.5 m before a soft limit (zv to two-piece,
    a cable of 5 m to 20 m, shaping switched on): the new kernel took over at speed, and the
    axis passed the limit by 2.43 m, 0.37 m and 0.62 m before the correction brought it back
    (5.0 m at most in a seeded search).  It takes over at rest, or once its stop fits."""
    eng = engine(shaper='zv', cable_length_m=5.0, soft_limits='linear.x=-20.0:10.0', **start)
    x, peak = 0.0, 0.0
    for k in range(9000):
        eng.set_position(k * P, 0, x)
        eng.set_command(k * P, [1.0 if k < 4000 else 0.0, 0, 0, 0, 0, 0])
        if k == 980:
            eng.reconfigure(eng.config.replace(**change))
        x += eng.tick(k * P)[0] * DT
        peak = max(peak, x)
    assert peak <= 10.0 - 0.05 + 1e-9
    assert eng.idle
    assert eng.status().axes[0].delay_s == pytest.approx(delay_s, abs=0.01)  # in force at rest


def test_a_much_shorter_kernel_whose_stop_would_come_back_past_a_soft_limit_waits():
    """A reviewer's seeded search (seed 5084, 125 Hz): the stale-length fallback (a two-piece at
    35 m, 11.9 s of delay) in force at 2.5 m/s, one fresh length of 14.9 m brought a kernel of a
    tenth of that delay, whose stop lay 26 m back, behind the axis; after a lowered speed limit
    and a reversal the axis passed the lower soft limit by 3.10 m.  A kernel that would move the
    stop past a soft limit waits, whichever way it moves it: 0.40 m is left (the reversal under
    the long kernel's increments still arriving; not closed)."""
    rate, n = 125.0, 3007
    period = round(1e9 / rate)
    vmax, amax = 2.9952112901408534, 1.2972236071440197
    eng = CommandSmoother(SmootherConfig.from_mapping({
        'rate_hz': rate, 'axes': ('linear.x',), 'shaper': 'mzv',
        'cable_length_m': 14.041785705496068, 'min_length_m': 0.8, 'max_length_m': 35.0,
        'max_length_rate_mps': 2.0, 'length_timeout_s': 2.0, 'max_velocity': (vmax,) * 6,
        'max_acceleration': (amax,) * 6, 'command_timeout_s': 0.5,
        'synchronize_axes': False, 'soft_limit_margin': 0.2,
        'soft_limits': 'linear.x=-3.099:14.448'}))
    levers = {776: (vmax, 0.0), 1434: (3.7917875190019683, -0.4553665472399218),
              1444: (1.082975820643329, -1.5534489051615208), 1570: (-1.002543883625724, 0.0),
              1917: (1.2149030994086594, -0.48300221385900105), 2480: (vmax, 0.0)}
    silences = {1926: 2.0967569011474536, 2460: 2.6685620759102506, 2477: 3.9767126561737567}
    lever, silent_until, x, lowest = [0.0] * 6, -1, [0.0] * 3, 0.0
    for k in range(n + int(150 * rate)):
        t = k * period
        if k == n:
            lever, silent_until = [0.0] * 6, 10 ** 12  # the operator falls silent
        if k in levers:
            lever = [levers[k][0], levers[k][1], 0.0, 0.0, 0.0, 0.0]
        if k in silences:
            silent_until = k + int(silences[k] * rate)
        if k in (375, 1436):
            eng.set_length(t, {375: 1.782388516285029, 1436: 14.891242420051169}[k])
        if k == 1528:
            eng.reconfigure(eng.config.replace(max_velocity=(1.797126774084512,) * 6))
        if k == 2746:
            eng.move_by(2, -3.4684983187819673)
        for i in range(3):
            eng.set_position(t, i, x[i])
        if k >= silent_until:
            eng.set_command(t, lever)
        out = eng.tick(t)
        for i in range(3):
            x[i] += out[i] / rate
        lowest = min(lowest, x[0])
        if k > n and eng.idle:
            break
    assert eng.idle
    assert -3.099 - lowest < 0.45  # past the limit (3.10 m before)
