"""The one loop: input order, the clock (late ticks, backward jumps, stalls), faults, diagnostics.

Everything here is ROS-free and runs on explicit times; the node tests check the same behaviour
through real processes.
"""

import math
import subprocess
import sys

import numpy as np
import pytest

from vib_smoother_ros import codec
from vib_smoother_ros.engine.config import SmootherConfig, weakenings
from vib_smoother_ros.engine.diagnostics import ERROR, OK, WARN
from vib_smoother_ros.engine.driver import Driver, run_offline
from vib_smoother_ros.messages import OUTPUT, tick_messages
from vib_smoother_ros.shaping.tuning import pendulum_hz

P = 10_000_000  # the tick period at 100 Hz [ns]
BASE = {'cable_length_m': 2.0, 'axes': ('linear.x',), 'length_timeout_s': 0.0,
        'max_acceleration': (0.5,) * 6}


def driver(**kw):
    return Driver(SmootherConfig.from_mapping({**BASE, **kw}))


def engine_entry(entries):
    return next(e for e in entries if e.name.endswith(': engine'))


def move(d, start, ticks, v=0.8):
    """Commands every tick at ``v``; returns the outputs."""
    out = []
    for k in range(ticks):
        t = start + k * P
        d.command(t, [v, 0, 0, 0, 0, 0])
        out.append(d.tick(t).command[0])
    return np.array(out)


def test_equal_stamps_apply_parameters_then_measurements_then_commands():
    """At one stamp, a parameter change and a length apply before the command, whatever order
    they were queued in: the command is shaped with the new design from its first tick."""
    d = driver(cable_length_m=2.0)
    d.command(0, [0.5, 0, 0, 0, 0, 0])  # queued first
    d.length(0, 1.0)
    d.reconfigure(0, d.config.replace(max_length_rate_mps=100.0))  # 1 m a tick
    first = d.tick(0).command[0]
    assert d.engine.status().axes[0].length_m == pytest.approx(1.0)
    ref = driver(cable_length_m=1.0)
    ref.command(0, [0.5, 0, 0, 0, 0, 0])
    assert first == ref.tick(0).command[0]
    np.testing.assert_array_equal([d.tick(k * P).command[0] for k in range(1, 300)],
                                  [ref.tick(k * P).command[0] for k in range(1, 300)])
    # the order is observable: a range narrowed at the same stamp refuses the length after it
    d = driver(cable_length_m=2.0)
    d.length(0, 20.0)  # queued first
    d.reconfigure(0, d.config.replace(max_length_m=10.0))
    d.tick(0)
    assert d.engine.status().refused_lengths == 1


def test_a_late_call_runs_the_missed_ticks_and_counts_them():
    """A call 3.5 periods late runs the 3 missed ticks and its own; the output is the on-time
    run's, tick for tick."""
    late, on_time = driver(), driver()
    for d in (late, on_time):
        d.command(0, [0.6, 0, 0, 0, 0, 0])
    late.tick(0)
    tick = late.tick(round(4.5 * P))
    assert tick.ticks == 4
    assert late.stats.late_ticks == 3
    expect = [on_time.tick(k * P).command[0] for k in range(5)]
    assert tick.command[0] == pytest.approx(expect[4], abs=1e-15)


def test_every_command_of_a_late_call_keeps_its_slot_and_goes_out_stamped_with_it():
    """Calls late by 0.3 periods and by 3.5: each command carries its slot on the grid (the first
    call's time plus whole periods), the missed ones included, so a stamped output can be played
    at the right times; Twist gets the latest only.  On its slot a call lists itself."""
    late, on_time = driver(), driver()
    for d in (late, on_time):
        d.command(0, [0.6, 0, 0, 0, 0, 0])
    expect = [on_time.tick(k * P).command for k in range(6)]
    first = late.tick(0)
    assert first.timed_commands() == ((0, first.command),)
    slid = late.tick(round(1.3 * P))
    assert [s for s, _ in slid.timed_commands()] == [P]
    tick = late.tick(round(5.5 * P))
    slots = tick.timed_commands()
    assert [s for s, _ in slots] == [2 * P, 3 * P, 4 * P, 5 * P]
    for k, (_, command) in enumerate(slots, start=2):
        np.testing.assert_allclose(command, expect[k], atol=1e-15)
    sent = [m for m in tick_messages(tick, stamped=True, shaped=(0,)) if m[0] == OUTPUT]
    assert [codec.read_twist_stamped(m[3])[0] for m in sent] == [2 * P, 3 * P, 4 * P, 5 * P]
    assert [codec.read_twist_stamped(m[3])[2][0] for m in sent] == [c[0] for _, c in slots]
    twist = [m for m in tick_messages(tick, stamped=False, shaped=(0,)) if m[0] == OUTPUT]
    assert [codec.read_twist(m[3]) for m in twist] == [tuple(tick.command)]


