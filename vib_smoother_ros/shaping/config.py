"""Validated smoother configuration, built from the flat parameter names of :mod:`params`.

``SmootherConfig.from_mapping`` checks a whole candidate configuration at once (types, ranges,
choices, cross-field rules) and raises :class:`ConfigError` naming the field; the node calls it in
its on-set callback and applies the result atomically in its post-set callback.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from vib_smoother_ros.params import AXES, BY_NAME, MODES, SHAPER_NAMES, TUNINGS, Value, defaults
from vib_smoother_ros.shaping import designs
from vib_smoother_ros.shaping.kernels import Kernel, ShaperDesignError, convolve
from vib_smoother_ros.shaping.tuning import double_pendulum_hz, pendulum_hz, slung_load_hz

if TYPE_CHECKING:
    from collections.abc import Mapping


LENGTH_TUNINGS = frozenset({'pendulum', 'double_pendulum', 'slung_load'})  # follow cable_length


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the parameter and its value."""


def _number(name: str, value: object) -> float:
    spec = BY_NAME[name]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f'{name} must be a number, got {value!r}')
    x = float(value)
    if not math.isfinite(x) or (spec.lo is not None and x < spec.lo) or (
            spec.hi is not None and x > spec.hi):
        raise ConfigError(f'{name} = {value!r} is outside [{spec.lo}, {spec.hi}]')
    return x


def _choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise ConfigError(f'{name} = {value!r} is not one of {", ".join(choices)}')
    return str(value)


def _six(name: str, value: object) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != 6:
        raise ConfigError(f'{name} must list 6 values in Twist order {AXES}, got {value!r}')
    return tuple(_number(name, v) for v in value)


