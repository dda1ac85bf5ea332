"""Reports on replayed or recorded bags: per move and run, the swing and travel figures.

A *run* is a topic prefix P with both ``P/cmd_vel_smoothed`` (what reached the drive) and
``P/joint_states`` (the plant): ``''`` for an offline replay, ``/shaped`` and ``/raw`` for the live
demo.  A run under ``/raw`` is the unshaped reference; the others get their reduction against it.

A *move* is a span where the operator's ``/cmd_vel`` is non-zero, merged across pauses shorter
than ``MERGE_GAP_S``.  A command holds until the next message (a zero-order hold, as a drive
plays it) for ``MERGE_GAP_S`` at most: the operator *releases* at the first zero message after
the last non-zero one, or at the last non-zero one when that long a silence follows (a publisher
that stopped: the node's own command timeout stops the drive sooner).  So a recording that logs
a command only when it changes (at least every ``MERGE_GAP_S``) gives the figures of one at a
fixed rate.
A move still running when the bag ends has no residual to measure: it is not reported, and
``running_at_end_s`` gives its start.  Per move and run (definitions in README, "Reports"):

the figures of :func:`~vib_smoother_ros.plants.metrics.move_metrics` (delay, coast and travel
distances, residual and peak swing, settling time, peak acceleration and jerk), each move's
residual window ending at the next move's start.

The swing is the plant library's one swing measure (:func:`~vib_smoother_ros.plants.base.swing_of`)
from the JointState, in rad (m for a flexible link or a tank's wall elevation; ``swing_unit``
says which).  The bag is read as a stream: memory holds one move window per run, whatever the
bag's length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

import numpy as np

from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import BagError, bag_span, bag_topics, iter_messages
from vib_smoother_ros.plants.base import swing_of, swing_unit
from vib_smoother_ros.plants.metrics import MOVING, move_metrics, reduction
from vib_smoother_ros.types import AXES, NS_PER_S, axis_unit

if TYPE_CHECKING:
    from collections.abc import Callable

MERGE_GAP_S: Final = 2.0
REFERENCE: Final = '/raw'
PLOT_BINS: Final = 1500  # decimated series per run for the plot (min/max per bin)


@dataclass(slots=True)
class _Series:
    """Min/max decimation of a time series into fixed bins, for plotting any bag length."""

    t0: float
    width: float
    lo: dict[int, float] = field(default_factory=dict)
    hi: dict[int, float] = field(default_factory=dict)

    def add(self, t: float, v: float) -> None:
        if not math.isfinite(v):
            return
        b = int((t - self.t0) / self.width)
        if b not in self.lo:
            self.lo[b] = self.hi[b] = v
        else:
            self.lo[b] = min(self.lo[b], v)
            self.hi[b] = max(self.hi[b], v)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keys = sorted(self.lo)
        t = self.t0 + (np.array(keys, dtype=float) + 0.5) * self.width
        return t, np.array([self.lo[k] for k in keys]), np.array([self.hi[k] for k in keys])


@dataclass(slots=True)
class Run:
    """One run: its buffers for the current move window, its moves and its plot series."""

    prefix: str
    cmd_t: list[float] = field(default_factory=list)
    cmd: list[tuple[float, ...]] = field(default_factory=list)
    sw_t: list[float] = field(default_factory=list)
    sw: list[float] = field(default_factory=list)
    moves: list[dict[str, float]] = field(default_factory=list)
    swing_unit: str = 'rad'
    plot_cmd: dict[int, _Series] = field(default_factory=dict)
    plot_swing: _Series | None = None
    plot_cable: _Series | None = None

    @property
    def label(self) -> str:
        """The run's name in a plot: its prefix, or 'smoothed' for an offline replay's."""
        return self.prefix or 'smoothed'


@dataclass(slots=True)
class Report:
    """``summary`` is JSON-ready; ``runs`` and ``operator`` hold the decimated plot series."""

    summary: dict[str, Any]
    runs: list[Run]
    operator: dict[int, _Series]
    duration_s: float


def _move_metrics(run: Run, start: float, op_end: float, until: float) -> dict[str, float]:
    m = move_metrics(np.asarray(run.cmd_t), np.asarray(run.cmd).reshape(-1, 6),
                     np.asarray(run.sw_t), np.asarray(run.sw), start_s=start,
                     operator_end_s=op_end, until_s=until)
    return {} if m is None else m.as_dict()


@dataclass(slots=True)
class _Moves:
    """The operator's moves as the bag streams by (module docstring): the move under way (its
    start, NaN before the first), its last non-zero command and its release (NaN while the
    command is non-zero); each finished move is measured on every run."""

    runs: list[Run]
    start: float = math.nan
    active: float = math.nan
    release: float = math.nan
    count: int = 0
    running: float | None = None  # the start of a move still running when the bag ended

    @property
    def under_way(self) -> bool:
        return not math.isnan(self.start)

    def released_by(self, t: float) -> float:
        """The release of the move under way by time ``t``: its first zero, or its last non-zero
        command when the operator fell silent for ``MERGE_GAP_S`` (NaN: still holding)."""
        if math.isnan(self.release) and t - self.active >= MERGE_GAP_S:
            return self.active
        return self.release

    def command(self, t: float, moving: bool) -> None:
        """An operator command at ``t``: non-zero (``moving``) starts or continues a move, a zero
        releases the one under way."""
        if moving:
            if not self.under_way or t - self.released_by(t) >= MERGE_GAP_S:
                self.close(t, t)
                self.start = t
            self.active = t
            self.release = math.nan
        elif self.under_way and math.isnan(self.release):
            released = self.released_by(t)  # a zero after a silence: released before it
            self.release = t if math.isnan(released) else released

    def close(self, until: float, now: float) -> None:
        """End the move under way at ``now``; its residual window ends at ``until``."""
        if not self.under_way:
            return
        self.release = self.released_by(now)
        if math.isnan(self.release):  # the bag ended with the command non-zero
            self.running = self.start
            return
        for r in self.runs:
            m = _move_metrics(r, self.start, self.release, until)
            if m:
                r.moves.append(m)
            r.cmd_t.clear()
            r.cmd.clear()
            r.sw_t.clear()
            r.sw.clear()
        self.count += 1


def report(path: str | Path, *, progress: Callable[[float], None] | None = None) -> Report:
    """Per-move figures of every run, and the reduction against the unshaped reference.

    Raises
    ------
    BagError
        When the bag is unreadable or damaged, has no ``/cmd_vel``, no run, or no move.
    """
    topics = bag_topics(path)
    if '/cmd_vel' not in topics:
        raise BagError(f'{path}: no /cmd_vel (operator command) in the bag')
    prefixes = sorted(t[: -len('/cmd_vel_smoothed')] for t in topics
                      if t.endswith('/cmd_vel_smoothed') and
                      t[: -len('/cmd_vel_smoothed')] + '/joint_states' in topics)
    if not prefixes:
        raise BagError(f'{path}: no run to report (needs <prefix>/cmd_vel_smoothed and '
                       f'<prefix>/joint_states; has {", ".join(sorted(topics))})')
    start_ns, end_ns, count = bag_span(path)
    span = max((end_ns - start_ns) / NS_PER_S, 1e-3)
    width = span / PLOT_BINS
    runs = {p: Run(p, plot_swing=_Series(0.0, width), plot_cable=_Series(0.0, width))
            for p in prefixes}
    operator: dict[int, _Series] = {}
    by_topic: dict[str, Run] = {}
    for p, r in runs.items():
        by_topic[p + '/cmd_vel_smoothed'] = by_topic[p + '/joint_states'] = r
    read_twist = {t: codec.twist_reader(topics[t])
                  for t in ('/cmd_vel', *(p + '/cmd_vel_smoothed' for p in runs))}
    moves = _Moves(list(runs.values()))
    seen = 0
    try:
        for m in iter_messages(path, ['/cmd_vel', *by_topic]):
            t = (m.stamp_ns - start_ns) / NS_PER_S
            seen += 1
            if progress is not None and seen % 20000 == 0:
                progress(min(1.0, seen / max(count, 1)))
            if m.topic == '/cmd_vel':
                vec = read_twist['/cmd_vel'](m.data)
                moves.command(t, any(abs(v) > MOVING for v in vec))
                for i, v in enumerate(vec):
                    if v != 0.0 or i in operator:
                        operator.setdefault(i, _Series(0.0, width)).add(t, v)
                continue
            run = by_topic[m.topic]
            if not moves.under_way:
                continue
            if m.topic.endswith('/cmd_vel_smoothed'):
                vec = read_twist[m.topic](m.data)
                run.cmd_t.append(t)
                run.cmd.append(vec)
                for i, v in enumerate(vec):
                    if v != 0.0 or i in run.plot_cmd:
                        run.plot_cmd.setdefault(i, _Series(0.0, width)).add(t, v)
            else:
                _, names, pos, _ = codec.read_joint_state(m.data)
                joints = dict(zip(names, pos, strict=False))
                try:
                    sw = swing_of(joints)
                except KeyError:
                    raise BagError(f'{path}: {m.topic} carries no swing joint (swing_x, '
                                   'tip_deflection or wall_elevation)') from None
                run.swing_unit = swing_unit(joints)
                run.sw_t.append(t)
                run.sw.append(sw)
                signed = joints.get('swing_x', joints.get('tip_deflection',
                                                          joints.get('wall_elevation', sw)))
                if run.plot_swing is not None:
                    run.plot_swing.add(t, signed)
                if 'cable' in joints and run.plot_cable is not None:
                    run.plot_cable.add(t, joints['cable'])
    except codec.DecodeError as err:
        raise BagError(f'{path}: a message does not decode ({err})') from None
    moves.close(span + 1.0, span)
    running = moves.running
    if moves.count == 0 and running is not None:
        raise BagError(f'{path}: the only move (from {running:.2f} s) was still running when the '
                       'bag ended: no move to report')
    if moves.count == 0:
        raise BagError(f'{path}: the operator command is zero throughout: no move to report')
    ref = runs.get(REFERENCE)
    out: dict[str, Any] = {'bag': str(path), 'moves': moves.count,
                           'running_at_end_s': running, 'runs': {},
                           'units': {'swing': 'rad (m for a link or a tank)', 'time': 's',
                                     'distance': 'm or rad', 'acceleration': 'unit/s^2',
                                     'jerk': 'unit/s^3'}}
    for r in runs.values():
        entry: dict[str, Any] = {'moves': r.moves, 'swing_unit': r.swing_unit}
        if ref is not None and r is not ref:
            entry['reduction'] = [reduction(a['residual_swing_rad'], b['residual_swing_rad'])
                                  for a, b in zip(ref.moves, r.moves, strict=False)]
        out['runs'][r.prefix or '/'] = entry
    if progress is not None:
        progress(1.0)
    return Report(out, list(runs.values()), operator, span)


def _fmt(x: float | None, spec: str) -> str:
    """``x`` in ``spec`` (``'.2f'``), or ``-`` when it is None or NaN."""
    return '-' if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _table_columns(unit: str) -> list[tuple[str, str, str]]:
    """The columns of a run's table: heading (with its unit), summary key, number format."""
    return [('start[s]', 'start_s', '.2f'), (f'residual[{unit}]', 'residual_swing_rad', '.4f'),
            (f'peak[{unit}]', 'peak_swing_rad', '.4f'), ('settle[s]', 'settle_s', '.2f'),
            ('delay[s]', 'delay_s', '.2f'), ('coast[d]', 'stop_distance_m', '.2f'),
            ('travel[d]', 'distance_m', '.2f'), ('peak acc[d/s^2]', 'peak_acceleration', '.3f'),
            ('peak jerk[d/s^3]', 'peak_jerk', '.3f')]


