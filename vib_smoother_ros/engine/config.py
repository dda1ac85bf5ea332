"""The smoother's configuration: one frozen dataclass whose fields are the parameter table.

Every field declared with :func:`~vib_smoother_ros.params.param` is a ROS parameter of
smoother_node, a key of the ``smoother:`` section of a params file, and a row of README's table.
Construction validates the whole configuration at once (types, ranges, choices, the per-axis
strings, cross-field rules, that every admissible design exists and fits the tick rate) and
raises :class:`ConfigError` naming the field; the node validates in its on-set callback and applies
the result atomically in its post-set callback.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

from vib_smoother_ros.params import ParamError, build, param, specs_of
from vib_smoother_ros.shaping import designs
from vib_smoother_ros.shaping.designs import DERIVATIVES, SHAPER_NAMES
from vib_smoother_ros.shaping.kernels import Box, Kernel, Lead, ShaperDesignError, convolve
from vib_smoother_ros.shaping.tuning import (
    TUNING_BY_NAME,
    TUNING_NAMES,
    ModeInputs,
    double_pendulum_hz,
)
from vib_smoother_ros.types import AXES

if TYPE_CHECKING:
    from collections.abc import Mapping

MODES: Final = ('shaping', 'bypass')
MIN_SAMPLES_PER_PERIOD: Final = 4.0  # the highest zero of a kernel must sit below rate / this
MAX_STOP_S: Final = 60.0
"""The longest stop from ``max_velocity`` at ``max_acceleration`` an axis may be configured for
[s]: a timeout or a halt ramps the command down no faster (1e-6 m/s^2 was accepted, and a stop
from 1 m/s would have taken 11 days; live review, 2026-12-21)."""
LIVE_MAX_SCALE: Final = 2.0
"""A design placed with a zero on the measured frequency (``live_point``) may be at most this
many times as long as its design: the three-piece's upper zero moves out with damping (P = 1.33
undamped, about 2 at damping 0.16, 96 at 0.30 for vtol 0.05), and at 0.30 its kernel was 1380 s
long at 25 m, 137 000 taps that held every tick 14 ms (found by a live review, 2026-12-21)."""


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the parameter and its value."""


def check_rate(kernel: Kernel, rate_hz: float) -> None:
    """Raise :class:`ConfigError` unless ``rate_hz`` samples the highest frequency ``kernel``
    cancels at least :data:`MIN_SAMPLES_PER_PERIOD` times a period (fewer taps cannot place
    its zeros)."""
    f_top = kernel.highest_zero_hz
    if f_top > rate_hz / MIN_SAMPLES_PER_PERIOD:
        raise ConfigError(f'rate_hz = {rate_hz:g} is too low for a {f_top:.3g} Hz mode: use at '
                          f'least {MIN_SAMPLES_PER_PERIOD:g} samples per period (20 advised)')


def _six(v: float) -> tuple[float, ...]:
    return (v,) * 6


def entries_of(spec: str, name: str) -> list[tuple[str, str]]:
    """``"AXIS=VALUE, ..."`` as pairs; AXIS must be a Twist axis."""
    out = []
    for item in filter(None, (x.strip() for x in spec.split(','))):
        axis, sep, value = (x.strip() for x in item.partition('='))
        if not sep or axis not in AXES:
            raise ConfigError(f'{name} entry {item!r} must be AXIS=VALUE with AXIS one of '
                              f'{", ".join(AXES)}')
        out.append((axis, value))
    return out


@dataclass(frozen=True, slots=True)
class AxisTuning:
    """The tuning of one shaped axis: its registry name and fixed frequency [Hz]."""

    name: str
    frequency_hz: float

    @property
    def follows_length(self) -> bool:
        """True when this axis retunes from the length channel."""
        return TUNING_BY_NAME[self.name].follows_length


