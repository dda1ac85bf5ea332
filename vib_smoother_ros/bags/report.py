"""Reports on replayed or recorded bags: per move, the swing metrics of the plant library.

A *run* in a bag is a topic prefix P with both ``P/cmd_vel_smoothed`` (what reached the drive)
and ``P/joint_states`` (the plant): ``''`` for an offline replay, ``/shaped`` and ``/raw`` for
the live demo.  A run whose prefix is ``/raw`` is the unshaped reference; the others are compared
with it.  Moves are the spans where the operator's ``/cmd_vel`` is non-zero, merged across
pauses shorter than ``MERGE_GAP_S``; each move's window runs to the next move's start.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from vib_smoother_ros.bags.io import BagError, decode, read_messages
from vib_smoother_ros.params import AXES
from vib_smoother_ros.plants.metrics import move_metrics, reduction

if TYPE_CHECKING:
    from vib_smoother_ros.shaping.kernels import FloatArray

MERGE_GAP_S = 2.0
REFERENCE = '/raw'
_NS = 1e9


@dataclass(slots=True)
class Run:
    """One run's time series (times in seconds from the bag start)."""

    prefix: str
    t_cmd: FloatArray
    cmd: FloatArray  # (n, 6) drive command
    t_swing: FloatArray
    swing: FloatArray
    cable: FloatArray
    moves: list[dict[str, float]] = field(default_factory=list)


def _vec(msg: Any) -> list[float]:
    return [msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x, msg.angular.y,
            msg.angular.z]


def _swing_of(names: list[str], pos: FloatArray) -> float:
    if 'tip_deflection' in names:
        return abs(float(pos[names.index('tip_deflection')]))
    sx = float(pos[names.index('swing_x')]) if 'swing_x' in names else 0.0
    sy = float(pos[names.index('swing_y')]) if 'swing_y' in names else 0.0
    return float(np.hypot(sx, sy))


def load_runs(path: str | Path) -> tuple[FloatArray, FloatArray, list[Run]]:
    """Operator command times and values, and every run of the bag.

    Raises
    ------
    BagError
        When the bag has no ``/cmd_vel`` or no run (no ``cmd_vel_smoothed`` + ``joint_states``).
    """
    msgs = read_messages(path)
    topics = {m.topic for m in msgs}
    if '/cmd_vel' not in topics:
        raise BagError(f'{path}: no /cmd_vel (operator command) in the bag')
    prefixes = sorted(t[: -len('/cmd_vel_smoothed')] for t in topics
                      if t.endswith('/cmd_vel_smoothed') and
                      t[: -len('/cmd_vel_smoothed')] + '/joint_states' in topics)
    if not prefixes:
        raise BagError(f'{path}: no run to report (needs <prefix>/cmd_vel_smoothed and '
                       f'<prefix>/joint_states; has {", ".join(sorted(topics))})')
    t0 = min(m.stamp_ns for m in msgs)
    op = [(m.stamp_ns, _vec(decode(m))) for m in msgs if m.topic == '/cmd_vel']
    runs = []
    for p in prefixes:
        cmds = [(m.stamp_ns, _vec(decode(m))) for m in msgs if m.topic == p + '/cmd_vel_smoothed']
        t_s, sw, cable = [], [], []
        for m in msgs:
            if m.topic == p + '/joint_states':
                js = decode(m)
                names = list(js.name)
                t_s.append(m.stamp_ns)
                sw.append(_swing_of(names, js.position))
                cable.append(float(js.position[names.index('cable_length')])
                             if 'cable_length' in names else np.nan)
        runs.append(Run(p, (np.array([c[0] for c in cmds]) - t0) / _NS,
                        np.array([c[1] for c in cmds]), (np.array(t_s) - t0) / _NS,
                        np.array(sw), np.array(cable)))
    return (np.array([o[0] for o in op]) - t0) / _NS, np.array([o[1] for o in op]), runs


def moves_of(t: FloatArray, cmd: FloatArray) -> list[tuple[float, float]]:
    """(start, end) of each operator move [s], merged across short pauses."""
    active = np.any(np.abs(cmd) > 1e-9, axis=1)
    spans: list[list[float]] = []
    for k in np.flatnonzero(active):
        end = t[k + 1] if k + 1 < t.size else t[k]
        if spans and t[k] - spans[-1][1] < MERGE_GAP_S:
            spans[-1][1] = end
        else:
            spans.append([t[k], end])
    return [(a, b) for a, b in spans]