def test_slots_keep_their_grid_through_early_calls():
    """Calls at 0, 0.7, 1.4, 2.1, 2.8 periods, each earlier than its slot, and one 1.5 periods
    late: one slot per tick run, on the grid (moving it to an early call would shorten a command
    as played)."""
    d = driver()
    d.command(0, [0.6, 0, 0, 0, 0, 0])
    slots = [s for f in (0, 0.7, 1.4, 2.1, 2.8, 6.5)
             for s, _ in d.tick(round(f * P)).timed_commands()]
    assert slots == [k * P for k in range(7)]


def test_a_clock_that_goes_back_times_out_into_a_shaped_stop():
    """/clock jumps back 10 s mid-motion: a clock jump is counted, the time base restarts, the
    held command times out into a shaped stop (no step), zero commands on the new time base are
    accepted, and diagnostics go WARN saying why."""
    d = driver()
    out = move(d, 100 * 10**9, 1200)
    assert out[-1] == pytest.approx(0.8)
    back = 90 * 10**9
    stop = []
    for k in range(1500):
        t = back + k * P
        d.command(t, [0.0] * 6)  # the operator's zeros, on the new clock
        stop.append(d.tick(t).command[0])
    stop = np.array(stop)
    assert d.stats.clock_jumps == 1
    assert d.engine.status().refused_stamps == 0
    assert np.abs(np.diff(np.r_[out[-1], stop])).max() <= 1.1 * 0.5 / 100 + 1e-12
    assert stop[-1] == 0.0
    entry = engine_entry(d.diagnostics(back + 100 * P))
    assert entry.level == WARN
    assert 'clock jumped back' in entry.message


def test_without_operator_commands_the_jump_still_stops_the_crane():
    """The same jump with no command after it: the held 0.8 m/s does not go on."""
    d = driver()
    move(d, 100 * 10**9, 1200)
    out = [d.tick(90 * 10**9 + k * P).command[0] for k in range(1500)]
    assert out[-1] == 0.0


def test_a_stall_restarts_from_zero_and_ramps_within_the_limits():
    """A 3 s gap (SIGSTOP) longer than the drive's watchdog: the drive has stopped, so the output
    restarts at zero and ramps up within the limits; counted and WARN."""
    d = driver()
    move(d, 0, 400)
    resume = 400 * P + 3 * 10**9
    out = move(d, resume, 200)
    assert d.stats.stalls == 1
    assert out[0] <= 1.1 * 0.5 / 100 + 1e-12
    assert np.abs(np.diff(out)).max() <= 1.1 * 0.5 / 100 + 1e-12
    entry = engine_entry(d.diagnostics(resume + 100 * P))
    assert entry.level == WARN
    assert 'stalled' in entry.message


def test_a_gap_shorter_than_the_drive_watchdog_is_caught_up_not_restarted():
    """Review finding: a 0.7 s gap at full speed, longer than the 0.5 s command timeout but
    shorter than the drive's 1 s watchdog, restarted the output from zero: a 0.8 m/s step for a
    drive still holding 0.8.  It is caught up (the next command within the acceleration limit
    times the gap of the last); only a gap past ``drive_timeout_s`` restarts from zero."""
    for watchdog, stalled in ((1.0, False), (0.5, True)):
        d = driver(command_timeout_s=0.5, drive_timeout_s=watchdog)
        last = move(d, 0, 1000)[-1]
        assert last == pytest.approx(0.8)
        resume = 999 * P + 700_000_000
        out = move(d, resume, 10)
        assert d.stats.stalls == int(stalled)
        if stalled:
            assert out[0] <= 1.1 * 0.5 / 100 + 1e-12
        else:
            assert abs(out[0] - last) <= 0.5 * 0.7 + 1e-9
            assert out[0] > 0.4