@dataclass(frozen=True, slots=True)
class SmootherConfig:
    """Everything the engine needs (module docstring); read the meanings from the table."""

    shaper: str = param('two-piece', 'shaper or smoother for the shaped axes',
                        choices=SHAPER_NAMES)
    damping_ratio: float = param(0.0, 'design damping ratio of the swing mode [-]', lo=0.0,
                                 hi=0.95)
    vtol: float = param(0.05, 'tolerable residual vibration for EI-type and three-piece [-]',
                        lo=0.001, hi=0.5)
    derivatives: int = param(1, 'order of the two-piece family: 1 two-piece, 2 s2D, 3 s3D [-]',
                             lo=DERIVATIVES[0], hi=DERIVATIVES[1])
    rate_hz: float = param(100.0, 'output (tick) rate of cmd_vel_smoothed [Hz]', lo=1.0,
                           hi=1000.0, read_only=True)
    axes: tuple[str, ...] = param(('linear.x', 'linear.y'), 'shaped Twist axes (linear.x ... '
                                  'angular.z); the others pass through with limits',
                                  choices=AXES)
    axis_shapers: str = param('', 'per-axis shaper overrides, e.g. '
                              '"angular.z=zv,linear.x=three-piece"; "" for none')
    tuning: str = param('pendulum', 'frequency source: ' + ', '.join(TUNING_NAMES) + ' (see the '
                        'tuning table)', choices=TUNING_NAMES)
    axis_tuning: str = param('', 'per-axis tuning overrides, e.g. "angular.z=frequency:2.5" '
                             '(TUNING[:HZ], HZ for frequency and duffing); "" for none')
    frequency_hz: float = param(0.5, 'design frequency when tuning is frequency or duffing [Hz]',
                                lo=0.01, hi=100.0)
    cable_length_m: float = param(5.0, 'cable length used until a cable_length measurement '
                                  'arrives (and the hook cable of a double pendulum) [m]',
                                  lo=0.05, hi=500.0)
    second_length_m: float = param(1.0, 'hook-to-payload rigging length of a double pendulum '
                                   '[m]', lo=0.05, hi=100.0)
    mass_ratio: float = param(1.0, 'payload/hook mass (double_pendulum) or load/vehicle mass '
                              '(slung_load) [-]', lo=0.0, hi=100.0)
    duffing_epsilon: float = param(0.0, 'cubic stiffness ratio eps of the Duffing mode '
                                   '[1/unit^2]', lo=-10.0, hi=10.0)
    duffing_amplitude: float = param(0.0, 'expected vibration amplitude of the Duffing mode '
                                     '[unit]', lo=0.0, hi=100.0)
    rigging_offset_m: float = param(0.0, 'added to every hook-cable length (the hook and its '
                                    'rigging below the measured cable) [m]', lo=0.0, hi=50.0)
    min_length_m: float = param(0.5, 'smallest plausible cable length; lower readings refused '
                                '[m]', lo=0.05, hi=500.0)
    max_length_m: float = param(60.0, 'largest plausible cable length; higher readings refused '
                                '[m]', lo=0.05, hi=500.0)
    max_length_rate_mps: float = param(2.0, 'fastest believable length change; faster jumps are '
                                       'slewed at this rate [m/s]', lo=0.001, hi=100.0)
    length_timeout_s: float = param(2.0, 'age after which a length stream counts as stale and '
                                    'the length-tuned axes fall back to a two-piece smoother at '
                                    'max_length_m (0: never) [s]', lo=0.0, hi=3600.0)
    max_velocity: tuple[float, ...] = param(_six(1.0), 'per-axis speed limit, Twist order '
                                            '[m/s, rad/s]', lo=0.0, hi=100.0)
    max_acceleration: tuple[float, ...] = param(_six(0.5), 'per-axis acceleration limit, Twist '
                                                'order; a stop from max_velocity takes at most '
                                                f'{MAX_STOP_S:g} s [m/s^2, rad/s^2]', lo=1e-6,
                                                hi=1000.0)
    deadband: tuple[float, ...] = param(_six(0.0), 'per-axis deadband on the operator command, '
                                        'Twist order [m/s, rad/s]', lo=0.0, hi=10.0)
    command_timeout_s: float = param(0.5, 'no command for this long: shaped stop to zero [s]',
                                     lo=0.01, hi=60.0)
    drive_timeout_s: float = param(1.0, "the drive's own command watchdog: with no command for "
                                   'this long it stops on its own (plant_node: its '
                                   'command_timeout_s); a longer gap between ticks (a stall) '
                                   'restarts the output from zero, a shorter one is caught up, '
                                   'as the drive still holds the last command; at least two '
                                   'tick periods [s]', lo=0.01, hi=60.0)
    mode: str = param('shaping', 'shaping, or bypass (limits only)', choices=MODES)
    synchronize_axes: bool = param(True, 'give every shaped axis the longest kernel, so '
                                   'diagonal moves stay on their line')
    lead_time_s: float = param(0.0, 'time constant of a velocity loop the command drives (a '
                               'vehicle, a slow drive): the kernel gets a lead 1 + lead_time_s s '
                               'so that loop follows the shaped command; smoothers of two or '
                               'more pieces only; 0 for none [s]', lo=0.0, hi=10.0)
    hoist_axis: str = param('', 'Twist axis that commands the hoist, up positive (the cable '
                            'shortens), passed through; with it, pendulum-tuned axes place their '
                            'kernels along the cable\'s course the hoist command predicts, '
                            'while a measured cable length is live (docs/theory.md 4.6); "" for '
                            'none; fixed at configure, where the look-ahead\'s compiled code '
                            'loads (that load would hold a tick for up to a second)',
                            choices=('', *AXES), read_only=True)
    conserve_distance: bool = param(True, 'correct the travel that live retunes would add or '
                                    'lose, so each axis stops where its limited command '
                                    'integrates to')
    soft_limits: str = param('', 'per-axis travel limits with position feedback, e.g. '
                             '"linear.x=0.0:25.0" [m or rad]; "" for none')
    soft_limit_margin: float = param(0.05, 'stop this far inside a soft limit [m or rad]',
                                     lo=0.0, hi=100.0)
    move_tolerance: float = param(0.005, 'a move_to is corrected in closed loop until the '
                                  'position error is below this [m or rad]', lo=1e-5, hi=1.0)

    # derived, not parameters
    shaped: tuple[int, ...] = dataclasses.field(init=False, repr=False, compare=False)
    shapers: tuple[str, ...] = dataclasses.field(init=False, repr=False, compare=False)
    tunings: tuple[AxisTuning, ...] = dataclasses.field(init=False, repr=False, compare=False)
    travel_limits: tuple[tuple[float, float] | None, ...] = dataclasses.field(
        init=False, repr=False, compare=False)

    @classmethod
    def from_mapping(cls, values: Mapping[str, object] | None = None) -> SmootherConfig:
        """Validate a full or partial mapping of parameter values (missing ones take defaults).

        Raises
        ------
        ConfigError
            Naming the first invalid field, with its value and the valid range or choices.
        """
        try:
            return build(cls, dict(values or {}), what='the smoother')
        except ParamError as err:
            raise ConfigError(str(err)) from None

    def replace(self, **changes: object) -> SmootherConfig:
        """A validated copy with some parameters changed."""
        return SmootherConfig.from_mapping({**self.values(), **changes})

    def values(self) -> dict[str, object]:
        """Every parameter's value, by name."""
        return {s.name: getattr(self, s.name) for s in SPECS}

    def __post_init__(self) -> None:
        try:
            for spec in SPECS:
                object.__setattr__(self, spec.name, spec.coerce(getattr(self, spec.name)))
        except ParamError as err:
            raise ConfigError(str(err)) from None
        if len(set(self.axes)) != len(self.axes):
            raise ConfigError(f'axes must be distinct, got {list(self.axes)}')
        per_shaper = dict.fromkeys(self.axes, self.shaper)
        for axis, name in entries_of(self.axis_shapers, 'axis_shapers'):
            if axis not in per_shaper:
                raise ConfigError(f'axis_shapers names {axis}, which is not one of the shaped '
                                  f'axes {list(self.axes)}')
            if name not in SHAPER_NAMES:
                raise ConfigError(f'axis_shapers = {name!r} for {axis} is not one of '
                                  f'{", ".join(SHAPER_NAMES)}')
            per_shaper[axis] = name
        if self.hoist_axis in self.axes:
            raise ConfigError(f'hoist_axis {self.hoist_axis} is one of the shaped axes '
                              f'{list(self.axes)}: the hoist must pass through')
        if self.lead_time_s > 0.0:
            for axis, name in per_shaper.items():
                if name != 'none' and sum(isinstance(f, Box) for f in designs.design(
                        name, frequency_hz=1.0).factors) < 2:
                    raise ConfigError(f'lead_time_s needs a smoother of two or more pieces on '
                                      f'{axis} (two-piece, three-piece, four-piece), not {name}: '
                                      'a lead on a kernel with jumps steps the command')
        per_tuning = dict.fromkeys(self.axes, AxisTuning(self.tuning, self.frequency_hz))
        for axis, value in entries_of(self.axis_tuning, 'axis_tuning'):
            name, colon, hz = (x.strip() for x in value.partition(':'))
            if axis not in per_tuning:
                raise ConfigError(f'axis_tuning names {axis}, which is not one of the shaped '
                                  f'axes {list(self.axes)}')
            if name not in TUNING_NAMES or name == 'measured':
                raise ConfigError(f'axis_tuning = {name!r} for {axis} is not one of '
                                  f'{", ".join(t for t in TUNING_NAMES if t != "measured")}')
            try:
                f_axis = float(hz) if colon else self.frequency_hz
            except ValueError:
                raise ConfigError(f'axis_tuning entry for {axis}: {hz!r} is not a frequency'
                                  ) from None
            if not 0.01 <= f_axis <= 100.0:
                raise ConfigError(f'axis_tuning frequency for {axis} = {f_axis} is outside '
                                  '[0.01, 100.0] Hz')
            per_tuning[axis] = AxisTuning(name, f_axis)
        limits: list[tuple[float, float] | None] = [None] * 6
        for axis, value in entries_of(self.soft_limits, 'soft_limits'):
            lo_s, colon, hi_s = value.partition(':')
            try:
                lo, hi = float(lo_s), float(hi_s)
            except ValueError:
                lo = hi = math.nan
            if not (colon and math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ConfigError(f'soft_limits entry for {axis} must be LOW:HIGH with '
                                  f'LOW < HIGH, got {value!r}')
            limits[AXES.index(axis)] = (lo, hi)
        object.__setattr__(self, 'shaped', tuple(AXES.index(a) for a in self.axes))
        object.__setattr__(self, 'shapers', tuple(per_shaper[a] for a in self.axes))
        object.__setattr__(self, 'tunings', tuple(per_tuning[a] for a in self.axes))
        object.__setattr__(self, 'travel_limits', tuple(limits))
        self._check_cross_fields()

    def _check_cross_fields(self) -> None:
        for axis, v, a in zip(AXES, self.max_velocity, self.max_acceleration, strict=True):
            if v / a > MAX_STOP_S:
                raise ConfigError(f'max_acceleration {a:g} on {axis} takes {v / a:.3g} s to stop '
                                  f'from its max_velocity {v:g}: at most {MAX_STOP_S:g} s (a '
                                  'timeout stop would take that long)')
        if self.drive_timeout_s < 2.0 / self.rate_hz:
            raise ConfigError(f'drive_timeout_s ({self.drive_timeout_s:g} s) must be at least two '
                              f'tick periods ({2.0 / self.rate_hz:g} s at {self.rate_hz:g} Hz): '
                              'every late tick would count as a stall and restart from zero')
        if self.min_length_m >= self.max_length_m:
            raise ConfigError(f'min_length_m ({self.min_length_m}) must be below max_length_m '
                              f'({self.max_length_m})')
        if any(t.name == 'double_pendulum' for t in self.tunings) and self.mass_ratio <= 0.0:
            raise ConfigError('mass_ratio must be > 0 for tuning double_pendulum')
        # every admissible design must exist and fit the tick rate: try the extremes now
        for shaper, tuning in set(zip(self.shapers, self.tunings, strict=True)):
            lengths = ((self.min_length_m, self.cable_length_m, self.max_length_m)
                       if tuning.follows_length else (self.cable_length_m,))
            for length in lengths:
                try:
                    kernel = self.design(shaper, tuning, length)
                except (ShaperDesignError, ValueError) as err:
                    where = f' at {length} m' if tuning.follows_length else ''
                    raise ConfigError(f'{shaper} cannot be designed{where}: {err}') from None
                check_rate(kernel, self.rate_hz)

    def mode_inputs(self, tuning: AxisTuning, length_m: float,
                    second_length_m: float | None = None) -> ModeInputs:
        """What the tuning registry needs for one axis at a design length [m]."""
        return ModeInputs(length_m=length_m + self.rigging_offset_m,
                          second_length_m=(self.second_length_m if second_length_m is None
                                           else second_length_m),
                          mass_ratio=self.mass_ratio, frequency_hz=tuning.frequency_hz,
                          duffing_epsilon=self.duffing_epsilon,
                          duffing_amplitude=self.duffing_amplitude)

    def design(self, shaper: str, tuning: AxisTuning, length_m: float,
               second_length_m: float | None = None) -> Kernel:
        """The kernel for one axis: ``shaper`` at every mode of ``tuning``, convolved.

        A length-following tuning measures its frequency, so a design that accepts Vtol at its
        design point is placed with a zero on the measured frequency instead (the registry's
        ``live_point``: three-piece on its upper zero, docs/theory.md 4.4).
        """
        modes = TUNING_BY_NAME[tuning.name].modes(self.mode_inputs(tuning, length_m,
                                                                   second_length_m))
        if shaper == 'none':  # shapes nothing, but reports the point it would be tuned to
            return designs.identity(frequency_hz=modes[0], damping_ratio=self.damping_ratio)
        live = designs.BY_NAME[shaper].live_point
        scale = live(self.vtol, self.damping_ratio) if live and tuning.follows_length else 1.0
        if scale > LIVE_MAX_SCALE:
            raise ShaperDesignError(
                f'{shaper} with its zero on the measured frequency is {scale:.3g} times as long '
                f'as its design at damping {self.damping_ratio:g}, vtol {self.vtol:g} (at most '
                f'{LIVE_MAX_SCALE:g}): use two-piece, or a lower damping')
        kernels = [designs.design(shaper, frequency_hz=f / scale, damping_ratio=self.damping_ratio,
                                  v_tol=self.vtol, derivatives=self.derivatives) for f in modes]
        kernel = kernels[0] if len(kernels) == 1 else convolve(*kernels, name=f'{shaper} x'
                                                                               f'{len(kernels)}')
        return self._with_lead(kernel)

    def _with_lead(self, kernel: Kernel) -> Kernel:
        """The kernel with the lead of ``lead_time_s`` last, if any (docs/theory.md 3.7)."""
        if self.lead_time_s <= 0.0:
            return kernel
        return Kernel(kernel.name, (*kernel.factors, Lead(self.lead_time_s)),
                      kernel.frequency_hz, kernel.damping_ratio, kernel.notes)

    def unshaped(self) -> tuple[int, ...]:
        """The shaped axes that run without a shaper: every one in bypass, else those whose
        shaper is ``none`` and that ``synchronize_axes`` does not give a kernel (an axis tuned
        like a shaped one takes that axis's kernel)."""
        if self.mode == 'bypass':
            return self.shaped
        shaped_tunings = {t for t, s in zip(self.tunings, self.shapers, strict=True)
                          if s != 'none'}
        return tuple(a for a, s, t in zip(self.shaped, self.shapers, self.tunings, strict=True)
                     if s == 'none' and not (self.synchronize_axes and t in shaped_tunings))

    def fallback_design(self, tuning: AxisTuning) -> Kernel:
        """The stale-length fallback: a two-piece smoother at the lowest frequency the length
        range allows (``max_length_m``), which keeps V below 4.72 % for every shorter cable
        (docs/theory.md 3.2)."""
        inputs = self.mode_inputs(tuning, self.max_length_m)
        if tuning.name == 'double_pendulum':
            low = double_pendulum_hz(hook_length_m=inputs.length_m,
                                     rigging_length_m=inputs.second_length_m,
                                     mass_ratio=inputs.mass_ratio)[0]
        else:
            low = TUNING_BY_NAME[tuning.name].modes(inputs)[0]
        return self._with_lead(designs.two_piece(frequency_hz=low,
                                                 damping_ratio=self.damping_ratio))

    def settle_s(self) -> float:
        """The longest time any admissible kernel takes to settle [s] (replay and filter tails)."""
        worst = 0.0
        for shaper, tuning in set(zip(self.shapers, self.tunings, strict=True)):
            worst = max(worst, self.design(shaper, tuning, self.max_length_m).duration_s)
            if tuning.follows_length:
                worst = max(worst, self.fallback_design(tuning).duration_s)
        return worst


SPECS: Final = specs_of(SmootherConfig)
BY_NAME: Final = {s.name: s for s in SPECS}


_SHAPING_ORDER: Final = ('mode', 'shaper', 'axis_shapers', 'synchronize_axes', 'axis_tuning',
                         'tuning')
SHAPING_OFF: Final = frozenset(_SHAPING_ORDER)
"""The parameters whose weakening (:func:`weakened`) is shaping switched off, which the engine's
status reports as long as it lasts (an axis left without a partner's kernel by
``synchronize_axes`` or the tunings, too)."""


def weakenings(old: SmootherConfig, new: SmootherConfig) -> list[str]:
    """What a configuration change weakens in the command path, one line each naming the
    parameter with its old and new values (:func:`weakened`).  smoother_node logs each at
    WARN."""
    return [f'{name}: {getattr(old, name)!r} -> {getattr(new, name)!r} ({why})'
            for name, why in weakened(old, new)]


def weakened(old: SmootherConfig, new: SmootherConfig) -> list[tuple[str, str]]:
    """(parameter, why) for each way ``new`` weakens the command path against ``old``:
    shaping switched off (bypass, shaper none, an axis no longer shaped), limits raised, a
    longer command, drive or length timeout, a larger vtol, the distance correction off, soft
    limits widened or removed, a smaller soft-limit margin, a wider window of plausible cable
    lengths.  (A change of tuning is not judged: the engine cannot tell a mistuning.)"""
    out = []

    def line(name: str, why: str) -> None:
        out.append((name, why))

    # (an axis newly listed in axes was passed through before: nothing is switched off on it)
    off = set(new.unshaped()) - set(old.unshaped()) - (set(new.shaped) - set(old.shaped))
    if new.mode == 'bypass' and old.mode != 'bypass':
        line('mode', 'shaping off')
    elif off:  # named by the parameter that changed (SHAPING_OFF's order)
        changed = [n for n in _SHAPING_ORDER if getattr(old, n) != getattr(new, n)]
        line(changed[0] if changed else 'shaper', 'shaping off on '
             + ', '.join(AXES[a] for a in sorted(off)))
    if set(old.shaped) - set(new.shaped):
        line('axes', 'no longer shaped: ' + ', '.join(AXES[a] for a in sorted(
            set(old.shaped) - set(new.shaped))))
    for name in ('max_velocity', 'max_acceleration'):
        raised = [AXES[i] for i, (a, b) in enumerate(zip(getattr(old, name), getattr(new, name),
                                                         strict=True)) if b > a]
        if raised:
            line(name, 'raised on ' + ', '.join(raised))
    if new.command_timeout_s > old.command_timeout_s:
        line('command_timeout_s', 'a lost operator is noticed later')
    if new.drive_timeout_s > old.drive_timeout_s:
        line('drive_timeout_s', 'longer gaps are caught up as if the drive still held its command')
    if new.vtol > old.vtol:
        line('vtol', 'more residual swing tolerated by the designs that take it')
    if ((new.length_timeout_s == 0.0) != (old.length_timeout_s == 0.0) and (
            new.length_timeout_s == 0.0)) or (old.length_timeout_s > 0.0
                                             and new.length_timeout_s > old.length_timeout_s):
        line('length_timeout_s', 'a stale length is trusted longer')
    if old.conserve_distance and not new.conserve_distance:
        line('conserve_distance', 'retunes may move the stop point')
    for i, (a, b) in enumerate(zip(old.travel_limits, new.travel_limits, strict=True)):
        if a is not None and (b is None or b[0] < a[0] or b[1] > a[1]):
            line('soft_limits', f'{AXES[i]} widened or removed')
    if new.soft_limit_margin < old.soft_limit_margin and any(new.travel_limits):
        line('soft_limit_margin', 'stops nearer the soft limits')
    if new.min_length_m < old.min_length_m:
        line('min_length_m', 'shorter cable readings are believed')
    if new.max_length_m > old.max_length_m:
        line('max_length_m', 'longer cable readings are believed')
    return out