def format_report(rep: Report) -> str:
    """A readable table per run, units in the headings, each value right-aligned under its
    heading."""
    s = rep.summary
    lines = [f'{s["bag"]}: {s["moves"]} move(s)']
    for name, entry in s['runs'].items():
        columns = _table_columns(entry['swing_unit'])
        lines.append(f'  run {name}:')
        lines.append('    move  ' + '  '.join(h for h, _, _ in columns) + '  reduction')
        reds = entry.get('reduction', [])
        for i, m in enumerate(entry['moves']):
            red = f'{100 * reds[i]:.1f} %' if i < len(reds) and not math.isnan(reds[i]) else '-'
            cells = [_fmt(m[key], spec).rjust(len(h)) for h, key, spec in columns]
            lines.append(f'    {i + 1:4d}  ' + '  '.join(cells) + f'  {red:>9}')
        cut = [str(i + 1) for i, m in enumerate(entry['moves']) if m['cut_short']]
        if cut:
            lines.append(f'    (move{"s" * (len(cut) > 1)} {", ".join(cut)} cut short: the drive '
                         'still moving when the next began or the bag ended; no delay, settle or '
                         'residual)')
    lines.append('  (d: m, or rad for a turning axis; coast: travel after the operator released; '
                 'travel: of the')
    lines.append('  move; peak acc and jerk: of the drive command; all along the axis that went '
                 'furthest;')
    lines.append('  settle "-": not settled within the window)')
    if s['running_at_end_s'] is not None:
        lines.append(f'  (a move from {s["running_at_end_s"]:.2f} s was still running when the bag '
                     'ended: not reported)')
    return '\n'.join(lines)


