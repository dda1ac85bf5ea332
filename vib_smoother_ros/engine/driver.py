"""The one loop: events in, ticks out, optionally a plant behind the smoother.

smoother_node, offline replay, ``vib-smoother filter``/``move``/``sweep``, the closed-loop tests and
the benchmarks all run the engine through :class:`Driver`, so "offline equals live" holds by
construction.  The driver is ROS-free and reads no clock: the caller says what time it is.

**Input order** (docs/theory.md 4.2).  Inputs are queued with their stamps and applied just before
the first tick at or after their stamp, in stamp order; inputs with equal stamps apply in the
order of :data:`ORDER` -- parameter changes, then measurements (cable length, position, swing),
then target moves, then operator commands -- and in arrival order within a kind.  The e-stop is
the exception: it acts at once (queued inputs stamped up to it are applied first) and the caller
sends the zero it returns without waiting for the tick.  With a plant, each tick is followed by a
plant step over one period holding the tick's command; the plant's measurements are stamped at the
next tick and queued, so they apply before that tick.

**Clock** (:meth:`Driver.tick`).  A caller that is late gets the missed ticks run and the last
returned (``late_ticks``), so the kernel keeps real time.  Each tick owns a slot: the first
call's time plus one period per tick run (until a stall or a clock jump starts the grid again).
A call off its slot, or one that ran more than one tick, lists each command with its slot
(:meth:`Tick.timed_commands`), so a stamped output carries the time each command is for, not the
time the caller got round to it: played at their slots, the commands hold for exactly a period
each, and the drive integrates what the engine did.  A caller that has run ahead (an early call
still runs one tick, as when a missed timer callback fires just after a late one) stamps ahead
of its calls, a period per tick ahead.  (Moving the grid to such a call instead shortened one
command by the shift: on a loaded VM one shift in a 3 m move_by left 0.9 % of its swing.)

A gap longer than ``drive_timeout_s`` is a stall (a suspended process, a sim-time jump): the
drive has stopped on its own watchdog, so the output restarts from zero and ramps within the
limits (``stalls``); target moves under way are cancelled, and the warning says so.  A shorter gap
is caught up like a late call: the drive still holds the last command, and the next one differs
from it by at most the acceleration limit times the gap.  (Restarting from zero after
``command_timeout_s`` stepped a drive that was still moving to zero.)
A clock that goes backwards (a restarted ``/clock``) is a clock jump: every stamp is forgotten,
the held command times out into a shaped stop and commands on the new time base are accepted
(``clock_jumps``).  Both raise WARN for ``EVENT_WARN_S``.

**Faults.**  Should the engine ever raise, the tick still returns: the last output ramps to zero
at the acceleration limit (``faults``, with the message in :attr:`Driver.last_fault`).
"""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Final

import numpy as np

from vib_smoother_ros.engine.config import SHAPING_OFF, weakened
from vib_smoother_ros.engine.diagnostics import ERROR, WARN, Entry, entries
from vib_smoother_ros.engine.smoother import CommandSmoother
from vib_smoother_ros.engine.tracking import FrequencyTracker
from vib_smoother_ros.plants.simulate import Trace
from vib_smoother_ros.plants.simulate import step as plant_step
from vib_smoother_ros.shaping.designs import load_solvers
from vib_smoother_ros.shaping.tuning import pendulum_hz, pendulum_length_m
from vib_smoother_ros.types import AXES, NS_PER_S

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Sequence

    from vib_smoother_ros.engine.config import SmootherConfig
    from vib_smoother_ros.plants.base import Plant
    from vib_smoother_ros.types import FloatArray

ORDER: Final = ('config', 'length', 'position', 'swing', 'move', 'refused_move', 'command')
_RANK: Final = {k: i for i, k in enumerate(ORDER)}
KEPT_ACROSS_JUMPS: Final = frozenset({'config', 'move', 'refused_move'})  # kept across a jump back
DIAGNOSTICS_PERIOD_S: Final = 1.0  # the steady diagnostics report
DIAGNOSTICS_MIN_GAP_S: Final = 0.2  # changes of state are reported at most this often
OFFLINE_TAIL_S: Final = 5.0  # offline runs tick this long past the longest kernel after the input
EVENT_WARN_S: Final = 10.0  # a stall or clock jump keeps the engine entry at WARN this long
RATE_WINDOW_S: Final = 10.0  # window of the tick-rate and late-tick statistics
RATE_WARN: Final = 0.95  # WARN below this fraction of rate_hz ...
LATE_WARN: Final = 0.01  # ... or above this fraction of late ticks