def test_a_stall_names_the_moves_it_cancels():
    """A stall cancels a target move under way (the restart drops the engine's state): the
    warning names the axis, so a move is never dropped without a word."""
    d = driver()
    d.move(0, 0, 20.0)
    for k in range(200):
        d.tick(k * P)
    d.tick(199 * P + 3 * 10**9)
    entry = engine_entry(d.diagnostics(199 * P + 3 * 10**9))
    assert 'moves on linear.x cancelled' in entry.message
    assert not d.engine.moving_axes()


def test_one_missed_tick_is_counted_late():
    """Mutation review: a call two periods after the last runs the tick it missed and counts it
    (late_ticks 1); a call on its slot counts nothing."""
    d = driver()
    d.tick(0)
    d.tick(P)
    assert d.stats.late_ticks == 0
    tick = d.tick(3 * P)
    assert tick.ticks == 2
    assert d.stats.late_ticks == 1


def test_an_event_is_warned_for_ten_seconds_not_twenty():
    """Live review: WARN 'restarted' lasted about 19 s: each report within the 10 s renewed the
    event's time, so it stayed another 10 s after the last.  It ends 10 s after the event."""
    d = driver()
    d.note(0, 'restarted: the output began at zero')
    for s in (1, 5, 9.9):
        assert 'restarted' in engine_entry(d.diagnostics(round(s * 1e9))).message
    assert 'restarted' not in engine_entry(d.diagnostics(round(10.5 * 1e9))).message


def test_an_engine_fault_ramps_the_last_output_to_zero(monkeypatch):
    """If the engine raised, the driver ramps its last output to zero at the acceleration limit:
    never a step, never held; the fault is counted and reported ERROR."""
    d = driver()
    move(d, 0, 300, v=0.3)
    last = d.tick(300 * P).command[0]

    def broken(_now):
        raise RuntimeError('injected')
    monkeypatch.setattr(d.engine, 'tick', broken)
    out = np.array([d.tick((301 + k) * P).command[0] for k in range(100)])
    step = 0.5 / 100
    assert out[0] == pytest.approx(last - step)
    assert np.abs(np.diff(np.r_[last, out])).max() <= step + 1e-15
    assert out[-1] == 0.0
    entry = engine_entry(d.diagnostics(400 * P))
    assert entry.level == ERROR
    assert 'injected' in entry.message


def test_after_a_fault_the_engine_restarts_from_zero_instead_of_stepping_back(monkeypatch):
    """Review finding: 20 faulty ticks ramped the output down while the engine's own state held
    0.3 m/s, and its first good tick stepped back up by 0.1 a tick.  Now the ramp goes on to
    zero, the engine restarts from zero there, and the operator's command ramps up again."""
    d = driver()
    move(d, 0, 300, v=0.3)
    healthy = d.engine.tick
    calls = {'n': 0}

    def flaky(now):
        calls['n'] += 1
        if calls['n'] <= 20:
            raise RuntimeError('injected')
        return healthy(now)
    monkeypatch.setattr(d.engine, 'tick', flaky)
    out = move(d, 300 * P, 1200, v=0.3)
    step = 0.5 / 100
    assert np.abs(np.diff(out)).max() <= 1.1 * step + 1e-12
    assert out.min() == 0.0  # down to zero first
    assert out[-1] == pytest.approx(0.3)  # then following the operator again
    assert d.stats.faults == 20