def _move_lines(rep: Report) -> list[str]:
    """One line per run and move for the plot's key: the figures the table prints."""
    lines = []
    for r in rep.runs:
        for k, m in enumerate(r.moves):
            settled = ('cut short (moving when the next began)' if m['cut_short'] else
                       f'residual {_fmt(m["residual_swing_rad"], ".3g")} {r.swing_unit}, '
                       f'delay {_fmt(m["delay_s"], ".1f")} s')
            lines.append(f'{r.label} move {k + 1} (from {m["start_s"]:.1f} s): '
                         f'{settled}, peak {m["peak_swing_rad"]:.3g} {r.swing_unit}, '
                         f'coast {m["stop_distance_m"]:.2f} {axis_unit(m["main_axis"])}')
    return lines


def plot_report(rep: Report, path: str | Path) -> None:
    """Command in and out, swing (signed) and, if it changes, cable length over time; units on
    every axis.  Each move is numbered where the drive came to rest, and its residual, peak,
    delay and coast are listed under the axes (not over the curves).  The command's axes are
    told apart by line style, the runs by colour.  Long bags are drawn from min/max envelopes,
    with a per-move residual chart beneath instead of the list."""
    from vib_smoother_ros.plots import plt  # matplotlib only when a plot is asked for

    s = rep.summary
    cable_varies = any(r.plot_cable is not None and r.plot_cable.lo and (
        max(r.plot_cable.hi.values()) - min(r.plot_cable.lo.values()) > 1e-3) for r in rep.runs)
    many = s['moves'] > 12
    heights = [1.0, 1.0] + ([0.45] if cable_varies else []) + ([0.8] if many else [])
    key = [] if many else _move_lines(rep)
    key_in = 0.13 * len(key) + 0.1 * bool(key)  # the list's height under the axes [in]
    fig_h = 2.6 * sum(heights) + 1.2 + key_in
    fig, axs = plt.subplots(len(heights), 1, figsize=(12, fig_h),
                            height_ratios=heights, sharex=not many)
    ax_cmd, ax_sw = axs[0], axs[1]
    styles = ('-', '--', ':', '-.', (0, (5, 1, 1, 1)), (0, (1, 3)))  # one per command axis
    for i, ser in rep.operator.items():  # its edge drawn: an envelope of min = max is a line
        t, lo, hi = ser.arrays()
        ax_cmd.fill_between(t, lo, hi, step='mid', color='k', alpha=0.35, lw=1.0,
                            ls=styles[i], label=f'operator {AXES[i]}')
    colors = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for j, r in enumerate(rep.runs):
        c = colors[j % len(colors)]
        label = r.label
        for i, ser in r.plot_cmd.items():
            t, lo, hi = ser.arrays()
            ax_cmd.fill_between(t, lo, hi, color=c, alpha=0.8, lw=1.2, ls=styles[i], step='mid',
                                label=f'{label} {AXES[i]}')
        if r.plot_swing is not None:
            t, lo, hi = r.plot_swing.arrays()
            ax_sw.fill_between(t, lo, hi, color=c, alpha=0.7, lw=1.0, step='mid', label=label)
        if cable_varies and r.plot_cable is not None:
            t, lo, hi = r.plot_cable.arrays()
            axs[2].fill_between(t, lo, hi, color=c, alpha=0.8, lw=1.2, step='mid', label=label)
        if not many:
            for k, m in enumerate(r.moves):
                ax_sw.axvline(m['rest_s'], color=c, lw=0.6, ls=':')
                ax_sw.annotate(str(k + 1), xy=(m['rest_s'], 1.0 - 0.08 * j),
                               xycoords=('data', 'axes fraction'), xytext=(2, -2),
                               textcoords='offset points', ha='left', va='top', fontsize=7,
                               color=c)
                ax_cmd.axvspan(m['operator_end_s'], m['rest_s'], color=c, alpha=0.06)
    if key:
        fig.text(0.01, 0.01, '\n'.join(key), family='monospace', fontsize=7, va='bottom')
    unit = rep.runs[0].swing_unit if rep.runs else 'rad'
    ax_cmd.set_ylabel('velocity command\n[m/s or rad/s]')
    ax_sw.set_ylabel(f'swing [{unit}]')
    ax_sw.axhline(0.0, color='k', lw=0.5)
    if cable_varies:
        axs[2].set_ylabel('cable length [m]')
    time_ax = axs[len(heights) - 1 - int(many)]
    time_ax.set_xlabel('time from the start of the bag [s]')
    for a in axs[:len(heights) - int(many)]:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc='lower right' if a is ax_sw else 'upper right', ncol=2)
    if many:
        ax = axs[-1]
        width = 0.8 / max(len(rep.runs), 1)
        for j, (name, entry) in enumerate(s['runs'].items()):
            res = [m['residual_swing_rad'] for m in entry['moves']]
            ax.bar(np.arange(len(res)) + j * width, res, width, label=name)
        ax.set_xlabel('move')
        ax.set_ylabel(f'residual swing [{unit}]')
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, axis='y')
    red = [[r for r in e['reduction'] if not math.isnan(r)] for e in s['runs'].values()
           if e.get('reduction')]
    title = f'{Path(s["bag"]).name}: {s["moves"]} move(s)'
    shown = next((r for r in red if r), None)  # (a move cut short has no reduction)
    if shown:
        title += f'; residual swing reduced by {100 * float(np.mean(shown)):.1f} % (mean)'
    ax_cmd.set_title(title)
    fig.tight_layout(rect=(0.0, (key_in + 0.1 * bool(key)) / fig_h, 1.0, 1.0))
    fig.savefig(path, dpi=110)
    plt.close(fig)