@dataclass(frozen=True, slots=True)
class PlantSample:
    """The plant after a step: its state, at ``stamp_ns`` (the next tick)."""

    stamp_ns: int
    x: FloatArray


@dataclass(slots=True)
class Tick:
    """What one call of :meth:`Driver.tick` produced (the last tick, if several were due)."""

    stamp_ns: int
    command: FloatArray
    stop_distance: FloatArray
    plant: PlantSample | None = None
    diagnostics: list[Entry] | None = None
    ticks: int = 1  # ticks run by this call (more than one when the caller was late)
    slotted: tuple[tuple[int, FloatArray], ...] = ()  # see timed_commands

    def timed_commands(self) -> tuple[tuple[int, FloatArray], ...]:
        """Every command this call produced with its slot [ns] on the tick grid, oldest first:
        ``((stamp_ns, command),)`` for a call on its slot (offline, always)."""
        return self.slotted or ((self.stamp_ns, self.command),)


@dataclass(slots=True)
class _Stats:
    """Counters and the rate window the diagnostics report."""

    late_ticks: int = 0
    clock_jumps: int = 0
    stalls: int = 0
    faults: int = 0
    calls: deque[tuple[int, int]] = field(default_factory=deque)  # (stamp, ticks run)
    warn_until_ns: int = -1
    warn_why: str = ''


