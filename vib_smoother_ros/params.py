"""The smoother's parameters: one table, the single source for the node, config files and README.

Standard library only.  Ranges here are enforced twice: by rclpy through the parameter
descriptors the node builds from this table, and by
:meth:`vib_smoother_ros.shaping.config.SmootherConfig.from_mapping`, which also checks the
cross-field rules (``min_length_m < max_length_m``, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

AXES: Final = ('linear.x', 'linear.y', 'linear.z', 'angular.x', 'angular.y', 'angular.z')
SHAPER_NAMES: Final = ('none', 'zv', 'zvd', 'mzv', 'ei', 'mei', 'two-hump-ei', 'three-hump-ei',
                       'one-piece', 'two-piece', 'three-piece', 'four-piece')
TUNINGS: Final = ('pendulum', 'frequency', 'double_pendulum', 'slung_load', 'duffing')
MODES: Final = ('shaping', 'bypass')

Value = bool | int | float | str | tuple[float, ...] | tuple[str, ...]


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """One parameter: name, default, description with unit, range or choices."""

    name: str
    default: Value
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False


def _six(v: float) -> tuple[float, ...]:
    return (v,) * 6


SPECS: Final[tuple[ParamSpec, ...]] = (
    ParamSpec('shaper', 'two-piece', 'shaper or smoother for the shaped axes', choices=SHAPER_NAMES),
    ParamSpec('damping_ratio', 0.0, 'design damping ratio of the swing mode [-]', 0.0, 0.95),
    ParamSpec('vtol', 0.05, 'tolerable residual vibration for EI-type and three-piece [-]',
              0.001, 0.5),
    ParamSpec('derivatives', 1, 'order of the two-piece family: 1 two-piece, 2 s2D, 3 s3D [-]',
              1, 8),
    ParamSpec('rate_hz', 100.0, 'output (tick) rate of cmd_vel_smoothed [Hz]', 1.0, 1000.0,
              read_only=True),
    ParamSpec('axes', ('linear.x', 'linear.y'),
              'shaped Twist axes (linear.x ... angular.z); the others pass through with limits'),
    ParamSpec('axis_shapers', '',
              'per-axis shaper overrides, e.g. "angular.z=zv,linear.x=three-piece"; "" for none'),
    ParamSpec('tuning', 'pendulum', 'frequency source: pendulum (sqrt(g/L)), frequency, '
              'double_pendulum (both modes), slung_load, duffing', choices=TUNINGS),
    ParamSpec('axis_tuning', '', 'per-axis tuning overrides, e.g. "angular.z=frequency:2.5" '
              '(TUNING[:HZ], HZ for frequency and duffing); "" for none'),
    ParamSpec('frequency_hz', 0.5, 'design frequency when tuning is frequency or duffing [Hz]',
              0.01, 100.0),
    ParamSpec('cable_length_m', 5.0, 'cable length used until a cable_length measurement arrives '
              '(and the hook cable of a double pendulum) [m]', 0.05, 500.0),
    ParamSpec('second_length_m', 1.0, 'hook-to-payload rigging length of a double pendulum [m]',
              0.05, 100.0),
    ParamSpec('mass_ratio', 1.0, 'payload/hook mass (double_pendulum) or load/vehicle mass '
              '(slung_load) [-]', 0.0, 100.0),
    ParamSpec('duffing_epsilon', 0.0, 'cubic stiffness ratio eps of the Duffing mode [1/unit^2]',
              -10.0, 10.0),
    ParamSpec('duffing_amplitude', 0.0, 'expected vibration amplitude of the Duffing mode [unit]',
              0.0, 100.0),
    ParamSpec('rigging_offset_m', 0.0, 'added to every hook-cable length (the hook and its '
              'rigging below the measured cable) [m]', 0.0, 50.0),
    ParamSpec('min_length_m', 0.5, 'smallest plausible cable length; lower readings refused [m]',
              0.05, 500.0),
    ParamSpec('max_length_m', 60.0, 'largest plausible cable length; higher readings refused [m]',
              0.05, 500.0),
    ParamSpec('max_length_rate_mps', 2.0, 'fastest believable length change; faster jumps are '
              'slewed at this rate [m/s]', 0.001, 100.0),
    ParamSpec('length_timeout_s', 2.0, 'age after which a length stream counts as stale and the '
              'length-tuned axes fall back to a two-piece smoother at max_length_m (0: never) [s]',
              0.0, 3600.0),
    ParamSpec('max_velocity', _six(1.0), 'per-axis speed limit, Twist order [m/s, rad/s]',
              0.0, 100.0),
    ParamSpec('max_acceleration', _six(0.5), 'per-axis acceleration limit, Twist order '
              '[m/s^2, rad/s^2]', 1e-6, 1000.0),
    ParamSpec('deadband', _six(0.0), 'per-axis deadband on the operator command, Twist order '
              '[m/s, rad/s]', 0.0, 10.0),
    ParamSpec('command_timeout_s', 0.5, 'no command for this long: shaped stop to zero [s]',
              0.01, 60.0),
    ParamSpec('mode', 'shaping', 'shaping, or bypass (limits only)', choices=MODES),
    ParamSpec('synchronize_axes', True, 'give every shaped axis the longest kernel, so diagonal '
              'moves stay on their line'),
    ParamSpec('use_stamped', False, 'TwistStamped in and out instead of Twist', read_only=True),
)

BY_NAME: Final = {s.name: s for s in SPECS}
NODE_ONLY: Final = frozenset({'use_stamped'})


def defaults() -> dict[str, Value]:
    """Every parameter at its default."""
    return {s.name: s.default for s in SPECS}
