"""The engine status as diagnostic entries (level, name, message, key/values), ROS-free.

The node turns them into diagnostic_msgs/DiagnosticArray; offline replay writes the same entries
into its output bag, so both report identically.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from vib_smoother_ros.shaping.smoother import EngineStatus

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels


@dataclass(frozen=True, slots=True)
class Entry:
    """One diagnostic status."""

    level: int
    name: str
    message: str
    values: dict[str, str]


def entries(status: EngineStatus, name: str, extra: dict[str, int] | None = None
            ) -> list[Entry]:
    """One entry for the engine (with ``extra`` counters of the caller's) and one per shaped (or
    limited) axis."""
    if status.latched:
        level, msg = ERROR, 'e-stop latched'
    elif status.timed_out and not status.idle:
        level, msg = WARN, 'command timeout: shaped stop'
    elif any(a.fallback for a in status.axes):
        level, msg = WARN, 'cable length stale: robust fallback design'
    else:
        level, msg = OK, 'idle' if status.idle else 'shaping'
    counters = {'timed_out': status.timed_out, 'latched': status.latched,
                'release_pending': status.release_pending,
                'refused_commands': status.refused_commands,
                'refused_stamps': status.refused_stamps,
                'refused_lengths': status.refused_lengths,
                'ignored_while_latched': status.ignored_while_latched,
                'output_slewed': status.output_slewed, **(extra or {})}
    out = [Entry(level, f'{name}: engine', msg, {k: str(v) for k, v in counters.items()})]
    for a in status.axes:
        if a.mode == 'pass-through' and not a.limiting:
            continue
        vals = {'mode': a.mode, 'shaper': a.shaper, 'frequency_hz': f'{a.frequency_hz:.6g}',
                'damping_ratio': f'{a.damping_ratio:.4g}', 'delay_s': f'{a.delay_s:.6g}',
                'duration_s': f'{a.duration_s:.6g}', 'length_m': f'{a.length_m:.6g}',
                'length_age_s': f'{a.length_age_s:.3f}', 'fallback': str(a.fallback),
                'limiting': str(a.limiting), 'distance_shift': f'{a.distance_shift:.6g}'}
        out.append(Entry(WARN if (a.fallback or a.limiting) else OK, f'{name}: {a.axis}',
                         a.mode, vals))
    return out