def test_a_parameter_change_or_move_queued_before_a_clock_jump_still_acts():
    """Review finding: a backward jump dropped every queued input stamped after the new time,
    a parameter change accepted just before it included (the limit never came into force)."""
    d = driver()
    move(d, 100 * 10**9, 300)
    last = 100 * 10**9 + 299 * P
    d.reconfigure(last + P // 2, d.config.replace(max_velocity=(0.2,) * 6))
    d.command(last + P // 2, [0.8, 0, 0, 0, 0, 0])  # of the old time base: dropped
    back = 90 * 10**9
    out = move(d, back, 600)
    assert d.stats.clock_jumps == 1
    assert d.config.max_velocity[0] == 0.2
    assert out[-1] == pytest.approx(0.2)


def test_a_1khz_length_stream_does_not_flood_diagnostics():
    """Lengths at 1 kHz, all different, for 10 s: diagnostics about 1 Hz plus changes of state at
    most every 0.2 s, never one per length."""
    d = driver(length_timeout_s=2.0, max_length_rate_mps=0.5)
    reports = 0
    for k in range(1000):
        t = k * P
        for j in range(10):
            d.length(t + j * 1_000_000, 2.0 + 0.001 * ((k * 10 + j) % 7))
        d.command(t, [0.3, 0, 0, 0, 0, 0])
        reports += d.tick(t).diagnostics is not None
    assert reports <= 10 * (1 + 5)
    assert reports >= 10


def test_overload_is_warned():
    """Calls every 3 periods (two late ticks each): WARN 'overloaded' once the window fills."""
    d = driver()
    for k in range(0, 2000, 3):
        d.command(k * P, [0.2, 0, 0, 0, 0, 0])
        d.tick(k * P)
    entry = engine_entry(d.diagnostics(2000 * P))
    assert entry.level == WARN
    assert 'overloaded' in entry.message
    rate = next(e for e in d.diagnostics(2000 * P) if e.name.endswith(': tick rate'))
    assert rate.level == WARN


def test_a_normal_release_is_ok_and_refused_lengths_warn():
    """The operator letting go (command timeout) is OK; a refused cable length is WARN with the
    reason, for a while."""
    d = driver(command_timeout_s=0.2)
    move(d, 0, 100)
    for k in range(100, 1000):
        d.tick(k * P)
    assert engine_entry(d.diagnostics(1000 * P)).level == OK
    d.length(1000 * P, float('nan'))
    d.tick(1001 * P)
    entry = engine_entry(d.diagnostics(1001 * P))
    assert entry.level == WARN
    assert 'refused 1 cable length' in entry.message
    for k in range(1002, 3200):
        d.tick(k * P)
    assert engine_entry(d.diagnostics(3200 * P)).level == OK  # the warning has passed


def test_offline_run_equals_calling_the_driver():
    """run_offline is the same loop: the same outputs as queueing and ticking by hand."""
    rng = np.random.default_rng(3)
    cmds = rng.uniform(-1, 1, 300)
    events = [(k * 5 * P, 'command', (float(c), 0.0, 0.0, 0.0, 0.0, 0.0))
              for k, c in enumerate(cmds)]
    got = []
    run_offline(driver(), events, start_ns=0, end_ns=1600 * P,
                on_tick=lambda t: got.append(t.command[0]))
    d = driver()
    ref = []
    for k in range(1601):
        if k % 5 == 0 and k // 5 < len(cmds):
            d.command(k * P, [float(cmds[k // 5]), 0, 0, 0, 0, 0])
        ref.append(d.tick(k * P).command[0])
    assert got == ref


@pytest.mark.parametrize(('call', 'why'), [
    (lambda d: d.reconfigure(0, SmootherConfig.from_mapping({'rate_hz': 50.0})), 'rate_hz'),
    (lambda d: d.position(0, 6, 1.0), 'axis 6'), (lambda d: d.position(0, -1, 1.0), 'axis -1'),
    (lambda d: d.move(0, 6, 1.0), 'axis 6'), (lambda d: d.length(0, 5.0, 2), 'index 2'),
    (lambda d: d.submit(0, 'position', (7, 0.0)), 'axis 7')])
def test_inputs_the_tick_could_not_apply_are_refused_at_the_call(call, why):
    """An axis or length index out of range, a new tick rate: ValueError from the input method,
    never an exception out of a later tick (axis -1 once moved angular.z)."""
    d = Driver(SmootherConfig.from_mapping({}))
    with pytest.raises(ValueError, match=why):
        call(d)
    for k in range(3):
        assert np.all(d.tick(k * d.period_ns).command == 0.0)
    assert d.stats.faults == 0


def test_shaping_off_is_warn_at_rest_too_and_per_axis():
    """Review finding: shaper none at rest said 'idle' (OK), and one axis without a shaper said
    'shaping'.  An axis that synchronize_axes gives a partner's kernel is shaped: no WARN and
    no weakening logged (the log used to say 'shaping off' for it)."""
    d = driver(shaper='none')
    d.tick(0)
    entry = engine_entry(d.diagnostics(0))
    assert entry.level == WARN
    assert 'shaping off: shaper none on linear.x' in entry.message
    two = {'axes': ('linear.x', 'linear.y'), 'axis_shapers': 'linear.x=none'}
    d = driver(**two, synchronize_axes=False)
    d.tick(0)
    found = {e.name.rsplit(' ', 1)[-1]: e for e in d.diagnostics(0)}
    assert found['linear.x'].level == WARN
    assert 'shaping off' in found['linear.x'].message
    assert found['linear.y'].level == OK
    synced = SmootherConfig.from_mapping({**BASE, **two})
    assert synced.unshaped() == ()
    assert weakenings(synced.replace(axis_shapers=''), synced) == []
    d = Driver(synced)
    d.tick(0)
    assert engine_entry(d.diagnostics(0)).level == OK
    assert weakenings(synced, synced.replace(synchronize_axes=False)) == [
        'synchronize_axes: True -> False (shaping off on linear.x)']  # not axis_shapers
    d = driver(shaper='none', length_timeout_s=1.0)  # a stale length's fallback shapes it
    d.length(0, 3.0)
    for k in range(300):
        d.tick(k * P)
    entry = engine_entry(d.diagnostics(299 * P))
    assert 'cable length stale' in entry.message
    assert 'shaping off' not in entry.message


def test_shaper_none_reports_the_frequency_it_would_be_tuned_to():
    """Shaper none reported 1 Hz whatever the cable: its status (and so the node's diagnostics)
    now gives the pendulum's frequency at the design length, and follows a measured length."""
    d = driver(shaper='none')
    d.tick(0)
    axis = d.engine.status().axes[0]
    assert axis.shaper == 'none'
    assert axis.frequency_hz == pytest.approx(pendulum_hz(length_m=2.0), rel=1e-12)
    d.length(P, 8.0)
    for k in range(1, 2000):  # the design length slews to 8 m at max_length_rate_mps
        d.tick(k * P)
    entry = next(e for e in d.diagnostics(1999 * P) if e.name.endswith(': linear.x'))
    assert float(entry.values['frequency_hz']) == pytest.approx(pendulum_hz(length_m=8.0),
                                                                rel=1e-3)


def test_a_configuration_weaker_than_configured_is_warn_while_it_lasts():
    """Raised limits were only logged: diagnostics now say WARN 'weaker than configured' until
    the configured values are back.  A smaller soft-limit margin is a weakening too."""
    d = driver()
    d.reconfigure(0, d.config.replace(max_velocity=(2.0,) * 6))
    d.tick(0)
    entry = engine_entry(d.diagnostics(0))
    assert entry.level == WARN
    assert 'weaker than configured: max_velocity (raised on linear.x' in entry.message
    d.reconfigure(P, d.configured)
    d.tick(P)
    assert engine_entry(d.diagnostics(P)).level == OK
    limited = d.config.replace(soft_limits='linear.x=0.0:10.0')
    assert weakenings(limited, limited.replace(soft_limit_margin=0.0)) == [
        'soft_limit_margin: 0.05 -> 0.0 (stops nearer the soft limits)']
    # review finding: widening the plausible lengths went unsaid; narrowing them weakens nothing
    assert weakenings(limited, limited.replace(min_length_m=0.05, max_length_m=500.0)) == [
        'min_length_m: 0.5 -> 0.05 (shorter cable readings are believed)',
        'max_length_m: 60.0 -> 500.0 (longer cable readings are believed)']
    assert weakenings(limited, limited.replace(min_length_m=1.0, max_length_m=30.0)) == []
    # a live review: a longer drive watchdog (gaps caught up instead of restarted from zero) and
    # a larger vtol went unsaid
    assert weakenings(limited, limited.replace(drive_timeout_s=30.0, vtol=0.5)) == [
        'drive_timeout_s: 1.0 -> 30.0 (longer gaps are caught up as if the drive still held its '
        'command)', 'vtol: 0.05 -> 0.5 (more residual swing tolerated by the designs that take it)']


NO_IMPORT_IN_A_TICK = '''
import math, sys
import vib_smoother_ros.nodes.smoother_node  # what the node imports
from vib_smoother_ros import messages
from vib_smoother_ros.engine import smoother
from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.driver import Driver
from vib_smoother_ros.shaping.designs import SHAPER_NAMES
P = 10_000_000
drivers = [Driver(SmootherConfig.from_mapping({
    'cable_length_m': 4.0, 'axes': ('linear.x',), 'hoist_axis': 'linear.z', 'tuning': tuning,
    'length_timeout_s': 0.0, 'shaper': 'zv'})) for tuning in ('pendulum', 'measured')]
solved = []
solve = smoother.swing_solution
smoother.swing_solution = lambda *a, **k: solved.append(1) or solve(*a, **k)
before = set(sys.modules)
for d in drivers:
    for k in range(3000):  # what smoother_node does each tick (_on_tick)
        t = k * P
        d.command(t, [0.5 if k < 300 else 0.0, 0, -0.2 if k < 200 else 0.0, 0, 0, 0])
        d.swing(t, 0.05 * math.sin(2 * math.pi * 0.25 * k / 100))
        d.length(t, 4.0 - 0.002 * min(k, 200))
        if k % 100 == 50 and k // 100 < len(SHAPER_NAMES):
            d.reconfigure(t, d.config.replace(shaper=SHAPER_NAMES[k // 100]))
        tick = d.tick(t)
        if tick.diagnostics is not None:
            tick.diagnostics = d.diagnostics(tick.stamp_ns)
        stops = {'trolley': float(d.engine.stop_positions()[0])}
        messages.tick_messages(tick, stamped=True, shaped=d.config.shaped, stop_positions=stops)
assert solved  # the look-ahead ran
assert drivers[1].tracker.accepted() is not None  # the frequency fits ran
print(' '.join(sorted(set(sys.modules) - before)))
'''


def test_ticks_import_nothing_once_the_driver_is_built():
    """Review finding: scipy.optimize imported on first use stalled the first frequency fit's
    tick for 0.8 s, and live tracking never converged.  In a fresh interpreter, after the
    node's imports and the Driver's construction, the node's ticks (tick, diagnostics, stop
    positions, messages) that hoist (numba's look-ahead), fit the swing (tuning measured) and
    retune to every shaper import no module."""
    proc = subprocess.run([sys.executable, '-c', NO_IMPORT_IN_A_TICK], capture_output=True,
                          text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == ''


def test_a_fault_while_applying_inputs_ramps_to_zero_and_the_tick_returns(monkeypatch):
    """Review finding: inputs were applied outside the fault guard, so a failing input (the live
    frequency fit on a swing of 1e200) escaped Driver.tick with the drive at 0.5 m/s; in the
    node, spin then died without the final zero.  Now it is a fault: counted, ramped to zero."""
    d = Driver(SmootherConfig.from_mapping({'tuning': 'measured'}))
    period = d.period_ns
    for k in range(2000):
        d.command(k * period, [0.5, 0, 0, 0, 0, 0])
        d.tick(k * period)
    assert d.tick(2000 * period).command[0] == pytest.approx(0.5)

    def broken(*_args):
        raise ValueError('array must not contain infs or NaNs')

    monkeypatch.setattr(d.tracker, 'update', broken)
    d.swing(2001 * period, 0.01)
    out = [float(d.tick(k * period).command[0]) for k in range(2001, 2200)]
    assert d.stats.faults == 1
    step = d.config.max_acceleration[0] / d.config.rate_hz
    assert np.all(np.abs(np.diff([0.5, *out])) <= step + 1e-12)
    assert out[-1] == 0.0


def test_a_shaped_value_that_is_not_finite_is_a_fault_that_ramps_to_zero(monkeypatch):
    """Review finding (from the code): a NaN shaped value passed the speed clamp (abs(nan) >
    vmax is False) and the output slew then walked the command 1.1 x the acceleration limit a
    tick, without end.  No input is known to make one; should one appear, it is a fault: the
    last output ramps to zero within the limits and every command stays finite."""
    from vib_smoother_ros.engine import streaming

    d = driver(shaper='two-piece')
    for k in range(400):
        d.command(k * P, [0.5, 0, 0, 0, 0, 0])
        d.tick(k * P)
    last = float(d.tick(400 * P).command[0])
    assert last > 0.1
    monkeypatch.setattr(streaming.Pipeline, 'step', lambda *_a: math.nan)
    out = []
    for k in range(401, 800):
        d.command(k * P, [0.5, 0, 0, 0, 0, 0])
        out.append(float(d.tick(k * P).command[0]))
    assert d.stats.faults >= 1
    assert 'not finite' in d.last_fault
    assert np.all(np.isfinite(out))
    assert np.all(np.abs(np.diff([last, *out])) <= 0.5 / 100 + 1e-12)
    assert out[-1] == 0.0


def test_a_swing_no_pendulum_has_is_skipped_by_the_tracker():
    """Review finding: a finite but huge swing (1e200 rad, a corrupt joint_states value) made
    the fit's SVD raise; a sample beyond pi rad is skipped like a NaN one."""
    d = Driver(SmootherConfig.from_mapping({'tuning': 'measured'}))
    period = d.period_ns
    for k in range(3000):
        d.command(k * period, [0.5, 0, 0, 0, 0, 0])
        d.swing(k * period, 1e200 * math.sin(0.05 * k))
        d.tick(k * period)
    assert d.stats.faults == 0
    assert d.tracker.update(3001 * period, 4.0) is None


def test_a_hoist_stopped_dead_at_the_limit_is_planned_in_bounded_time(monkeypatch):
    """Review finding: hoisting up at 100 m/s into min_length_m, the predicted course kinks harder
    than the swing model follows, its phase runs backwards, and the look-ahead doubled its plan
    without end (36 million ticks, 13 s in one tick, then MemoryError).  The plan is bounded by
    the slowest swing the length range allows; such a course is planned still."""
    from vib_smoother_ros.engine import smoother

    sizes = []
    real = smoother.hoist_course

    def spy(*args, **kwargs):
        sizes.append(kwargs['ticks'])
        if kwargs['ticks'] >= 100_000:  # (a fault, counted: the old loop went on to 36 million)
            raise MemoryError(f'a plan of {kwargs["ticks"]} ticks')
        return real(*args, **kwargs)

    monkeypatch.setattr(smoother, 'hoist_course', spy)
    cfg = SmootherConfig.from_mapping({
        'rate_hz': 100.0, 'hoist_axis': 'linear.z', 'shaper': 'zv', 'min_length_m': 0.05,
        'cable_length_m': 5.0, 'max_velocity': [1, 1, 100, 0, 0, 0],
        'max_acceleration': [0.5, 0.5, 1000, 1, 1, 1]})
    d = Driver(cfg)
    length = 5.0
    for k in range(60):
        t = k * d.period_ns
        d.command(t, [0.5, 0, 100.0, 0, 0, 0])
        length = max(0.05, length - float(d.tick(t).command[2]) / 100.0)
        d.length(t, length)
        assert max(sizes, default=0) < 100_000, k
    assert d.stats.faults == 0
    assert sizes  # the look-ahead ran


def test_a_run_from_a_wall_clock_stamp_shapes_as_one_from_zero():
    """Review finding: the plant's initial state was fed as a length measurement stamped 0, so a
    replay of a bag stamped in wall-clock time (1.7e18 ns) began with that length stale: its
    first increments were spread by the robust fallback design (0.09 Hz), with a WARN.  The
    same commands from any start give the same output."""
    from vib_smoother_ros.engine.driver import full_speed_move, run_commands
    from vib_smoother_ros.plants.registry import make_plant

    cmds = full_speed_move(0, 0.5, 2.0, 1.0, 100.0)
    cfg = SmootherConfig.from_mapping({'cable_length_m': 6.0, 'length_timeout_s': 1.0})
    runs = []
    for start in (0, 1_700_000_000_000_000_000):
        d = Driver(cfg, plant=make_plant('bridge_crane', {'cable_length_m': 5.0}))
        d.command(start, cmds[0])
        first = d.tick(start).command
        assert not d.engine.status().axes[0].fallback  # at the first tick
        rest = run_commands(d, cmds[1:], start_ns=start + d.period_ns).command
        runs.append(np.vstack([first, rest]))
    assert np.array_equal(runs[0], runs[1])