@dataclass(frozen=True, slots=True)
class Report:
    """``summary`` is JSON-ready; ``runs`` and ``operator`` are the series behind it."""

    summary: dict[str, Any]
    runs: list[Run]
    operator: tuple[FloatArray, FloatArray]


def report(path: str | Path) -> Report:
    """Per-move metrics of every run, and the reduction against the unshaped reference."""
    t_op, op, runs = load_runs(path)
    moves = moves_of(t_op, op)
    if not moves:
        raise BagError(f'{path}: the operator command is zero throughout: no move to report')
    ends = [m[0] for m in moves[1:]] + [max(r.t_swing[-1] for r in runs)]
    for r in runs:
        for (start, stop), until in zip(moves, ends, strict=True):
            c = (r.t_cmd >= start) & (r.t_cmd < until)
            s = (r.t_swing >= start) & (r.t_swing < until)
            if c.sum() < 3 or s.sum() < 3:
                continue
            tc, cmd = r.t_cmd[c], r.cmd[c]
            # swing resampled onto the command ticks, so both windows line up
            swing = np.interp(tc, r.t_swing[s], r.swing[s])
            m = move_metrics(tc, swing, cmd).as_dict()
            active = np.flatnonzero(np.any(np.abs(cmd) > 1e-9, axis=1))
            m['added_delay_s'] = float(tc[active[-1]] - stop) if active.size else 0.0
            m.update(start_s=float(start), operator_end_s=float(stop))
            r.moves.append(m)
    ref = next((r for r in runs if r.prefix == REFERENCE), None)
    out: dict[str, Any] = {'bag': str(path), 'moves': len(moves), 'runs': {}}
    for r in runs:
        entry: dict[str, Any] = {'moves': r.moves}
        if ref is not None and r is not ref:
            entry['reduction'] = [reduction(a['residual_swing'], b['residual_swing'])
                                  for a, b in zip(ref.moves, r.moves, strict=False)]
        out['runs'][r.prefix or '/'] = entry
    return Report(out, runs, (t_op, op))


def format_report(report_: Report) -> str:
    """A readable table per run."""
    rep = report_.summary
    lines = [f'{rep["bag"]}: {rep["moves"]} move(s)']
    for name, entry in rep['runs'].items():
        lines.append(f'  run {name}:')
        lines.append('    move  start[s]  residual  peak   settle[s]  move[s]  delay[s]  '
                     'peak acc  reduction')
        reds = entry.get('reduction', [])
        for i, m in enumerate(entry['moves']):
            red = f'{100 * reds[i]:7.1f} %' if i < len(reds) else '      -'
            lines.append(f'    {i + 1:4d}  {m["start_s"]:8.2f}  {m["residual_swing"]:8.4f}  '
                         f'{m["peak_swing"]:.4f}  {m["settling_time_s"]:9.2f}  '
                         f'{m["move_time_s"]:7.2f}  {m["added_delay_s"]:8.2f}  '
                         f'{m["peak_acceleration"]:8.3f}  {red}')
    return '\n'.join(lines)


def plot_report(report_: Report, png: str) -> None:
    """Command in and out, swing and cable length over time: what an engineer looks at first."""
    from vib_smoother_ros.plots import plt  # matplotlib only when a plot is asked for

    rep = report_.summary
    t_op, op = report_.operator
    runs = report_.runs
    fig, axs = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    used = [i for i in range(6) if np.any(op[:, i] != 0.0)]
    for i in used:
        axs[0].step(t_op, op[:, i], where='post', color='k', lw=1.0,
                    label=f'operator {AXES[i]}')
    for r in runs:
        for i in used:
            axs[0].plot(r.t_cmd, r.cmd[:, i], lw=1.6, label=f'{r.prefix or "smoothed"} '
                        f'{AXES[i]}')
        axs[1].plot(r.t_swing, r.swing, lw=1.4, label=r.prefix or 'replay')
        if np.any(np.isfinite(r.cable)):
            axs[2].plot(r.t_swing, r.cable, lw=1.4, label=r.prefix or 'replay')
    axs[0].set_ylabel('command')
    axs[1].set_ylabel('swing [rad]')
    axs[2].set_ylabel('cable length [m]')
    axs[2].set_xlabel('time [s]')
    for a in axs:
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc='upper right')
    name = Path(rep['bag']).name
    red = [e['reduction'] for e in rep['runs'].values() if 'reduction' in e]
    title = f'{name}: ' + (f'residual swing reduced by {100 * np.mean(red[0]):.1f} % '
                           '(mean over moves)' if red and red[0] else 'replay')
    axs[0].set_title(title)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
