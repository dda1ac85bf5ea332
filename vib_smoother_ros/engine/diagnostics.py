"""The engine status as diagnostic entries (level, name, message, key/values), ROS-free.

Following diagnostic_updater's conventions: status names are ``"<node>: <task>"`` with the node's
fully qualified name (two smoothers in two namespaces never collide), every status carries the
``hardware_id``, booleans are written ``true``/``false``, and a ``tick rate`` status reports the
expected against the measured rate in diagnostic_updater's frequency-status keys.  Levels mean
something: a normal release (the operator letting go, a command timeout) is OK; shaping switched
off (in bypass, or an axis with shaper none, at rest too), a configuration weaker than the one
configured at start (raised limits and the like, :func:`~.config.weakened`), a stale or refused
cable length, a soft-limit hold, a stall, a clock jump or an overloaded tick are WARN and say
why; a latched e-stop, an engine fault or a second publisher on the output topic are ERROR.
smoother_node publishes them as diagnostic_msgs/DiagnosticArray and offline replay writes the
same entries into its output bag (:mod:`vib_smoother_ros.codec`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from vib_smoother_ros.engine.smoother import EngineStatus

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
RATE_TOLERANCE: Final = 0.05  # frequency status: WARN below (1 - tolerance) x the target


@dataclass(frozen=True, slots=True)
class Entry:
    """One diagnostic status."""

    level: int
    name: str
    message: str
    values: dict[str, str]
    hardware_id: str = ''


def text(value: object) -> str:
    """A diagnostic value as text: booleans as ``true``/``false``, floats to 6 digits."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return 'nan' if math.isnan(value) else f'{value:.6g}'
    return str(value)


def entries(status: EngineStatus, name: str, *, hardware_id: str = 'vib_smoother',
            counters: Mapping[str, int] | None = None,
            conditions: Sequence[tuple[int, str]] = (),
            rate: tuple[float, float, float] | None = None,
            extra: Mapping[str, str] | None = None) -> list[Entry]:
    """One entry for the engine, one for the tick rate, and one per shaped (or limited) axis.

    ``conditions`` are the caller's (level, why) findings (timing, stalls, faults, a second
    publisher); ``rate`` is (measured Hz, target Hz, window s); ``extra`` adds values to the
    engine entry (the live frequency estimate).
    """
    found = list(conditions)
    if status.latched:
        found.append((ERROR, 'e-stop latched'))
    if any(a.mode == 'bypass' for a in status.axes):
        found.append((WARN, 'shaping off: mode bypass'))
    elif status.unshaped:
        found.append((WARN, f'shaping off: shaper none on {", ".join(status.unshaped)}'))
    stale = any(a.fallback for a in status.axes)
    if stale:
        found.append((WARN, 'cable length stale: robust fallback design'))
    if status.length_param_ignored:  # (said "a stream is live" while the fallback was in force)
        found.append((WARN, 'cable_length_m ignored: ' + (
            'the fallback stands in for the stale stream' if stale
            else 'a cable_length stream is live')))
    for a in status.axes:
        if a.holding:
            found.append((WARN, f'soft limit holds {a.axis}'))
    if found:
        level = max(lv for lv, _ in found)
        msg = '; '.join(why for lv, why in found if lv == level)
    elif status.halted:
        level, msg = OK, 'inactive: shaped stop'
    elif status.idle:
        level, msg = OK, 'idle'
    else:
        level, msg = OK, 'stopping: no command' if status.timed_out else 'shaping'
    values = {'timed_out': status.timed_out, 'latched': status.latched,
              'release_pending': status.release_pending, 'halted': status.halted,
              'refused_commands': status.refused_commands,
              'refused_stamps': status.refused_stamps,
              'refused_lengths': status.refused_lengths, 'refused_moves': status.refused_moves,
              'last_refusal': status.last_refusal,
              'ignored_while_latched': status.ignored_while_latched,
              'output_clamped': status.output_clamped, 'output_slewed': status.output_slewed,
              **(counters or {})}
    out = [Entry(level, f'{name}: engine', msg,
                 {**{k: text(v) for k, v in values.items()}, **(extra or {})}, hardware_id)]
    if rate is not None:
        measured, target, window = rate
        low = measured < (1.0 - RATE_TOLERANCE) * target
        out.append(Entry(
            WARN if low else OK, f'{name}: tick rate',
            'Frequency too low' if low else 'Desired frequency met',
            {'Actual frequency (Hz)': text(measured), 'Target frequency (Hz)': text(target),
             'Tolerance (%)': text(100.0 * RATE_TOLERANCE),
             'Duration of window (s)': text(window)}, hardware_id))
    for a in status.axes:
        if a.mode == 'pass-through' and not a.limiting:
            continue
        vals = {'mode': a.mode, 'shaper': a.shaper, 'frequency_hz': a.frequency_hz,
                'damping_ratio': a.damping_ratio, 'delay_s': a.delay_s,
                'duration_s': a.duration_s, 'length_m': a.length_m,
                'length_age_s': a.length_age_s, 'fallback': a.fallback,
                'limiting': a.limiting, 'distance_shift': a.distance_shift,
                'stop_distance': a.stop_distance, 'correction': a.correction,
                'distance_to_go': a.distance_to_go, 'position': a.position,
                'stop_position': a.stop_position, 'holding': a.holding,
                'look_ahead': a.look_ahead}
        why = [w for w, flag in (('shaping off', a.axis in status.unshaped),
                                 ('robust fallback design', a.fallback),
                                 ('soft limit holds the command', a.holding)) if flag]
        out.append(Entry(WARN if why else OK, f'{name}: {a.axis}',
                         f'{a.mode}, {a.shaper}' + (f': {"; ".join(why)}' if why else ''),
                         {k: text(v) for k, v in vals.items()}, hardware_id))
    return out