class Driver:
    """The engine (and optionally a plant) behind one loop (module docstring).

    Parameters
    ----------
    config : SmootherConfig
        Validated smoother configuration.
    name : str
        Prefix of the diagnostic status names (the node's fully qualified name).
    plant : Plant, optional
        Simulated plant stepped after every tick with the tick's command.
    feedback : mapping, optional
        Plant joint name per axis index for position feedback (``{0: 'trolley'}``).
    hardware_id : str
        ``hardware_id`` of the diagnostic statuses.
    plant_step_s : float, optional
        Largest integrator substep of the plant [s] (default: the plant's own).
    configured : SmootherConfig, optional
        What reconfigures are weighed against in the diagnostics (default ``config``; a node
        passes the configuration it started with, so a lifecycle cycle keeps the weakenings).
    """

    def __init__(self, config: SmootherConfig, *, name: str = 'smoother',
                 plant: Plant | None = None, feedback: dict[int, str] | None = None,
                 hardware_id: str = 'vib_smoother', plant_step_s: float | None = None,
                 configured: SmootherConfig | None = None) -> None:
        load_solvers()  # before the first tick or parameter change could need them
        self.engine = CommandSmoother(config)
        self.configured = config if configured is None else configured
        self.name = name
        self.hardware_id = hardware_id
        self.plant = plant
        self.plant_step_s = plant_step_s
        self.feedback = dict(feedback or {})
        self.x = plant.initial_state() if plant is not None else None
        self.tracker = FrequencyTracker(config.rate_hz, prior_hz=pendulum_hz(
            length_m=config.cable_length_m + config.rigging_offset_m))
        self.last_fault = ''
        self.stats = _Stats()
        self._queue: list[tuple[int, int, int, str, Any]] = []
        self._seq = itertools.count()
        self._period_ns = round(NS_PER_S / config.rate_hz)
        self._next_ns: int | None = None
        self._last_ns: int | None = None
        self._last_out = np.zeros(6)
        self._recovering = False  # after an engine fault, until the output has ramped to zero
        self._last_diag_ns: int | None = None
        self._last_marker: tuple[object, ...] = ()
        self._tick_index = 0
        self._refused = (0, 0)
        self._recent: dict[str, tuple[int, str]] = {}

    @property
    def config(self) -> SmootherConfig:
        """The configuration in force."""
        return self.engine.config

    @property
    def period_ns(self) -> int:
        """Tick period [ns]."""
        return self._period_ns

    # ----------------------------------------------------------------------------- inputs
    def _push(self, stamp_ns: int, kind: str, payload: Any) -> None:
        self._check(kind, payload)
        heapq.heappush(self._queue, (int(stamp_ns), _RANK[kind], next(self._seq), kind, payload))

    def _check(self, kind: str, payload: Any) -> None:
        """Refuse at once what the tick could not apply: an axis or length index out of range,
        a new tick rate (it is fixed when the driver is made).  Values are the engine's to judge
        (it refuses non-finite ones and counts them).

        Raises
        ------
        ValueError
            Naming the input and what is wrong with it.
        """
        if kind in ('position', 'move') and payload[0] not in range(len(AXES)):
            raise ValueError(f'{kind}: axis {payload[0]!r} is not an axis index 0-{len(AXES) - 1}')
        if kind == 'length' and payload[1] not in (0, 1):
            raise ValueError(f'length: index {payload[1]!r} is not 0 (hook cable) or 1 (rigging)')
        if kind == 'config' and payload.rate_hz != self.config.rate_hz:
            raise ValueError(f'reconfigure: rate_hz is fixed at {self.config.rate_hz:g} Hz, got '
                             f'{payload.rate_hz:g}')

    def command(self, stamp_ns: int, vector: Sequence[float]) -> None:
        """An operator command (6-vector, Twist order) received at ``stamp_ns``."""
        self._push(stamp_ns, 'command', tuple(vector))

    def length(self, stamp_ns: int, length_m: float, index: int = 0) -> None:
        """A cable-length measurement [m]; ``index`` 1 is the double pendulum's rigging."""
        self._push(stamp_ns, 'length', (float(length_m), index))

    def position(self, stamp_ns: int, axis: int, position: float) -> None:
        """A measured position of one axis [m or rad] (position feedback)."""
        self._push(stamp_ns, 'position', (axis, float(position)))

    def swing(self, stamp_ns: int, angle_rad: float) -> None:
        """A measured swing angle [rad] (the input of ``tuning: measured``)."""
        self._push(stamp_ns, 'swing', float(angle_rad))

    def move(self, stamp_ns: int, axis: int, value: float, *, absolute: bool = False) -> None:
        """A target move: ``value`` is a displacement (``move_by``) or, with ``absolute``, a
        position (``move_to``); a refusal is counted and reported in diagnostics."""
        self._push(stamp_ns, 'move', (axis, float(value), absolute))

    def refuse_move(self, stamp_ns: int, why: str) -> None:
        """A move message that could not be read (``why``): refused whole, counted and reported
        as the engine's own refusals are."""
        self._push(stamp_ns, 'refused_move', why)

    def reconfigure(self, stamp_ns: int, config: SmootherConfig) -> None:
        """A validated new configuration, in force from the next tick at or after the stamp."""
        self._push(stamp_ns, 'config', config)

    def submit(self, stamp_ns: int, kind: str, payload: Any) -> None:
        """One queued input as (kind, payload) in the form the methods above store it
        (:func:`run_offline`'s events); the e-stop, which acts at once, is :meth:`estop`.

        Raises
        ------
        ValueError
            For an unknown kind, ``estop``, or a payload the tick could not apply
            (:meth:`_check`).
        """
        if kind not in _RANK:
            raise ValueError(f'unknown input kind {kind!r}; valid: {", ".join(ORDER)}')
        self._push(stamp_ns, kind, payload)

    def estop(self, stamp_ns: int, engaged: bool) -> FloatArray:
        """E-stop input, acted on at once; returns the command to send now (zero if engaged)."""
        self._apply_until(stamp_ns)
        self.engine.set_estop(engaged)
        if engaged:
            self._last_out = np.zeros(6)
        return self._last_out.copy()

    def halt(self, halted: bool) -> None:
        """Halt (shaped stop, commands not acted on) or resume; the lifecycle's deactivate."""
        self.engine.set_halt(halted)

    def restart_clock(self) -> None:
        """The caller stopped ticking on purpose once the output had come to rest (an inactive
        node): the next tick starts the grid again, with nothing to catch up.  The drive was
        sent zero and then nothing, so the silence is neither late ticks (caught up, the
        commands received meanwhile stepped the first output by the acceleration limit times
        the silence: 0.3 m/s on a hoist re-activated after 0.7 s) nor a stall."""
        self._next_ns = self._last_ns = None

    def _apply_until(self, now_ns: int) -> None:
        eng = self.engine
        q = self._queue
        while q and q[0][0] <= now_ns:
            stamp, _, _, kind, payload = heapq.heappop(q)
            if kind == 'command':
                eng.set_command(stamp, payload)
            elif kind == 'length':
                if not (self.config.tuning == 'measured' and payload[1] == 0):
                    eng.set_length(stamp, *payload[:1], index=payload[1])
            elif kind == 'position':
                eng.set_position(stamp, *payload)
            elif kind == 'swing':
                self._track(stamp, payload)
            elif kind == 'move':
                axis, value, absolute = payload
                (eng.move_to if absolute else eng.move_by)(axis, value)
            elif kind == 'refused_move':
                eng.refuse_move(payload)
            else:
                eng.reconfigure(payload)
                self.tracker.reset()

    def _track(self, stamp_ns: int, angle: float) -> None:
        """Feed the live estimator; with ``tuning: measured`` its frequency is the length
        channel, as the equivalent pendulum length, through the engine's length guards."""
        shaped = self.config.shaped
        command = float(self._last_out[shaped[0]]) if shaped else 0.0
        estimate = self.tracker.update(stamp_ns, angle, command)
        if estimate is not None and self.config.tuning == 'measured':
            self.engine.set_length(stamp_ns, pendulum_length_m(frequency_hz=estimate)
                                   - self.config.rigging_offset_m)

    # ----------------------------------------------------------------------------- the clock
    def tick(self, now_ns: int) -> Tick:
        """Run every tick due at ``now_ns`` (module docstring) and return the last."""
        st = self.stats
        period = self._period_ns
        if self._next_ns is None or self._last_ns is None:
            self._next_ns = now_ns
            if self.x is not None and self._tick_index == 0:  # the plant's initial state:
                self._feed_plant(now_ns, self.x)  # measured at the first tick
        elif now_ns < self._last_ns:
            st.clock_jumps += 1
            self._warn(now_ns, f'clock jumped back {(self._last_ns - now_ns) / NS_PER_S:.3g} s')
            # stamps of the old time base lie in the new one's future: commands and measurements
            # there are dropped (fresh ones come), a parameter change or a move acts now
            self._queue = [e if e[0] <= now_ns else (now_ns, *e[1:]) for e in self._queue
                           if e[0] <= now_ns or e[3] in KEPT_ACROSS_JUMPS]
            heapq.heapify(self._queue)
            self.engine.rebase(now_ns)
            self._next_ns = now_ns
        elif now_ns - self._last_ns > self.config.drive_timeout_s * NS_PER_S:
            st.stalls += 1
            moves = ', '.join(self.engine.moving_axes())
            self._warn(now_ns, f'stalled {(now_ns - self._last_ns) / NS_PER_S:.3g} s, longer than '
                       f'the drive watchdog: output restarted from zero'
                       + (f', moves on {moves} cancelled' if moves else ''))
            self.engine.restart_from_zero()
            self._last_out = np.zeros(6)
            self._next_ns = now_ns
        first = self._next_ns
        due = max(1, 1 + (now_ns - first) // period)
        st.late_ticks += due - 1
        plant = None
        slotted = []
        for k in range(due):
            t = now_ns - (due - 1 - k) * period
            out = self._engine_tick(t)
            slotted.append((first + k * period, out))
            if self.plant is not None and self.x is not None:
                self.x = plant_step(self.plant, self._tick_index / self.config.rate_hz, self.x,
                                    out, period / NS_PER_S, max_step_s=self.plant_step_s)
                self._feed_plant(t + period, self.x)
                plant = PlantSample(t + period, self.x)
            self._tick_index += 1
        self._next_ns += due * period
        self._last_ns = now_ns
        st.calls.append((now_ns, due))
        while st.calls and st.calls[0][0] < now_ns - RATE_WINDOW_S * NS_PER_S:
            st.calls.popleft()
        on_slot = due == 1 and first == now_ns
        return Tick(now_ns, out, self.engine.stop_distances(), plant, self._diagnostics(now_ns),
                    due, () if on_slot else tuple(slotted))

    def _engine_tick(self, t: int) -> FloatArray:
        """The inputs due and the engine's tick; after a fault in either, the last output ramped
        to zero at the acceleration limit, whatever the engine says meanwhile, and the engine
        restarted from zero once the output is there (its own state had not seen the ramp:
        following it again would step)."""
        try:
            self._apply_until(t)
            out = self.engine.tick(t)
        except Exception as err:  # the tick must never die: ramp to zero, never step or hold
            self.stats.faults += 1
            self.last_fault = f'{type(err).__name__}: {err}'
            self._recovering = True
        if self._recovering:
            if not self._last_out.any():
                self.engine.restart_from_zero()
                self._recovering = False
                return self._last_out.copy()
            cfg = self.config
            step = np.asarray(cfg.max_acceleration) / cfg.rate_hz
            out = self._last_out - np.clip(self._last_out, -step, step)
        self._last_out = out
        return out

    def _feed_plant(self, stamp_ns: int, x: FloatArray) -> None:
        plant = self.plant
        if plant is None:
            return
        length = plant.cable_length(x)
        if length is not None:
            self.length(stamp_ns, length)
        if self.feedback:
            joints = plant.joints(x, self._last_out)
            for axis, joint in self.feedback.items():
                if joint in joints:
                    self.position(stamp_ns, axis, joints[joint][0])
        if self.config.tuning == 'measured':
            swing = plant.joints(x, self._last_out).get('swing_x')
            if swing is not None:
                self.swing(stamp_ns, swing[0])

    def note(self, now_ns: int, why: str) -> None:
        """Report an event of the caller's (a restart) at WARN for ``EVENT_WARN_S``."""
        self._warn(now_ns, why)

    def _warn(self, now_ns: int, why: str) -> None:
        self.stats.warn_until_ns = now_ns + round(EVENT_WARN_S * NS_PER_S)
        self.stats.warn_why = why

    # ----------------------------------------------------------------------------- reports
    def rates(self) -> tuple[float, float]:
        """Measured call rate [Hz] and the fraction of late ticks over the last window."""
        calls = self.stats.calls
        if len(calls) < 2:
            return self.config.rate_hz, 0.0
        span = (calls[-1][0] - calls[0][0]) / NS_PER_S
        n_calls = len(calls) - 1
        ticks = sum(d for _, d in itertools.islice(calls, 1, None))
        late = ticks - n_calls
        return (n_calls / span if span > 0.0 else self.config.rate_hz,
                late / ticks if ticks else 0.0)

    def diagnostics(self, now_ns: int, conditions: Sequence[tuple[int, str]] = ()
                    ) -> list[Entry]:
        """The diagnostic statuses now (built on demand, never on the tick path); ``conditions``
        are the caller's own (level, why) findings, such as a second publisher."""
        st = self.stats
        status = self.engine.status()
        found = list(conditions)
        rate, late = self.rates()
        window = ((st.calls[-1][0] - st.calls[0][0]) / NS_PER_S) if len(st.calls) > 1 else 0.0
        if window >= 0.5 * RATE_WINDOW_S and (rate < RATE_WARN * self.config.rate_hz
                                              or late > LATE_WARN):
            found.append((WARN, f'overloaded: tick rate {rate:.4g} Hz of '
                          f'{self.config.rate_hz:g} Hz, {100 * late:.2g} % late ticks over '
                          f'{window:.0f} s'))
        refused = (status.refused_lengths, status.refused_moves)
        if refused != self._refused:
            if refused[0] > self._refused[0]:
                self._recent['lengths'] = (now_ns, f'refused {refused[0] - self._refused[0]} '
                                           'cable length(s): non-finite or outside '
                                           f'[{self.config.min_length_m:g}, '
                                           f'{self.config.max_length_m:g}] m')
            if refused[1] > self._refused[1]:
                self._recent['moves'] = (now_ns, status.last_refusal)
            self._refused = refused
        if now_ns < st.warn_until_ns:  # kept from the event's own time, not from this report
            self._recent['event'] = (st.warn_until_ns - round(EVENT_WARN_S * NS_PER_S),
                                     st.warn_why)
        for key, (since, why) in list(self._recent.items()):
            if 0 <= now_ns - since <= EVENT_WARN_S * NS_PER_S:
                found.append((WARN, why))
            else:
                del self._recent[key]
        weaker = [] if self.config is self.configured else [
            f'{name} ({why})' for name, why in weakened(self.configured, self.config)
            if name not in SHAPING_OFF]  # (those have their own status)
        if weaker:
            found.append((WARN, f'weaker than configured: {", ".join(weaker)}'))
        if st.faults:
            found.append((ERROR, f'engine fault, output ramped to zero: {self.last_fault}'))
        extra = self.tracker.report() if self.config.tuning == 'measured' else {}
        return entries(status, self.name, hardware_id=self.hardware_id,
                       counters={'ticks': self._tick_index, 'late_ticks': st.late_ticks,
                                 'clock_jumps': st.clock_jumps,
                                 'stalls': st.stalls, 'faults': st.faults},
                       conditions=found, rate=(rate, self.config.rate_hz, window), extra=extra)

    def _diagnostics(self, now_ns: int) -> list[Entry] | None:
        """Diagnostics when due: every ``DIAGNOSTICS_PERIOD_S``, and on a change of state at most
        every ``DIAGNOSTICS_MIN_GAP_S`` (a 1 kHz length stream never floods /diagnostics)."""
        last = self._last_diag_ns
        elapsed = (now_ns - last) / NS_PER_S if last is not None and now_ns >= last else None
        if elapsed is not None and elapsed < DIAGNOSTICS_MIN_GAP_S:
            return None  # (the marker is not even looked at: most ticks end here)
        marker = self.engine.state_marker
        if elapsed is not None and elapsed < DIAGNOSTICS_PERIOD_S and marker == self._last_marker:
            return None
        self._last_marker = marker
        self._last_diag_ns = now_ns
        return self.diagnostics(now_ns)


def offline_end_ns(last_input_ns: int, config: SmootherConfig) -> int:
    """Where an offline run over inputs ending at ``last_input_ns`` stops ticking: the longest
    admissible kernel and ``OFFLINE_TAIL_S`` later (replay and filter alike)."""
    return last_input_ns + round((config.settle_s() + OFFLINE_TAIL_S) * NS_PER_S)


def run_offline(driver: Driver, events: Iterable[tuple[int, str, Any]], *, start_ns: int,
                end_ns: int, on_tick: Callable[[Tick], None],
                on_input: Callable[[int, str, Any], None] | None = None,
                progress: Callable[[float], None] | None = None,
                until: Callable[[], int] | None = None) -> int:
    """Drive ``driver`` over time-ordered input ``events`` on exact ticks from ``start_ns``.

    ``events`` yields ``(stamp_ns, kind, payload)`` with kinds ``command`` (6-vector), ``length``
    (``(value, index)``), ``position`` (``(axis, value)``), ``swing``, ``move``
    (``(axis, value, absolute)``) and ``estop`` (bool); each is given to the driver just before
    the first tick at or after its stamp (the driver orders equal stamps).  ``on_input`` sees every
    input as applied (replay copies them to its output) and an e-stop's immediate zero is passed to
    ``on_tick`` as a tick of its own.  Once ``events`` is exhausted, ticking also ends past
    ``until()``, asked once then (the end the input itself gives, when ``end_ns`` comes from
    metadata that may overstate it).  Returns the number of ticks run.
    """
    period = driver.period_ns
    n_ticks = (end_ns - start_ns) // period + 1
    it = iter(events)
    nxt = next(it, None)
    report_every = max(1, n_ticks // 200)
    ran = n_ticks
    stop_ns: int | None = None
    for k in range(n_ticks):
        now = start_ns + k * period
        if nxt is None and until is not None:
            stop_ns = until() if stop_ns is None else stop_ns
            if now > stop_ns:
                ran = k
                break
        while nxt is not None and nxt[0] <= now:
            stamp, kind, payload = nxt
            if on_input is not None:
                on_input(stamp, kind, payload)
            if kind == 'estop':
                zero = driver.estop(stamp, bool(payload))
                on_tick(Tick(stamp, zero, np.zeros(6), ticks=0))
            else:
                driver.submit(stamp, kind, payload)
            nxt = next(it, None)
        on_tick(driver.tick(now))
        if progress is not None and k % report_every == 0:
            progress(k / n_ticks)
    if progress is not None:
        progress(1.0)
    return ran


def run_commands(driver: Driver, commands: FloatArray, *, start_ns: int = 0) -> Trace:
    """One operator command (6,) per tick through the driver and its plant: the closed loop of
    the tests and benchmarks.  Returns the states, the commands that reached the drive and the
    swing measure, sampled at every tick (the last command row is zero)."""
    plant = driver.plant
    if plant is None or driver.x is None:
        msg = 'run_commands needs a driver with a plant'
        raise ValueError(msg)
    period = driver.period_ns
    n = len(commands)
    xs = np.empty((n + 1, driver.x.size))
    sent = np.zeros((n + 1, 6))
    xs[0] = driver.x
    for k in range(n):
        stamp = start_ns + k * period
        driver.command(stamp, commands[k])
        sent[k] = driver.tick(stamp).command
        xs[k + 1] = driver.x
    t = np.arange(n + 1) * (period / NS_PER_S)
    return Trace(t, xs, sent, np.array([plant.swing(x) for x in xs]))


def full_speed_move(axis: int, speed: float, move_s: float, rest_s: float, rate_hz: float
                    ) -> FloatArray:
    """Operator commands (n, 6): full speed on one axis for ``move_s``, then zero for ``rest_s``."""
    n_move, n_rest = int(move_s * rate_hz), int(rest_s * rate_hz)
    cmd = np.zeros((n_move + n_rest, 6))
    cmd[:n_move, axis] = speed
    return cmd
