"""``vib-smoother filter``: smooth a CSV command log (e.g. from a PLC) without ROS."""

from __future__ import annotations

import csv
import itertools
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from vib_smoother_ros.cli.common import (
    CliError,
    add_design_arguments,
    design_frequency_hz,
    positive_rate,
)
from vib_smoother_ros.params import AXES
from vib_smoother_ros.shaping.config import ConfigError, SmootherConfig
from vib_smoother_ros.shaping.smoother import CommandSmoother

if TYPE_CHECKING:
    import argparse

_NS = 1_000_000_000


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('filter', help='smooth a CSV command log (t, linear.x, ..., cable_length)')
    add_design_arguments(p)
    p.add_argument('--rate', type=float, default=100.0, metavar='HZ',
                   help='tick rate of the output [Hz] (default 100)')
    p.add_argument('--input', required=True, metavar='IN.csv', help='command log to smooth')
    p.add_argument('--output', required=True, metavar='OUT.csv', help='smoothed log to write')
    p.set_defaults(func=run_filter)


def read_log(path: str) -> tuple[list[str], list[dict[str, float]]]:
    """Read a command log; returns the command columns present and the rows, sorted by ``t``."""
    try:
        with Path(path).open(newline='') as fh:
            reader = csv.DictReader(fh)
            header = [h.strip() for h in (reader.fieldnames or [])]
            if 't' not in header:
                raise CliError(f'{path}: no "t" column (header: {",".join(header) or "empty"})')
            cols = [c for c in header if c in AXES]
            unknown = [c for c in header if c not in (*AXES, 't', 'cable_length')]
            if not cols or unknown:
                raise CliError(f'{path}: columns must be t, any of {" ".join(AXES)} and optionally'
                               f' cable_length; got {",".join(header)}')
            rows = []
            for line, raw in enumerate(reader, start=2):
                try:
                    rows.append({k.strip(): float(v) for k, v in raw.items() if v not in (None, '')})
                except ValueError:
                    raise CliError(f'{path}:{line}: not a number in {raw}') from None
    except FileNotFoundError:
        raise CliError(f'{path}: no such file') from None
    if not rows:
        raise CliError(f'{path}: no data rows')
    if any(b['t'] < a['t'] for a, b in itertools.pairwise(rows)):
        raise CliError(f'{path}: t must not decrease')
    return cols, rows


def run_filter(args: argparse.Namespace) -> None:
    """Run the streaming engine over the log at the tick rate and write the smoothed commands."""
    rate = positive_rate(args.rate)
    cols, rows = read_log(args.input)
    f_hz = design_frequency_hz(args)
    shaped = [c for c in cols if c != 'linear.z']  # the hoist passes through
    length = args.cable_length if args.cable_length is not None else 1.0
    values = {'shaper': args.shaper, 'damping_ratio': args.damping, 'vtol': args.vtol,
              'derivatives': args.derivatives, 'rate_hz': rate, 'axes': shaped,
              'tuning': 'frequency' if args.frequency is not None else 'pendulum',
              'frequency_hz': f_hz, 'cable_length_m': length,
              'rigging_offset_m': args.rigging_offset, 'min_length_m': 0.05,
              'max_length_m': 500.0, 'length_timeout_s': 0.0, 'max_length_rate_mps': 100.0,
              'max_velocity': [100.0] * 6, 'max_acceleration': [1000.0] * 6,
              'command_timeout_s': 60.0, 'synchronize_axes': False}
    logged = [r['cable_length'] for r in rows if 'cable_length' in r]
    if logged:
        values['max_length_m'] = max(max(logged) * 1.01, 1.0)
    try:
        config = SmootherConfig.from_mapping(values)
    except ConfigError as err:
        raise CliError(str(err)) from None
    engine = CommandSmoother(config)
    t0 = rows[0]['t']
    settle = config.design(args.shaper, max([length, *logged])).duration_s
    tick_ns = round(_NS / rate)
    n_ticks = math.ceil((rows[-1]['t'] - t0 + settle + 2.0 / rate) * rate) + 1
    tmp = Path(args.output + '.partial')
    i = 0
    with tmp.open('w', newline='') as fh:
        out = csv.writer(fh)
        out.writerow(['t', *cols])
        for k in range(n_ticks):
            now = k * tick_ns
            while i < len(rows) and round((rows[i]['t'] - t0) * _NS) <= now:
                stamp = round((rows[i]['t'] - t0) * _NS)
                if 'cable_length' in rows[i]:
                    engine.set_length(stamp, rows[i]['cable_length'])
                engine.set_command(stamp, [rows[i].get(a, 0.0) for a in AXES])
                i += 1
            y = engine.tick(now)
            out.writerow([f'{t0 + now / _NS:.9f}', *(f'{y[AXES.index(c)]:.12g}' for c in cols)])
    tmp.replace(args.output)
    s = engine.status()
    if s.refused_commands or s.refused_lengths:
        print(f'vib-smoother filter: refused {s.refused_commands} non-finite command row(s) and '
              f'{s.refused_lengths} cable length(s) out of range', file=sys.stderr)
