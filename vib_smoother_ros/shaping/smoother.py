"""The command smoother: one ROS-free object that the node and offline replay both run.

Fed timestamped operator commands (Twist layout: linear x y z, angular x y z) and cable lengths,
it produces at every tick the command for the drive.  Time is integer nanoseconds at every
boundary; the object reads no clock and never logs (it counts, and reports in :meth:`status`).

Per tick, per axis: zero-order hold of the latest command stamped at or before ``now`` ->
deadband -> speed clamp -> acceleration slew (``max_acceleration * dt`` per tick) -> scatter through
the kernel in force (:mod:`.streaming`) -> the published command: the shaped value clamped to the
speed limit and slewed at 1.1 x the acceleration limit (:meth:`_publishable`; with one kernel in
force neither acts, since a unity-gain non-negative kernel keeps the shaped value inside both).

* **Timeout**: no command for ``command_timeout_s`` -> the held command becomes zero and goes
  *through* the shaper (a shaped stop, never a velocity step).
* **E-stop**: the output is zero at once, all history is flushed, and the latch holds until a
  release followed by a command of all zeros; commands meanwhile are ignored and counted.
* **Retune**: lengths, shaper, damping or mode may change at any tick; later increments use the new
  kernel, earlier ones finish with theirs, so the output never steps and reaches the input exactly.
  The kernel's mean delay changes with the retune, so the travelled distance shifts by about
  (change of delay) x (velocity at the change); :attr:`AxisStatus.distance_shift` measures it as
  :math:`\\int (out - u)\\,dt + \\text{delay}\\cdot u` (zero for a fixed kernel in steady motion).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np

from vib_smoother_ros.params import AXES, BY_NAME
from vib_smoother_ros.shaping.config import LENGTH_TUNINGS
from vib_smoother_ros.shaping.streaming import Pipeline

if TYPE_CHECKING:
    from vib_smoother_ros.shaping.config import SmootherConfig
    from vib_smoother_ros.shaping.kernels import FloatArray, Kernel

_NS = 1_000_000_000
OUTPUT_SLEW_MARGIN: Final = 1.1  # output change per tick at most this times the acceleration limit


@dataclass(frozen=True, slots=True)
class AxisStatus:
    """What one axis is doing (units: seconds, Hz, metres or radians per second)."""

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
    distance_shift: float  # travel shift caused by retunes [m or rad]


@dataclass(frozen=True, slots=True)
class EngineStatus:
    """Status of the whole engine at one tick."""

    axes: tuple[AxisStatus, ...]
    timed_out: bool
    latched: bool
    release_pending: bool
    idle: bool
    refused_commands: int  # non-finite or wrong shape
    refused_stamps: int  # timestamps going backwards
    refused_lengths: int  # non-finite, non-positive or out of range
    ignored_while_latched: int
    output_clamped: int  # ticks where the shaped value exceeded the speed limit (published clamped)
    output_slewed: int  # ticks where the published change was held to 1.1 x the accel limit


class _Axis:
    __slots__ = ('delay', 'dt_integral', 'kernel', 'out', 'pipelines', 'u', 'y')

    def __init__(self) -> None:
        self.u = 0.0  # held command after limits [unit/s]
        self.y = 0.0  # shaped value: sum of every increment delivered so far (never altered)
        self.out = 0.0  # published command: y within the speed limit, slewed at 1.1 x accel
        self.pipelines: list[Pipeline] = []
        self.kernel: Kernel | None = None
        self.delay = 0.0  # [s]
        self.dt_integral = 0.0  # integral of (y - u) dt


class CommandSmoother:
    """Causal, per-axis command smoother with live bumpless retune (module docstring).

    Parameters
    ----------
    config : SmootherConfig
        Validated configuration (:meth:`SmootherConfig.from_mapping`).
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
        self._limiting = [False] * 6
        self._counts = {'refused_commands': 0, 'refused_stamps': 0, 'refused_lengths': 0,
                        'ignored_while_latched': 0, 'output_clamped': 0, 'output_slewed': 0}
        self._measured: list[float | None] = [None, None]
        self._measured_ns: list[int | None] = [None, None]
        self._now_ns = 0
        self._kernel_cache: dict[tuple[object, ...], Kernel] = {}
        self._last_design: tuple[object, dict[int, Kernel]] = (None, {})  # per-tick memo
        self.config = config
        self._lengths = [config.cable_length_m, config.second_length_m]
        self.reconfigure(config)

    # ----------------------------------------------------------------------------- inputs
    def set_command(self, stamp_ns: int, command: FloatArray | list[float]) -> bool:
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
        ok = math.isfinite(length_m) and self._length_range(index)[0] <= length_m <= (
            self._length_range(index)[1])
        last = self._measured_ns[index]
        if not ok or (last is not None and stamp_ns < last):
            self._counts['refused_lengths'] += 1
            return False
        self._measured[index] = float(length_m)
        self._measured_ns[index] = int(stamp_ns)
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
                ax.pipelines.clear()
                ax.u = ax.y = ax.out = ax.dt_integral = 0.0
        elif self._latched:
            self._release_pending = True

    def reconfigure(self, config: SmootherConfig) -> None:
        """Apply a new configuration, bumplessly; takes effect at the next tick."""
        if config.rate_hz != self.config.rate_hz:
            msg = 'rate_hz cannot change at run time'
            raise ValueError(msg)
        self.config = config
        self._kernel_cache.clear()
        self._last_design = (None, {})
        self._ring = self._longest_support(config)
        dt = 1.0 / config.rate_hz
        self._limits = [(config.deadband[i], config.max_velocity[i],
                         config.max_acceleration[i] * dt) for i in range(6)]
        for k, configured in enumerate((config.cable_length_m, config.second_length_m)):
            m = self._measured[k]
            lo, hi = self._length_range(k)
            if m is not None and not lo <= m <= hi:  # outside a narrowed range: forget it
                self._measured[k] = self._measured_ns[k] = None
            if self._measured[k] is None:  # the parameter stands in until a measurement arrives
                self._lengths[k] = configured

    # ----------------------------------------------------------------------------- the tick
    def tick(self, now_ns: int) -> FloatArray:
        """Advance one tick to ``now_ns`` and return the 6-vector for the drive."""
        cfg = self.config
        dt = 1.0 / cfg.rate_hz
        self._now_ns = now_ns
        while self._pending and self._pending[0][0] <= now_ns:
            self._last_cmd_ns, self._command = self._pending.popleft()
        self._timed_out = self._last_cmd_ns is None or (
            now_ns - self._last_cmd_ns > cfg.command_timeout_s * _NS)
        if self._latched:
            return np.zeros(6)
        self._slew_lengths(dt)
        kernels = self._kernels()
        t = self._tick
        timed_out = self._timed_out
        out = [0.0] * 6
        for i, ax in enumerate(self._axes):
            deadband, vmax, amax = self._limits[i]
            target = 0.0 if timed_out else self._command[i]
            if -deadband <= target <= deadband:
                target = 0.0
            kernel = kernels.get(i)
            if target == 0.0 and ax.u == 0.0 and ax.y == 0.0 and ax.out == 0.0 and (
                    not ax.pipelines or (len(ax.pipelines) == 1 and ax.pipelines[0].idle(t))):
                # at rest and staying there: nothing to scatter (the common case for most axes)
                self._limiting[i] = False
                if kernel is not None and kernel is not ax.kernel:
                    self._retune(ax, kernel, 0.0)
                elif kernel is None and ax.kernel is not None:
                    ax.pipelines.clear()
                    ax.kernel = None
                    ax.delay = 0.0
                continue
            clamped = vmax if target > vmax else -vmax if target < -vmax else target
            want = clamped - ax.u
            step = amax if want > amax else -amax if want < -amax else want
            self._limiting[i] = clamped != target or step != want
            ax.u = clamped if step == want else ax.u + step  # exact once the slew has arrived
            if kernel is None:  # pass-through or bypass: limits only
                ax.pipelines.clear()
                ax.kernel = None
                ax.delay = 0.0
                ax.y = ax.u
            elif (step == 0.0 and kernel is ax.kernel and ax.y == ax.u and ax.out == ax.y
                  and len(ax.pipelines) == 1 and ax.pipelines[0].idle(t)):
                out[i] = ax.out  # holding still at a steady command: nothing is on its way
                continue
            else:
                self._shape(ax, kernel, step, t)
            ax.out = self._publishable(ax.y, ax.out, vmax, OUTPUT_SLEW_MARGIN * amax)
            ax.dt_integral += (ax.out - ax.u) * dt
            out[i] = ax.out
        self._tick += 1
        return np.array(out)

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

    def _shape(self, ax: _Axis, kernel: Kernel, d: float, t: int) -> None:
        """Scatter this tick's increment ``d`` and add what is due to the shaped value."""
        d += self._retune(ax, kernel, d)
        pipelines = ax.pipelines
        last = pipelines[-1]
        dy = last.step(t, d)
        for p in pipelines[:-1]:
            dy += p.step(t, 0.0)
        ax.y += dy
        if len(pipelines) > 1:  # retired kernels leave once they have drained
            pipelines[:-1] = [p for p in pipelines[:-1] if not p.idle(t)]
        if d == 0.0 and len(pipelines) == 1 and last.idle(t):
            ax.y = ax.u  # drained: the shaped value equals the held input exactly

    def _retune(self, ax: _Axis, kernel: Kernel, d: float) -> float:
        """Make ``kernel`` the one in force; returns an extra increment to push (mode switch).

        ``d`` is this tick's input increment, already added to ``ax.u``.
        """
        if kernel is ax.kernel and ax.pipelines:
            return 0.0  # nothing changed (the common case, every tick)
        extra = 0.0
        if not ax.pipelines:  # from bypass / pass-through / start: carry the remaining gap
            ax.pipelines.append(Pipeline(kernel, self.config.rate_hz, self._ring))
            extra = (ax.u - d) - ax.y
        elif kernel is not ax.kernel and not ax.pipelines[-1].try_retune(kernel):
            ax.pipelines.append(Pipeline(kernel, self.config.rate_hz, self._ring))
        ax.kernel = kernel
        ax.delay = ax.pipelines[-1].delay_ticks / self.config.rate_hz
        return extra

    # ----------------------------------------------------------------------------- tuning
    def _slew_lengths(self, dt: float) -> None:
        """Move the design lengths toward the measurements, at most ``max_length_rate_mps``."""
        step = self.config.max_length_rate_mps * dt
        for k in (0, 1):
            m = self._measured[k]
            if m is not None:
                cur = self._lengths[k]
                self._lengths[k] = cur + min(max(m - cur, -step), step)

    def _stale(self) -> bool:
        timeout = self.config.length_timeout_s
        last = self._measured_ns[0]
        return timeout > 0.0 and last is not None and (
            self._now_ns - last > timeout * _NS)

    def _kernels(self) -> dict[int, Kernel]:
        cfg = self.config
        if cfg.mode == 'bypass':
            return {}
        robust = self._stale()
        length = self._lengths[0]
        second = self._lengths[1]
        state = (length, second, robust)
        if state == self._last_design[0]:
            return self._last_design[1]
        kernels: dict[int, Kernel] = {}
        for axis, shaper, (tuning, f_hz) in zip(cfg.shaped, cfg.axis_shapers, cfg.axis_tunings,
                                                strict=True):
            fallback = robust and tuning in LENGTH_TUNINGS
            key = (shaper, tuning, f_hz, length, second, fallback)
            k = self._kernel_cache.get(key)
            if k is None:
                if len(self._kernel_cache) > 64:
                    self._kernel_cache.clear()
                k = cfg.design(shaper, length, second, robust=fallback, tuning=tuning,
                               frequency_hz=f_hz)
                self._kernel_cache[key] = k
            kernels[axis] = k
        if cfg.synchronize_axes:  # axes tuned alike share their longest kernel
            groups: dict[tuple[str, float], list[int]] = {}
            for axis, tuning in zip(cfg.shaped, cfg.axis_tunings, strict=True):
                groups.setdefault(tuning, []).append(axis)
            for members in groups.values():
                longest = max((kernels[a] for a in members), key=lambda k: k.duration_s)
                kernels.update(dict.fromkeys(members, longest))
        self._last_design = (state, kernels)
        return kernels

    def _longest_support(self, cfg: SmootherConfig) -> int:
        ticks = 0
        for shaper, (tuning, f_hz) in set(zip(cfg.axis_shapers, cfg.axis_tunings, strict=True)):
            for robust in (False, True):
                k = cfg.design(shaper, cfg.max_length_m, cfg.second_length_m, robust=robust,
                               tuning=tuning, frequency_hz=f_hz)
                ticks = max(ticks, *(math.ceil(f.duration_s * cfg.rate_hz) + 2
                                     for f in k.factors))
        return ticks

    # ----------------------------------------------------------------------------- status
    @property
    def idle(self) -> bool:
        """True when the output is exactly zero and nothing is pending."""
        return all(ax.out == 0.0 and ax.y == 0.0 and ax.u == 0.0
                   and all(p.idle(self._tick) for p in ax.pipelines) for ax in self._axes)

    @property
    def state_marker(self) -> tuple[object, ...]:
        """A cheap value that changes whenever the reported state changes (latch, timeout,
        idle, refusals, the designs in force): the node publishes diagnostics on each change
        without building the full status every tick."""
        return (self._latched, self._timed_out, self.idle, self._counts['refused_commands'],
                self._counts['refused_lengths'], self._stale(),
                *(id(ax.kernel) for ax in self._axes))

    def status(self) -> EngineStatus:
        """A snapshot of what every axis is doing, and the refusal counters."""
        cfg = self.config
        age = math.inf if self._measured_ns[0] is None else (
            (self._now_ns - self._measured_ns[0]) / _NS)
        robust = self._stale()
        tunings = dict(zip(cfg.shaped, cfg.axis_tunings, strict=True))
        axes = []
        for i, ax in enumerate(self._axes):
            k = ax.kernel
            shaped = i in cfg.shaped
            length_tuned = shaped and tunings[i][0] in LENGTH_TUNINGS
            mode = ('shaping' if cfg.mode == 'shaping' else 'bypass') if shaped else 'pass-through'
            axes.append(AxisStatus(
                axis=AXES[i], mode=mode, shaper=k.name if k else 'none',
                frequency_hz=k.frequency_hz if k else 0.0,
                damping_ratio=k.damping_ratio if k else 0.0, delay_s=ax.delay,
                duration_s=k.duration_s if k else 0.0,
                length_m=cfg.max_length_m if length_tuned and robust else self._lengths[0],
                length_age_s=age, fallback=length_tuned and robust, limiting=self._limiting[i],
                distance_shift=ax.dt_integral + ax.delay * ax.u))
        return EngineStatus(axes=tuple(axes), timed_out=self._timed_out, latched=self._latched,
                            release_pending=self._release_pending, idle=self.idle, **self._counts)