@dataclass(frozen=True, slots=True)
class SmootherConfig:
    """Everything the streaming engine needs; see :mod:`vib_smoother_ros.params` for meanings."""

    shaper: str
    damping_ratio: float
    vtol: float
    derivatives: int
    rate_hz: float
    shaped: tuple[int, ...]  # indices into AXES
    axis_shapers: tuple[str, ...]  # one per entry of shaped
    axis_tunings: tuple[tuple[str, float], ...]  # (tuning, frequency_hz), one per entry of shaped
    tuning: str
    frequency_hz: float
    cable_length_m: float
    second_length_m: float
    mass_ratio: float
    duffing_epsilon: float
    duffing_amplitude: float
    rigging_offset_m: float
    min_length_m: float
    max_length_m: float
    max_length_rate_mps: float
    length_timeout_s: float
    max_velocity: tuple[float, ...]
    max_acceleration: tuple[float, ...]
    deadband: tuple[float, ...]
    command_timeout_s: float
    mode: str
    synchronize_axes: bool

    @classmethod
    def from_mapping(cls, values: Mapping[str, Value] | None = None) -> SmootherConfig:
        """Validate a full or partial mapping of parameter values (missing ones take defaults).

        Raises
        ------
        ConfigError
            Naming the first invalid field, with its value and the valid range or choices.
        """
        v = defaults()
        unknown = sorted(set(values or {}) - set(v))
        if unknown:
            raise ConfigError(f'unknown parameter(s): {", ".join(unknown)}')
        v.update(values or {})
        axes = v['axes']
        if not isinstance(axes, list | tuple) or len(set(axes)) != len(axes):
            raise ConfigError(f'axes must be a list of distinct axis names, got {axes!r}')
        for a in axes:
            _choice('axes', a, AXES)
        shaper = _choice('shaper', v['shaper'], SHAPER_NAMES)
        per_axis = dict.fromkeys(axes, shaper)
        spec = v['axis_shapers']
        if not isinstance(spec, str):
            raise ConfigError(f'axis_shapers must be a string like "angular.z=zv", got {spec!r}')
        for item in filter(None, (x.strip() for x in spec.split(','))):
            axis, sep, name = (x.strip() for x in item.partition('='))
            if not sep or axis not in per_axis:
                raise ConfigError(f'axis_shapers entry {item!r} must be AXIS=SHAPER with AXIS '
                                  f'one of the shaped axes {list(axes)}')
            per_axis[axis] = _choice('axis_shapers', name, SHAPER_NAMES)
        tuning = _choice('tuning', v['tuning'], TUNINGS)
        frequency = _number('frequency_hz', v['frequency_hz'])
        tunings = dict.fromkeys(axes, (tuning, frequency))
        spec = v['axis_tuning']
        if not isinstance(spec, str):
            raise ConfigError(f'axis_tuning must be a string like "angular.z=frequency:2.5", '
                              f'got {spec!r}')
        for item in filter(None, (x.strip() for x in spec.split(','))):
            axis, sep, rest = (x.strip() for x in item.partition('='))
            name, colon, hz = (x.strip() for x in rest.partition(':'))
            if not sep or axis not in tunings:
                raise ConfigError(f'axis_tuning entry {item!r} must be AXIS=TUNING[:HZ] with '
                                  f'AXIS one of the shaped axes {list(axes)}')
            try:
                f_axis = _number('frequency_hz', float(hz)) if colon else frequency
            except ValueError:
                raise ConfigError(f'axis_tuning entry {item!r}: {hz!r} is not a frequency') from None
            tunings[axis] = (_choice('axis_tuning', name, TUNINGS), f_axis)
        deriv = v['derivatives']
        if isinstance(deriv, bool) or not isinstance(deriv, int) or not 1 <= deriv <= 8:
            raise ConfigError(f'derivatives must be an integer in [1, 8], got {deriv!r}')
        for flag in ('synchronize_axes', 'use_stamped'):
            if not isinstance(v[flag], bool):
                raise ConfigError(f'{flag} must be true or false, got {v[flag]!r}')
        cfg = cls(
            shaper=shaper, damping_ratio=_number('damping_ratio', v['damping_ratio']),
            vtol=_number('vtol', v['vtol']), derivatives=deriv,
            rate_hz=_number('rate_hz', v['rate_hz']),
            shaped=tuple(AXES.index(str(a)) for a in axes),
            axis_shapers=tuple(per_axis[a] for a in axes),
            axis_tunings=tuple(tunings[a] for a in axes), tuning=tuning, frequency_hz=frequency,
            cable_length_m=_number('cable_length_m', v['cable_length_m']),
            second_length_m=_number('second_length_m', v['second_length_m']),
            mass_ratio=_number('mass_ratio', v['mass_ratio']),
            duffing_epsilon=_number('duffing_epsilon', v['duffing_epsilon']),
            duffing_amplitude=_number('duffing_amplitude', v['duffing_amplitude']),
            rigging_offset_m=_number('rigging_offset_m', v['rigging_offset_m']),
            min_length_m=_number('min_length_m', v['min_length_m']),
            max_length_m=_number('max_length_m', v['max_length_m']),
            max_length_rate_mps=_number('max_length_rate_mps', v['max_length_rate_mps']),
            length_timeout_s=_number('length_timeout_s', v['length_timeout_s']),
            max_velocity=_six('max_velocity', v['max_velocity']),
            max_acceleration=_six('max_acceleration', v['max_acceleration']),
            deadband=_six('deadband', v['deadband']),
            command_timeout_s=_number('command_timeout_s', v['command_timeout_s']),
            mode=_choice('mode', v['mode'], MODES),
            synchronize_axes=bool(v['synchronize_axes']),
        )
        cfg._check_cross_fields()
        return cfg

    def _check_cross_fields(self) -> None:
        if self.min_length_m >= self.max_length_m:
            raise ConfigError(f'min_length_m ({self.min_length_m}) must be below max_length_m '
                              f'({self.max_length_m})')
        if any(t == 'double_pendulum' for t, _ in self.axis_tunings) and self.mass_ratio <= 0.0:
            raise ConfigError('mass_ratio must be > 0 for tuning double_pendulum')
        # every admissible design must exist and fit the tick rate: try the extremes now
        for length in (self.min_length_m, self.cable_length_m, self.max_length_m):
            for shaper, (tuning, f_hz) in set(zip(self.axis_shapers, self.axis_tunings,
                                                  strict=True)):
                try:
                    kernel = self.design(shaper, length, tuning=tuning, frequency_hz=f_hz)
                except (ShaperDesignError, ValueError) as err:
                    raise ConfigError(f'{shaper} cannot be designed at {length} m: {err}') from None
                f_top = max(abs(f.pole.imag) for f in kernel.factors) / (2.0 * math.pi)
                if kernel.name != 'none' and f_top > self.rate_hz / 4.0:
                    raise ConfigError(f'rate_hz = {self.rate_hz} is too low for a {f_top:.3g} Hz '
                                      'mode: use at least 4 samples per period (20 advised)')

    def design(self, shaper: str, length_m: float, second_length_m: float | None = None,
               *, robust: bool = False, tuning: str | None = None,
               frequency_hz: float | None = None) -> Kernel:
        """The kernel for one axis at the given cable length(s) [m].

        ``tuning`` and ``frequency_hz`` default to the configuration's (an axis may override them
        with ``axis_tuning``).  ``robust`` gives the stale-length fallback: a two-piece smoother at
        ``max_length_m``, the lowest frequency of the range, which keeps V below 4.72 % for every
        shorter cable (theory.md 4.5.1).
        """
        tuning = tuning or self.tuning
        f_hz = self.frequency_hz if frequency_hz is None else frequency_hz
        if robust:  # two-piece at the lowest frequency the configured length range allows
            low = self._mode_frequencies(tuning, self.max_length_m, second_length_m)[0]
            return designs.two_piece(frequency_hz=low, damping_ratio=self.damping_ratio)
        if shaper == 'none':
            return designs.identity()
        kw = {'damping_ratio': self.damping_ratio, 'v_tol': self.vtol,
              'derivatives': self.derivatives}
        if tuning == 'frequency':
            return designs.design(shaper, frequency_hz=f_hz, **kw)
        if tuning == 'duffing':
            return designs.duffing(frequency_hz=f_hz, epsilon=self.duffing_epsilon,
                                   amplitude=self.duffing_amplitude,
                                   damping_ratio=self.damping_ratio)
        modes = self._mode_frequencies(tuning, length_m, second_length_m)
        kernels = [designs.design(shaper, frequency_hz=f, **kw) for f in modes]
        return kernels[0] if len(kernels) == 1 else convolve(*kernels, name=f'{shaper} x2')

    def _mode_frequencies(self, tuning: str, length_m: float, second_length_m: float | None
                          ) -> tuple[float, ...]:
        """Mode frequencies [Hz] a length-following tuning designs for, low mode first."""
        total = length_m + self.rigging_offset_m
        if tuning == 'slung_load':
            return (slung_load_hz(length_m=total, mass_ratio=self.mass_ratio),)
        if tuning == 'double_pendulum':
            return double_pendulum_hz(hook_length_m=total, rigging_length_m=(
                second_length_m or self.second_length_m), mass_ratio=self.mass_ratio)
        return (pendulum_hz(length_m=total),)
