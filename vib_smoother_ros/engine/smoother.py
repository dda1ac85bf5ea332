r"""The command smoother: the ROS-free engine that every runner drives through one loop.

Fed timestamped operator commands (Twist layout: linear x y z, angular x y z), cable lengths and
positions, it produces at every tick the command for the drive.  Time is integer nanoseconds at
every boundary; the object reads no clock and never logs (it counts, and reports in
:meth:`status`).  :class:`~vib_smoother_ros.engine.driver.Driver` is what calls it; nothing else
should.

Per tick, per axis (docs/theory.md 4):

1. the held command: the latest operator command stamped at or before the tick (zero on a
   command timeout, a halt or a soft-limit hold; a target move's profile while the operator's
   command on that axis is zero) -> deadband -> speed clamp -> acceleration slew: the *limited
   input* :math:`u`;
2. with ``conserve_distance``, a correction :math:`c` that pays back the travel live retunes
   added or lost (within the speed headroom and the acceleration budget left by :math:`u`);
3. :math:`w = u + c` is scattered through the kernel in force (:mod:`.streaming`): the shaped
   value :math:`y`;
4. the published command: :math:`y` clamped to the speed limit and slewed at 1.1 x the
   acceleration limit (neither acts with one kernel in force: a unity-gain non-negative kernel
   keeps :math:`y` inside both).

* **Timeout**: no command for ``command_timeout_s`` -> the held command becomes zero and goes
  *through* the shaper (a shaped stop, never a velocity step).
* **E-stop**: the output is zero at once, all history is flushed, and the latch holds until a
  release followed by a command of all zeros; commands meanwhile are ignored and counted.
* **Retune**: lengths, shaper, damping or mode may change at any tick; later increments use the
  new kernel, earlier ones finish with theirs, so the output never steps and reaches the input
  exactly.
* **Look-ahead** (``hoist_axis``): while the hoist moves and a measured length is live, each
  increment of a pendulum-tuned axis leaves with the kernel warped along the cable's course its
  command predicts
  (:mod:`~vib_smoother_ros.shaping.lookahead`, docs/theory.md 4.6).
* **Stop prediction**: per axis, the distance the drive still travels if the command went to zero
  now, exact from the pending moments of the pipelines (:meth:`_stop_distance`).
* **Distance**: ``distance_shift`` is the travel error a release now would leave against the
  limited input's integral: what the correction has not yet paid back.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np

from vib_smoother_ros.engine.config import BY_NAME
from vib_smoother_ros.engine.moves import MoveError, trapezoid
from vib_smoother_ros.engine.streaming import Pipeline
from vib_smoother_ros.shaping.discretize import fir_taps
from vib_smoother_ros.shaping.lookahead import (
    WARPED_TUNINGS,
    Swing,
    hoist_course,
    replan,
    slewed,
    swing_solution,
    warm_up,
    warp_taps,
)
from vib_smoother_ros.types import AXES, NS_PER_S, G

if TYPE_CHECKING:
    from collections.abc import Sequence

    from vib_smoother_ros.engine.config import AxisTuning, SmootherConfig
    from vib_smoother_ros.shaping.kernels import Kernel
    from vib_smoother_ros.types import FloatArray

ARRIVE: Final = 1.0 + 1e-9  # a slew within this factor of the limit arrives exactly
OUTPUT_SLEW_MARGIN: Final = 1.1  # output change per tick at most this times the acceleration limit
CORRECTION_TIME_S: Final = 0.5  # the distance correction pays back its debt with this time constant
CORRECTION_DONE: Final = 1e-4  # debt [m or rad] below which the correction ends (at zero, slewed)
MOVE_RETRIES: Final = 5  # closed-loop corrections of a move_to before it is reported failed
REST_S: Final = 0.5  # an axis at rest this long re-reads its position offset
RETUNE_STEP: Final = 0.005  # a slewing design starts a new pipeline per 0.5 % of frequency ...
RETUNE_SETTLE_S: Final = 0.2  # ... or once it has held still this long
REPLAN_M: Final = 1e-3  # the look-ahead re-places what is pending once its course is this far off
DRIFT_REPLAN_S: Final = 0.05  # ... but for a drift alone (the lever held) at most this often


def _same_design(old: Kernel, new: Kernel) -> bool:
    """True when ``new`` differs from ``old`` at most in its frequency (a length retune)."""
    return (old.name == new.name and len(old.factors) == len(new.factors)
            and old.damping_ratio == new.damping_ratio)


def _corrects(config: SmootherConfig, axis: int) -> bool:
    """Whether the distance correction acts on ``axis`` under ``config`` (a shaped axis, not in
    bypass, with ``conserve_distance``)."""
    return config.conserve_distance and config.mode != 'bypass' and axis in config.shaped


def _ramp_moment(w: float, step: float) -> float:
    r""":math:`\sum_k k\,\delta_k` of the ramp :math:`w \to 0` in decrements of at most ``step``."""
    if w == 0.0:
        return 0.0
    a = abs(w)
    k = math.ceil(a / step - 1e-12)
    last = a - (k - 1) * step
    return math.copysign(step * k * (k - 1) / 2.0 + k * last, w)


@dataclass(frozen=True, slots=True)
class AxisStatus:
    """What one axis is doing (units: seconds, Hz, metres or radians (per second))."""

    axis: str
    mode: str  # 'shaping', 'bypass' (configured) or 'pass-through' (axis not shaped)
    shaper: str
    frequency_hz: float
    damping_ratio: float
    delay_s: float  # mean delay the kernel in force adds
    duration_s: float  # time to settle after the input holds still
    length_m: float  # length the design uses (after guarding and slewing)
    length_age_s: float  # age of the last accepted length measurement (inf: none yet)
    fallback: bool  # stale length: robust design in force
    limiting: bool  # the operator command was clamped or slewed this tick
    distance_shift: float  # travel error a release now would leave, uncorrected [m or rad]
    stop_distance: float  # travel still to come if the command went to zero now [m or rad]
    correction: float  # distance correction in the command now [m/s or rad/s]
    position: float  # measured position (nan without position feedback) [m or rad]
    stop_position: float  # predicted absolute stop position (nan without feedback)
    distance_to_go: float  # of the active target move (0 without one) [m or rad]
    holding: bool  # a soft limit holds the command toward it
    look_ahead: bool  # increments leave warped along the hoist's predicted course


@dataclass(frozen=True, slots=True)
class EngineStatus:
    """Status of the whole engine at one tick."""

    axes: tuple[AxisStatus, ...]
    timed_out: bool
    latched: bool
    release_pending: bool
    halted: bool
    idle: bool
    refused_commands: int  # non-finite or wrong shape
    refused_stamps: int  # timestamps going backwards
    refused_lengths: int  # non-finite, non-positive or out of range
    refused_moves: int  # infeasible target moves
    ignored_while_latched: int
    output_clamped: int  # ticks where the shaped value exceeded the speed limit (published clamped)
    output_slewed: int  # ticks where the published change was held to 1.1 x the accel limit
    length_param_ignored: bool  # cable_length_m was set while a length stream is live
    last_refusal: str  # why the last move was refused ('' if none)
    unshaped: tuple[str, ...]  # shaped axes configured to run without a shaper (bypass, none)


class _Axis:
    __slots__ = ('c', 'delay', 'err', 'hold', 'kernel', 'limiting', 'move', 'move_end',
                 'move_target', 'offset', 'out', 'pending', 'pending_since', 'pipelines', 'plan',
                 'plan_hoist', 'plan_swing', 'plan_t0', 'pos', 'pos_ns', 'rest_ticks', 'retries',
                 'shift', 'stop', 'u', 'w', 'waived', 'x_cmd', 'y')

    def __init__(self) -> None:
        self.u = 0.0  # limited input [unit/s]
        self.c = 0.0  # distance correction [unit/s]
        self.w = 0.0  # kernel input u + c
        self.y = 0.0  # shaped value: sum of every increment delivered so far (never altered)
        self.out = 0.0  # published command: y within the speed limit, slewed at 1.1 x accel
        self.pipelines: list[Pipeline] = []
        self.kernel: Kernel | None = None
        self.delay = 0.0  # [s]
        self.err = 0.0  # integral of (out - u) dt so far [unit]
        self.shift = 0.0  # travel error of a release now (distance_shift) [unit]
        self.waived = 0.0  # what kernels taking over this move forgave, till it rests [unit]
        self.stop = 0.0  # stop distance [unit]
        self.limiting = False
        self.hold = 0.0  # the side (+1 or -1) whose soft limit holds the command; 0: none
        self.move: deque[float] = deque()  # remaining velocity samples of a target move
        self.move_target = math.nan  # absolute target of a move_to (nan for move_by)
        self.move_end = 0.0  # input distance the move still has to cover [unit]
        self.retries = 0
        self.x_cmd = 0.0  # integral of the published command [unit]
        self.pos = math.nan  # last measured position
        self.pos_ns = -1
        self.offset = math.nan  # measured position minus x_cmd, read at rest
        self.rest_ticks = 0
        self.pending: Kernel | None = None  # a retune waiting to hold still (see _retune_due)
        self.pending_since = 0
        # look-ahead: the course [m] what is pending was placed along, from tick plan_t0 on,
        # the hoist's (velocity, target, accel) it was predicted from (None: still), its swing
        self.plan = np.zeros(0)
        self.plan_t0 = 0
        self.plan_hoist: tuple[float, float, float] | None = None
        self.plan_swing: Swing | None = None

    def forgive(self, part: float | None = None) -> None:
        """Drop the distance debt (``shift``), or ``part`` of it: nothing will pay it back."""
        part = self.shift if part is None else part
        self.err -= part
        self.shift -= part


class CommandSmoother:
    """Causal, per-axis command smoother with live bumpless retune (module docstring).

    Parameters
    ----------
    config : SmootherConfig
        Validated configuration.
    """

    def __init__(self, config: SmootherConfig) -> None:
        self._axes = [_Axis() for _ in AXES]
        self._pending: deque[tuple[int, tuple[float, ...]]] = deque()
        self._command: tuple[float, ...] = (0.0,) * 6
        self._last_cmd_ns: int | None = None
        self._tick = 0
        self._latched = False
        self._release_pending = False
        self._timed_out = True
        self._halted = False
        self._counts = {'refused_commands': 0, 'refused_stamps': 0, 'refused_lengths': 0,
                        'refused_moves': 0, 'ignored_while_latched': 0, 'output_clamped': 0,
                        'output_slewed': 0}
        self._last_refusal = ''
        self._measured: list[float | None] = [None, None]
        self._measured_ns: list[int | None] = [None, None]
        self._length_param_ignored = False
        self._now_ns = 0
        self._kernel_cache: dict[tuple[object, ...], Kernel] = {}
        self._last_design: tuple[object, dict[int, Kernel]] = (None, {})  # per-tick memo
        self._course: tuple[float, float, float] | None = None  # hoist (v, target, accel) now
        self._look = False  # the look-ahead acts this tick (configured, a length measured, fresh)
        self._design_taps: dict[tuple[object, ...], tuple[FloatArray, float]] = {}
        # the last warp: its design taps (compared by identity), its course's key, the taps
        self._warp_memo: tuple[object, object, FloatArray] = (None, None, np.ones(1))
        self.config = config
        self._lengths = [config.cable_length_m, config.second_length_m]
        self.reconfigure(config)

    # ----------------------------------------------------------------------------- inputs
    def set_command(self, stamp_ns: int, command: Sequence[float]) -> bool:
        """Queue an operator command (6 components); False if refused (and counted)."""
        try:
            cmd = tuple(map(float, command))
        except (TypeError, ValueError):
            cmd = ()
        if len(cmd) != 6 or not all(map(math.isfinite, cmd)):
            self._counts['refused_commands'] += 1
            return False
        last = self._pending[-1][0] if self._pending else self._last_cmd_ns
        if last is not None and stamp_ns < last:
            self._counts['refused_stamps'] += 1
            return False
        if self._latched:
            if not (self._release_pending and not any(cmd)):
                self._counts['ignored_while_latched'] += 1
                return False
            self._latched = self._release_pending = False
        self._pending.append((int(stamp_ns), cmd))
        return True

    def set_length(self, stamp_ns: int, length_m: float, *, index: int = 0) -> bool:
        """Accept a cable-length measurement [m] (``index`` 1: the double pendulum's rigging)."""
        lo, hi = self._length_range(index)
        last = self._measured_ns[index]
        if not (math.isfinite(length_m) and lo <= length_m <= hi) or (
                last is not None and stamp_ns < last):
            self._counts['refused_lengths'] += 1
            return False
        self._measured[index] = float(length_m)
        self._measured_ns[index] = int(stamp_ns)
        return True

    def set_position(self, stamp_ns: int, axis: int, position: float) -> bool:
        """Accept a measured position of one axis [m or rad] (position feedback)."""
        ax = self._axes[axis]
        if not math.isfinite(position) or stamp_ns < ax.pos_ns:
            return False
        ax.pos, ax.pos_ns = float(position), int(stamp_ns)
        if math.isnan(ax.offset) or ax.rest_ticks * self._dt >= REST_S:
            ax.offset = ax.pos - ax.x_cmd
        return True

    def _length_range(self, index: int) -> tuple[float, float]:
        """Plausible range [m] of the hook cable (0) or of the rigging (1, the parameter's range)."""
        if index == 0:
            return self.config.min_length_m, self.config.max_length_m
        spec = BY_NAME['second_length_m']
        return float(spec.lo or 0.0), float(spec.hi or math.inf)

    def set_estop(self, engaged: bool) -> None:
        """E-stop input: True zeroes the output at once and latches; False arms the release.

        The latch opens on the next command whose components are all zero.
        """
        if engaged:
            self._latched = True
            self._release_pending = False
            self._pending.clear()
            self._command = (0.0,) * 6
            for ax in self._axes:
                self._zero(ax)
        elif self._latched:
            self._release_pending = True

    def set_halt(self, halted: bool) -> None:
        """Halt (lifecycle deactivate): the held command becomes zero, a shaped stop, until
        released; commands queued meanwhile are kept but not acted on."""
        self._halted = halted
        if halted:
            for ax in self._axes:
                self._cancel_move(ax)

    def _zero(self, ax: _Axis) -> None:
        ax.pipelines.clear()
        ax.kernel = None
        ax.delay = 0.0
        ax.u = ax.c = ax.w = ax.y = ax.out = ax.err = ax.shift = ax.stop = ax.hold = ax.waived = 0.0
        self._cancel_move(ax)

    def restart_from_zero(self) -> None:
        """After a stall longer than the command timeout the drive has stopped on its own: the
        output restarts from zero and the next command ramps up within the limits."""
        for ax in self._axes:
            self._zero(ax)
        self._last_cmd_ns = None

    def rebase(self, now_ns: int) -> None:
        """The clock jumped backwards: forget every stamp (the held command times out into a
        shaped stop) and restart the length ages at ``now_ns``; values are kept."""
        self._pending.clear()
        self._last_cmd_ns = None
        self._measured_ns = [None if m is None else now_ns for m in self._measured]
        for ax in self._axes:
            ax.pos_ns = -1 if math.isnan(ax.pos) else now_ns
        self._now_ns = now_ns

    def reconfigure(self, config: SmootherConfig) -> None:
        """Apply a new configuration, bumplessly; takes effect at the next tick."""
        if config.rate_hz != self.config.rate_hz:
            msg = 'rate_hz cannot change at run time'
            raise ValueError(msg)
        old = self.config
        self.config = config
        self._kernel_cache.clear()
        self._design_taps.clear()
        self._last_design = (None, {})
        self._dt = 1.0 / config.rate_hz
        self._limits = [(config.deadband[i], config.max_velocity[i],
                         config.max_acceleration[i] * self._dt) for i in range(6)]
        self._hoist = AXES.index(config.hoist_axis) if config.hoist_axis else -1
        self._warpable = frozenset(
            axis for axis, tuning in zip(config.shaped, config.tunings, strict=True)
            if self._hoist >= 0 and tuning.name in WARPED_TUNINGS and config.lead_time_s == 0.0)
        if config.hoist_axis:  # at construction: a live change of tuning may start the warp
            warm_up()
        for k, configured in enumerate((config.cable_length_m, config.second_length_m)):
            m = self._measured[k]
            lo, hi = self._length_range(k)
            if m is not None and not lo <= m <= hi:  # outside a narrowed range: forget it
                self._measured[k] = self._measured_ns[k] = None
            if self._measured[k] is None:  # the parameter stands in until a measurement arrives
                self._lengths[k] = configured
        if old is not config and config.cable_length_m != old.cable_length_m:
            self._length_param_ignored = self.length_live
        for i, ax in enumerate(self._axes):  # a debt run up while nothing paid it back is
            if _corrects(config, i) and not _corrects(old, i):  # forgiven, not paid now: the
                ax.forgive()  # crane would move on a zero command (README, Positioning)

    # ----------------------------------------------------------------------------- moves
    def move_by(self, axis: int, distance: float) -> str:
        """Start a target move of ``distance`` [m or rad] on one axis from where it would stop
        now (through the kernel on a shaped axis, within the limits on a pass-through one);
        returns '' or the reason it is refused (counted)."""
        return self._start_move(axis, distance, math.nan)

    def move_to(self, axis: int, target: float) -> str:
        """Start a move to an absolute ``target`` (needs position feedback); '' or the reason."""
        ax = self._axes[axis]
        if math.isnan(ax.offset):
            return self._refuse(f'move_to on {AXES[axis]} needs position feedback')
        if not math.isfinite(target):
            return self._refuse(f'move_to target {target!r} on {AXES[axis]} is not finite')
        ax.retries = 0
        return self._start_move(axis, target - self._stop_position(ax), target)

    def refuse_move(self, why: str) -> str:
        """Count a move refused before it reached the engine (a malformed message)."""
        return self._refuse(why)

    def _refuse(self, why: str) -> str:
        self._counts['refused_moves'] += 1
        self._last_refusal = why
        return why

    def _start_move(self, axis: int, distance: float, target: float) -> str:
        cfg = self.config
        ax = self._axes[axis]
        name = AXES[axis]
        if self._latched or self._halted:
            return self._refuse(f'move on {name} refused: e-stop latched or halted')
        if not math.isfinite(distance):
            return self._refuse(f'move distance {distance!r} on {name} is not finite')
        limits = cfg.travel_limits[axis]
        if limits is not None and not math.isnan(ax.offset):
            end = self._stop_position(ax) + distance
            if not limits[0] + cfg.soft_limit_margin <= end <= limits[1] - cfg.soft_limit_margin:
                return self._refuse(f'move to {end:.6g} on {name} is beyond its soft limits '
                                    f'{limits[0]:g}:{limits[1]:g}')
        elif limits is not None and abs(distance) > limits[1] - limits[0]:
            return self._refuse(f'move of {distance:.6g} on {name} is larger than its '
                                f'configured travel {limits[1] - limits[0]:.6g}')
        _, vmax, step = self._limits[axis]
        try:
            profile = trapezoid(distance, vmax, step / self._dt, self._dt, start=ax.u)
        except MoveError as err:
            return self._refuse(f'move on {name}: {err}')
        ax.move = deque(profile)
        ax.move_target = target
        ax.move_end = distance
        return ''

    def _cancel_move(self, ax: _Axis) -> None:
        ax.move.clear()
        ax.move_target = math.nan
        ax.move_end = 0.0

    def _stop_position(self, ax: _Axis) -> float:
        return ax.x_cmd + ax.offset + ax.stop - ax.out * self._dt

    # ----------------------------------------------------------------------------- the tick
    def tick(self, now_ns: int) -> FloatArray:
        """Advance one tick to ``now_ns`` and return the 6-vector for the drive."""
        cfg = self.config
        self._now_ns = now_ns
        while self._pending and self._pending[0][0] <= now_ns:
            self._last_cmd_ns, self._command = self._pending.popleft()
        was_timed_out = self._timed_out
        self._timed_out = self._last_cmd_ns is None or (
            now_ns - self._last_cmd_ns > cfg.command_timeout_s * NS_PER_S)
        if self._latched:
            return np.zeros(6)
        self._slew_lengths()
        kernels = self._kernels()
        self._look = bool(self._warpable) and self.length_live
        self._course = self._hoist_course() if self._look else None
        t = self._tick
        stopping = self._timed_out or self._halted
        out = [0.0] * 6
        for i, ax in enumerate(self._axes):
            if self._timed_out and not was_timed_out:
                self._cancel_move(ax)
            out[i] = self._axis_tick(i, ax, kernels.get(i), t, stopping)
            if stopping and not ax.move_end:  # a lost operator or a halt forgives the debt,
                ax.forgive()  # and what the stop adds: no correction when commands come back
                # (a target move is a command of its own, kept to its end)
        self._tick += 1
        return np.array(out)

    def _axis_tick(self, i: int, ax: _Axis, kernel: Kernel | None, t: int, stopping: bool
                   ) -> float:
        cfg = self.config
        dt = self._dt
        deadband, vmax, amax = self._limits[i]
        target = 0.0 if stopping else self._command[i]
        if -deadband <= target <= deadband:
            target = 0.0
        operator = target
        if target != 0.0 and (ax.move or ax.move_end or not math.isnan(ax.move_target)):
            # the operator pre-empts a move, through the shaper, for as long as it is under way:
            # still playing, on its way to rest, or waiting to correct a move_to in closed loop
            # (pushed after the profile had played, the closed loop later drove the axis back
            # over the operator's 4 m on a zero command)
            self._cancel_move(ax)
        elif ax.move:
            target = ax.move.popleft()
        held, ax.hold = ax.hold, 0.0
        warp = self._look and i in self._warpable
        limits = cfg.travel_limits[i]
        if limits is not None and not math.isnan(ax.offset) and target != 0.0 and (
                held * operator > 0.0 or self._beyond_limit(ax, limits, target, vmax, amax)):
            # a hold lasts while the operator's command points at the limit: released as soon
            # as the stop fitted again, it chattered at 25 Hz where a debt paid back moved the
            # stop away (a move sent after a hold is judged on its own)
            ax.hold = math.copysign(1.0, target)
            target = 0.0
            self._cancel_move(ax)
        if (target == 0.0 and ax.u == 0.0 and ax.c == 0.0 and ax.y == 0.0 and ax.out == 0.0
                and not ax.move and (abs(ax.shift) <= CORRECTION_DONE or not _corrects(cfg, i))
                and (not ax.pipelines or (len(ax.pipelines) == 1 and ax.pipelines[0].idle(t)))):
            # at rest and staying there: nothing to scatter (the common case for most axes)
            ax.limiting = False
            ax.stop = 0.0
            ax.rest_ticks += 1
            ax.move_end = ax.waived = 0.0  # a target move ends at rest, and so does a waiver
            if kernel is not None and (kernel is not ax.kernel or warp != (
                    bool(ax.pipelines) and ax.pipelines[-1].warped)):
                self._retune(ax, kernel, 0.0, warp)
            elif kernel is None and ax.kernel is not None:
                ax.pipelines.clear()
                ax.kernel = None
                ax.delay = 0.0
            self._closed_loop_move(i, ax)
            return 0.0
        ax.rest_ticks = 0
        unshaped = ax.delay == 0.0 and ax.y != 0.0  # moving with no kernel's delay
        if stopping and not ax.move_end and not warp:
            # a stop on the engine's own account (a lost operator, a halt) ends with the kernel
            # it began with: another one would lengthen it by the change of delay x the speed,
            # with nothing to pay that back (shaping switched on during such a stop left the
            # axis 2.3 m past a soft limit, the stale-length fallback taking over 2.6 m); the
            # new kernel takes over at rest.  (The look-ahead's kernel follows the hoist's
            # course, which the stop predicted.)
            kernel = ax.kernel
        elif (kernel is not None and kernel is not ax.kernel and not warp
              and self._part_past_limit(ax, limits, moved := (kernel.delay_s - ax.delay) * ax.w,
                                        moved)):
            # a kernel that would move the stop past a soft limit (its change of delay x the
            # speed: a longer cable or shaper, shaping switched on; or a much shorter one, whose
            # stop comes back behind the axis) takes over at rest, or once its stop fits: taking
            # over at speed, it carried the axis up to 5 m past the limit before the correction
            # brought it back
            kernel = ax.kernel
        if ax.c != 0.0 and stopping and not ax.move_end:
            # a lost operator or a halt forgives the debt, and the correction paying it goes
            # with it: folded into the input (w unchanged, no step), it ramps to zero with the
            # rest.  Left alone it stayed frozen while the input used the whole acceleration
            # budget, then the kernel played it out: the debt paid, and more, backwards.
            ax.u, ax.c = ax.u + ax.c, 0.0
        clamped = vmax if target > vmax else -vmax if target < -vmax else target
        want = clamped - ax.u
        if -amax * ARRIVE <= want <= amax * ARRIVE:  # arrived (to rounding of the limit)
            step = want
            ax.u = clamped
        else:
            step = amax if want > 0.0 else -amax
            ax.u += step
        ax.limiting = clamped != target or step != want
        c = self._correction(ax, kernel, limits, vmax, amax - abs(step),
                             stopping and not ax.move_end) if (
            ax.c != 0.0 or (cfg.conserve_distance and abs(ax.shift) > CORRECTION_DONE)
        ) else 0.0
        w = ax.u + c
        d = w - ax.w
        ax.c, ax.w = c, w
        entering = False
        before, delayed = ax.shift, ax.delay > 0.0
        if kernel is None:  # pass-through or bypass: limits only
            ax.pipelines.clear()
            ax.kernel = None
            ax.delay = 0.0
            ax.y = ax.w
        elif (d == 0.0 and kernel is ax.kernel and ax.y == ax.w and ax.out == ax.y
              and len(ax.pipelines) == 1 and ax.pipelines[0].idle(t)):
            pass  # holding still at a steady command: nothing is on its way
        else:
            self._shape(ax, kernel, d, t, warp)
            entering = unshaped and ax.delay > 0.0 and not ax.move_end  # a kernel takes over
        if not math.isfinite(ax.y):  # no input makes one, but NaN would pass the speed clamp
            raise FloatingPointError(f'the shaped value on {AXES[i]} is not finite')
        ax.out = self._publishable(ax.y, ax.out, vmax, OUTPUT_SLEW_MARGIN * amax)
        ax.err += (ax.out - ax.u) * dt
        ax.x_cmd += ax.out * dt
        self._account(ax, amax)
        if entering:
            # the operator's move began unshaped (bypass, shaper none, the axis not shaped), so
            # the kernel's delay x the speed in flight, which its stop now adds, is a debt run up
            # while nothing shaped: forgiven (README, Positioning).  Paid, it slowed a held
            # 1.0 m/s to 0.31 m/s for seconds after a switch from bypass to shaping.  Not a
            # target move's (kept to its end), nor what was owed before, nor the correction's
            # share of the speed (paying that debt, it would forgive itself: 1 m off), nor the
            # part that leaves the stop past a soft limit: paid back, it brings the stop inside
            # (forgiven, it carried the axis 1.03 m past the limit).
            share = min(ax.u / ax.w, 1.0) if ax.u * ax.w > 0.0 else 0.0
            booked = share * (ax.shift - before)
            waived = booked - self._part_past_limit(ax, limits, 0.0, booked)
            ax.forgive(waived)
            ax.waived += waived
        elif delayed and ax.delay == 0.0 and ax.waived * (ax.shift - before) < 0.0:
            # the kernel hands the axis back to unshaped (bypass, shaper none, a length back from
            # stale): its stop no longer adds the delay x speed its takeover forgave, and that
            # is no debt either (booked, it was paid after the release: the axis ran on at full
            # speed on a zero command and rested 4.5 m past the operator's integral)
            back = -math.copysign(min(abs(ax.shift - before), abs(ax.waived)), ax.waived)
            ax.forgive(back)
            ax.waived += back
        return ax.out

    def _part_past_limit(self, ax: _Axis, limits: tuple[float, float] | None, ahead: float,
                         amount: float) -> float:
        """The part of ``amount`` (signed, at most all of it) by which the predicted stop plus
        ``ahead`` lies past the soft limit on ``amount``'s side, less the margin; 0 inside, or
        without a limit or position feedback."""
        if limits is None or math.isnan(ax.offset) or amount == 0.0:
            return 0.0
        over = self._past_limit(limits, self._stop_position(ax) + ahead, amount)
        return math.copysign(min(max(over, 0.0), abs(amount)), amount)

    def _past_limit(self, limits: tuple[float, float], position: float, side: float) -> float:
        """How far ``position`` lies past the soft limit (less the margin) on ``side``'s side
        (the upper one for ``side`` > 0); negative inside."""
        margin = self.config.soft_limit_margin
        return position - (limits[1] - margin) if side > 0.0 else limits[0] + margin - position

    def _beyond_limit(self, ax: _Axis, limits: tuple[float, float], target: float,
                      vmax: float, amax: float) -> bool:
        """True when holding ``target``'s direction one more tick would carry the predicted stop
        past the soft limit on that side (less the margin).

        One tick moves the stop by the speed, and by what a faster input adds to its ramp: with
        the input ``w`` taking the step to ``w'``, ``(w' + R(w') - R(w)) dt``, ``R`` the ramp's
        moment (:func:`_ramp_moment`); the speed alone let an accelerating approach end 2 mm
        past the margin."""
        sign = math.copysign(1.0, target)
        w = ax.w
        w_next = w + min(max(sign * min(abs(target), vmax) - w, -amax), amax)
        grows = sign * (w_next + _ramp_moment(w_next, amax) - _ramp_moment(w, amax))
        nxt = self._stop_position(ax) + sign * self._dt * max(abs(w), abs(target), grows)
        return self._past_limit(limits, nxt, target) > 0.0

    def _correction(self, ax: _Axis, kernel: Kernel | None, limits: tuple[float, float] | None,
                    vmax: float, budget: float, stopping: bool) -> float:
        """The distance correction for this tick: pays back ``-distance_shift`` with time
        constant ``CORRECTION_TIME_S``, inside the speed headroom and the acceleration budget,
        and never against a held command: with ``u`` non-zero, ``u + c`` keeps its sign (at
        most the correction holds the axis still, and pays the rest after the release).  A debt
        run up by retunes while the operator reversed drove the axis 0.35-0.77 m/s backwards
        while the operator held 0.87 m/s forwards."""
        want = 0.0
        if self.config.conserve_distance and kernel is not None and not stopping:
            debt = self._payable(ax, limits)
            if abs(debt) > CORRECTION_DONE:
                lo = -vmax - ax.u if ax.u <= 0.0 else -ax.u
                hi = vmax - ax.u if ax.u >= 0.0 else -ax.u
                want = min(max(debt / CORRECTION_TIME_S, lo), hi)
        budget = max(budget, 0.0)
        dc = min(max(want - ax.c, -budget), budget)
        return ax.c + dc

    def _payable(self, ax: _Axis, limits: tuple[float, float] | None) -> float:
        """The debt the correction may pay: ``-shift``, less what would carry the stop past a
        soft limit (less its margin), which is forgiven.  The correction pays a debt after the
        release too, where the soft limit held the operator's command: a debt of 0.62 m (a
        lowered speed limit during travel) carried the axis 0.56 m past the limit."""
        debt = -ax.shift
        cut = self._part_past_limit(ax, limits, debt, debt)  # paying it all would stop there
        if cut:
            ax.forgive(-cut)  # (a debt is -shift)
        return debt - cut

    def _account(self, ax: _Axis, amax: float) -> None:
        """Stop distance and distance shift after this tick (docs/theory.md 4.3-4.4)."""
        dt = self._dt
        ramp_w = _ramp_moment(ax.w, amax)
        ramp_u = ramp_w if ax.u == ax.w else _ramp_moment(ax.u, amax)
        stop = ramp_w
        if ax.pipelines:
            m1 = sum(p.pending_moments()[1] for p in ax.pipelines)
            stop += ax.w * ax.pipelines[-1].delay_ticks - m1
        ax.stop = stop * dt
        ax.shift = ax.err + ax.stop - ax.out * dt - (ramp_u - ax.u) * dt

    def _closed_loop_move(self, i: int, ax: _Axis) -> None:
        """At rest after a move_to: correct the remaining position error in closed loop."""
        if math.isnan(ax.move_target) or ax.rest_ticks * self._dt < REST_S:
            return
        error = ax.move_target - ax.pos
        if abs(error) <= self.config.move_tolerance or ax.retries >= MOVE_RETRIES:
            ax.move_target = math.nan
            return
        ax.retries += 1
        target, ax.move_target = ax.move_target, math.nan
        if self._start_move(i, error, target):
            ax.move_target = math.nan

    def _publishable(self, y: float, previous: float, vmax: float, lim: float) -> float:
        """The command to publish: ``y`` inside the speed limit, moving at most ``lim`` a tick.

        ``y`` itself is never altered, so the increments in flight still add up to the held input.
        Kernels in flight that differ (a retune that shortens the kernel while the input changes,
        a shaper switch) can momentarily add up to more than one -- increments spread by a kernel
        shrinking at rho ticks per tick pile up by 1/(1 - rho) -- and a lowered speed limit moves
        the clamp: both reach the drive as a slew of at most 1.1 x the acceleration limit.
        """
        target = y
        if abs(y) > vmax:
            self._counts['output_clamped'] += 1
            target = math.copysign(vmax, y)
        gap = target - previous
        if -lim <= gap <= lim:
            return target
        self._counts['output_slewed'] += 1
        return previous + math.copysign(lim, gap)

    def _shape(self, ax: _Axis, kernel: Kernel, d: float, t: int, warp: bool) -> None:
        """Scatter this tick's increment ``d`` and add what is due to the shaped value."""
        d += self._retune(ax, kernel, d, warp)
        pipelines = ax.pipelines
        last = pipelines[-1]
        dy = last.step(t, d)
        for p in pipelines[:-1]:
            dy += p.step(t, 0.0)
        ax.y += dy
        if len(pipelines) > 1:  # retired kernels leave once they have drained
            pipelines[:-1] = [p for p in pipelines[:-1] if not p.idle(t)]
        if d == 0.0 and len(pipelines) == 1 and last.idle(t):
            ax.y = ax.w  # drained: the shaped value equals the held input exactly

    def _retune(self, ax: _Axis, kernel: Kernel, d: float, warp: bool) -> float:
        """Make ``kernel`` the one in force; returns an extra increment to push (mode switch).

        ``d`` is this tick's input increment, already added to ``ax.w``.  While the design
        slews (a hoist), a new pipeline starts only once the design frequency has moved by
        ``RETUNE_STEP`` or has held still for ``RETUNE_SETTLE_S``, so a hoist starts tens of
        pipelines, not one a tick; at rest the design in force is always exact.  An axis with
        the look-ahead (``warp``) has its own retune, :meth:`_look_ahead`.
        """
        if warp:
            return self._look_ahead(ax, kernel, d)
        last = ax.pipelines[-1] if ax.pipelines else None
        if kernel is ax.kernel and last is not None and not last.warped:
            return 0.0  # nothing changed (the common case, every tick)
        extra = 0.0
        if last is None:  # from bypass / pass-through / start: carry the remaining gap
            extra = (ax.w - d) - ax.y
        elif not last.warped and not self._retune_due(ax, kernel):
            return 0.0
        ax.pipelines.append(Pipeline(kernel, self.config.rate_hz))
        ax.kernel = kernel
        ax.pending = None
        ax.delay = ax.pipelines[-1].delay_ticks * self._dt
        return extra

    def _retune_due(self, ax: _Axis, kernel: Kernel) -> bool:
        """Whether ``kernel`` should replace the one in force now (see :meth:`_retune`)."""
        old = ax.kernel
        if old is None or not _same_design(old, kernel) or ax.pipelines[-1].idle(self._tick):
            return True
        moved = abs(kernel.frequency_hz - old.frequency_hz) >= RETUNE_STEP * old.frequency_hz
        if moved:
            return True
        if ax.pending is not kernel:  # a new target: wait for it to hold still
            ax.pending = kernel
            ax.pending_since = self._tick
            return False
        return (self._tick - ax.pending_since) * self._dt >= RETUNE_SETTLE_S

    # ----------------------------------------------------------------------------- look-ahead
    def _hoist_course(self) -> tuple[float, float, float] | None:
        """The hoist's velocity now, the held command it slews to [m/s] and its acceleration
        limit [m/s^2]; None with the hoist still."""
        h = self._hoist
        deadband, vmax, step = self._limits[h]
        target = 0.0 if self._timed_out or self._halted else self._command[h]
        target = 0.0 if -deadband <= target <= deadband else min(max(target, -vmax), vmax)
        velocity = self._axes[h].out
        if velocity == 0.0 and target == 0.0:
            return None
        return velocity, target, step / self._dt

    def _look_ahead(self, ax: _Axis, kernel: Kernel, d: float) -> float:
        """The look-ahead's retune (docs/theory.md 4.6): one warped pipeline carries every
        increment, each warped along the course in force; what is pending is re-placed when the
        hoist leaves the course it was placed along.  Returns the extra increment, as
        :meth:`_retune`."""
        cfg = self.config
        t = self._tick
        last = ax.pipelines[-1] if ax.pipelines else None
        fresh = last is None or not last.warped or not _same_design(last.kernel, kernel)
        busy = not fresh and last is not None and last.emitting(t)
        ax.kernel = kernel
        if not (fresh or d != 0.0 or busy):
            return 0.0  # nothing on its way, nothing new (a hoist at rest)
        taps, w_design = self._taps_of(kernel)
        reach = w_design * (taps.size - 1) / cfg.rate_hz  # phase the next increment spans [rad]
        swing = self._on_course(ax, reach)
        old = None
        pending = np.zeros(0)
        if swing is None:
            # only a hoist that moved or moves re-places what is pending: with it still, a
            # measured length that wanders (noise, a hoist moved by other means) is no course to
            # follow, and what is pending drains to exactly the held input, as in the plain engine
            hoisting = ax.plan_hoist is not None or self._course is not None
            if busy and hoisting and last is not None:
                pending = last.pending(t)
            swing, old = self._new_plan(ax, reach, pending)
        elif not fresh and d == 0.0:
            return 0.0  # on course with nothing new: what is pending stays where it is
        # on a still cable the warp is the same at every tick of a plan; while the hoist moves,
        # synchronised axes on the same plan share it within a tick
        key = (None if ax.plan_hoist is None else t, ax.plan_t0, ax.plan_hoist, float(ax.plan[0]))
        memo = self._warp_memo
        if old is None and memo[0] is taps and memo[1] == key:
            warped = memo[2]
        else:
            warped = warp_taps(taps, w_design, cfg.rate_hz, swing)
            self._warp_memo = (taps, key, warped)
        if old is not None and last is not None:
            last.place(t, replan(pending, old, swing, warped))
        extra = 0.0
        if fresh:
            extra = (ax.w - d) - ax.y if last is None else 0.0
            ax.pipelines.append(Pipeline(kernel, cfg.rate_hz, warped))
            ax.pending = None
        elif d != 0.0:
            ax.pipelines[-1].retap(t, warped)
        ax.delay = ax.pipelines[-1].delay_ticks * self._dt
        return extra

    def _taps_of(self, kernel: Kernel) -> tuple[FloatArray, float]:
        """The taps of the first kernel of this design seen, and the plant frequency [rad/s] they
        were designed for: a warp moves taps by their phase, so one design serves every length."""
        key = (kernel.name, len(kernel.factors), kernel.damping_ratio)
        found = self._design_taps.get(key)
        if found is None:
            length = self._lengths[0] + self.config.rigging_offset_m
            found = (fir_taps(kernel, self.config.rate_hz), math.sqrt(G / length))
            self._design_taps[key] = found
        return found

    def _on_course(self, ax: _Axis, reach: float) -> Swing | None:
        """The swing along ``ax``'s plan from now, if the hoist still follows that plan (the same
        held command, the velocity it predicted, the length within ``REPLAN_M``) and the plan
        reaches ``reach`` [rad] ahead; None otherwise."""
        k = self._tick - ax.plan_t0
        swing = ax.plan_swing
        if swing is None or k >= ax.plan.size or (self._course is None) != (
                ax.plan_hoist is None) or (k * self._dt >= DRIFT_REPLAN_S and abs(
                ax.plan[k] - self._lengths[0] - self.config.rigging_offset_m) > REPLAN_M):
            return None
        if self._course is not None and ax.plan_hoist is not None:
            velocity, target, accel = ax.plan_hoist
            if (target, accel) != self._course[1:] or abs(float(slewed(
                    velocity, target, accel, np.array(k * self._dt))) - self._course[0]) > 1e-9:
                return None
        if swing.phase[-1] - swing.phase[k] < reach:
            return None
        return Swing(swing.phase[k:], swing.amplitude[k:], swing.w0)

    def _new_plan(self, ax: _Axis, reach: float, pending: FloatArray
                  ) -> tuple[Swing, Swing | None]:
        """Make ``ax``'s plan the course predicted from now, twice as far as its swing must
        reach: ``reach`` [rad], and the phase of what is pending along the old plan.  Returns
        the new swing and, with something pending, the old one from now (both from the same
        state)."""
        cfg = self.config
        offset = cfg.rigging_offset_m
        length = self._lengths[0] + offset
        lo, hi = cfg.min_length_m + offset, cfg.max_length_m + offset
        w0 = math.sqrt(G / length)
        old = self._old_swing(ax, pending.size, w0) if pending.size else None
        if old is not None:
            reach = max(reach, float(old.phase[-1]))
        ticks = max(math.ceil(1.25 * reach / w0 * cfg.rate_hz), pending.size, 16)
        # the swing reaches by then at the longest length allowed, unless the course has a kink
        # harder than the swing model follows (a fast hoist stopped dead at the limit: the phase
        # then runs backwards); such a course is planned still, and re-planned as it drifts
        longest = max(ticks, math.ceil(2.5 * reach / math.sqrt(G / hi) * cfg.rate_hz))
        hoist = self._course
        while True:
            course = (np.full(2 * ticks + 1, length) if hoist is None else
                      hoist_course(length, *hoist, rate_hz=cfg.rate_hz, ticks=2 * ticks,
                                   lo_m=lo, hi_m=hi))
            swing = swing_solution(course, cfg.rate_hz)
            if swing.phase[ticks] >= reach:
                break
            if ticks >= longest:
                hoist = None
                continue
            ticks *= 2  # a lowered load swings slower: the kernel stretches
        ax.plan, ax.plan_hoist, ax.plan_swing, ax.plan_t0 = course, self._course, swing, self._tick
        return swing, old

    def _old_swing(self, ax: _Axis, size: int, w0: float) -> Swing:
        """The swing from now along the plan what is pending was placed along, ``size`` ticks,
        from the state of frequency ``w0`` (the new plan's, so both start alike)."""
        k = min(self._tick - ax.plan_t0, max(ax.plan.size - 1, 0))
        old = ax.plan[k:k + size] if ax.plan.size else np.zeros(0)
        if old.size < size:
            fill = old[-1] if old.size else self._lengths[0] + self.config.rigging_offset_m
            old = np.concatenate((old, np.full(size - old.size, fill)))
        return swing_solution(old, self.config.rate_hz, w0)

    # ----------------------------------------------------------------------------- tuning
    def _slew_lengths(self) -> None:
        """Move the design lengths toward the measurements, at most ``max_length_rate_mps``."""
        step = self.config.max_length_rate_mps * self._dt
        for k in (0, 1):
            m = self._measured[k]
            if m is not None:
                cur = self._lengths[k]
                self._lengths[k] = cur + min(max(m - cur, -step), step)

    def _stale(self) -> bool:
        timeout = self.config.length_timeout_s
        last = self._measured_ns[0]
        return timeout > 0.0 and last is not None and (
            self._now_ns - last > timeout * NS_PER_S)

    def _design(self, shaper: str, tuning: AxisTuning, fallback: bool) -> Kernel:
        key = (shaper, tuning, self._lengths[0], self._lengths[1], fallback)
        k = self._kernel_cache.get(key)
        if k is None:
            if len(self._kernel_cache) > 64:
                self._kernel_cache.clear()
            cfg = self.config
            k = (cfg.fallback_design(tuning) if fallback
                 else cfg.design(shaper, tuning, self._lengths[0], self._lengths[1]))
            self._kernel_cache[key] = k
        return k

    def _kernels(self) -> dict[int, Kernel]:
        cfg = self.config
        if cfg.mode == 'bypass':
            return {}
        robust = self._stale()
        state = (self._lengths[0], self._lengths[1], robust)
        if state == self._last_design[0]:
            return self._last_design[1]
        kernels = {axis: self._design(shaper, tuning, robust and tuning.follows_length)
                   for axis, shaper, tuning in zip(cfg.shaped, cfg.shapers, cfg.tunings,
                                                   strict=True)}
        if cfg.synchronize_axes:  # axes tuned alike share their longest kernel
            groups: dict[AxisTuning, list[int]] = {}
            for axis, tuning in zip(cfg.shaped, cfg.tunings, strict=True):
                groups.setdefault(tuning, []).append(axis)
            for members in groups.values():
                longest = max((kernels[a] for a in members), key=lambda k: k.duration_s)
                kernels.update(dict.fromkeys(members, longest))
        self._last_design = (state, kernels)
        return kernels

    # ----------------------------------------------------------------------------- status
    @property
    def length_live(self) -> bool:
        """True while a cable length measurement is in force (cable_length_m stands aside)."""
        return self._measured[0] is not None and not self._stale()

    @property
    def idle(self) -> bool:
        """True when the output is exactly zero and nothing is pending."""
        return all(ax.out == 0.0 and ax.y == 0.0 and ax.w == 0.0 and not ax.move
                   and all(p.idle(self._tick) for p in ax.pipelines) for ax in self._axes)

    @property
    def output(self) -> FloatArray:
        """The command published at the last tick."""
        return np.array([ax.out for ax in self._axes])

    def stop_positions(self) -> FloatArray:
        """Per axis, the predicted absolute stop position (NaN without position feedback)."""
        return np.array([math.nan if math.isnan(ax.offset) else self._stop_position(ax)
                         for ax in self._axes])

    def moving_axes(self) -> tuple[str, ...]:
        """The axes with a target move under way."""
        return tuple(AXES[i] for i, ax in enumerate(self._axes) if ax.move)

    def stop_distances(self) -> FloatArray:
        """Per axis, the travel still to come if the command went to zero now [m or rad]."""
        return np.array([ax.stop for ax in self._axes])

    @property
    def state_marker(self) -> tuple[object, ...]:
        """A cheap value that changes whenever the reported *level-relevant* state changes
        (latch, timeout, halt, idle, fallback, a soft-limit hold, the shaper in force): the
        driver publishes diagnostics on such changes, rate-limited, besides its 1 Hz report."""
        return (self._latched, self._timed_out, self._halted, self.idle, self._stale(),
                self._length_param_ignored, self._counts['refused_moves'],
                *(ax.hold for ax in self._axes),
                *(ax.kernel.name if ax.kernel else '' for ax in self._axes))

    @property
    def refusals(self) -> tuple[int, int, int]:
        """Refused commands, lengths and moves so far (cheap, for per-tick checks)."""
        c = self._counts
        return c['refused_commands'], c['refused_lengths'], c['refused_moves']

    @property
    def last_refusal(self) -> str:
        """Why the last input was refused ('' if none was)."""
        return self._last_refusal

    def status(self) -> EngineStatus:
        """A snapshot of what every axis is doing, and the refusal counters."""
        cfg = self.config
        last = self._measured_ns[0]
        age = math.inf if last is None else max(0.0, (self._now_ns - last) / NS_PER_S)
        robust = self._stale()
        tunings = dict(zip(cfg.shaped, cfg.tunings, strict=True))
        axes = []
        for i, ax in enumerate(self._axes):
            k = ax.kernel
            shaped = i in cfg.shaped
            length_tuned = shaped and tunings[i].follows_length
            mode = cfg.mode if shaped else 'pass-through'
            feedback = not math.isnan(ax.offset)
            axes.append(AxisStatus(
                axis=AXES[i], mode=mode, shaper=k.name if k else 'none',
                frequency_hz=k.frequency_hz if k else 0.0,
                damping_ratio=k.damping_ratio if k else 0.0, delay_s=ax.delay,
                duration_s=k.duration_s if k else 0.0,
                length_m=cfg.max_length_m if length_tuned and robust else self._lengths[0],
                length_age_s=age, fallback=length_tuned and robust, limiting=ax.limiting,
                distance_shift=ax.shift, stop_distance=ax.stop, correction=ax.c,
                position=ax.pos if feedback else math.nan,
                stop_position=self._stop_position(ax) if feedback else math.nan,
                distance_to_go=(ax.move_end - self._moved(ax)) if ax.move else 0.0,
                holding=ax.hold != 0.0,
                look_ahead=i in self._warpable and self._course is not None))
        return EngineStatus(axes=tuple(axes), timed_out=self._timed_out, latched=self._latched,
                            release_pending=self._release_pending, halted=self._halted,
                            idle=self.idle, length_param_ignored=self._length_param_ignored,
                            last_refusal=self._last_refusal,
                            unshaped=self._unshaped(), **self._counts)

    def _unshaped(self) -> tuple[str, ...]:
        """The shaped axes whose design now is no shaper: every one in bypass, else those with
        ``none`` that neither ``synchronize_axes`` nor a stale length's fallback shapes."""
        kernels = self._kernels()
        return tuple(AXES[a] for a in self.config.shaped
                     if a not in kernels or kernels[a].name == 'none')

    def _moved(self, ax: _Axis) -> float:
        """Input distance of the active move covered so far [unit] (for distance_to_go)."""
        return ax.move_end - sum(ax.move) * self._dt
