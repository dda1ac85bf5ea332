"""``vib-smoother filter``: smooth a CSV command log (e.g. from a PLC) through the one driver."""

from __future__ import annotations

import csv
import sys
from typing import TYPE_CHECKING

from vib_smoother_ros.bags.io import staged
from vib_smoother_ros.cli import csvlog
from vib_smoother_ros.cli.common import (
    CliError,
    add_design_arguments,
    add_max_gap_argument,
    add_output_arguments,
    add_params_argument,
    add_rate_argument,
    design_values,
    help_range,
    max_gap_s,
    offline_overrides,
    progress_bar,
    tick_rate,
)
from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.driver import Driver, offline_end_ns, run_offline
from vib_smoother_ros.engine.settings import smoother_from_files
from vib_smoother_ros.types import AXES, NS_PER_S

if TYPE_CHECKING:
    import argparse
    from collections.abc import Iterator

    from vib_smoother_ros.engine.driver import Tick

def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('filter', help='smooth a CSV command log (t, linear.x, ..., cable_length)')
    add_design_arguments(p, required=False, params=True)
    add_params_argument(p, "the smoother section of a params file: the node's shaper, tuning "
                        'and limits (the options above then override it)')
    add_rate_argument(p, 'tick rate of the output', params=True)
    p.add_argument('--max-velocity', type=float, metavar='V',
                   help=f'speed limit of every axis [m/s, rad/s], {help_range("max_velocity")} '
                   '(default: the params, else 1)')
    p.add_argument('--max-acceleration', type=float, metavar='A',
                   help='acceleration limit of every axis [m/s^2, rad/s^2], '
                   f'{help_range("max_acceleration")} (default: the params, else 0.5)')
    add_max_gap_argument(p, 'rows')
    p.add_argument('--input', required=True, metavar='IN.csv', help='command log to smooth')
    p.add_argument('--output', required=True, metavar='OUT.csv', help='smoothed log to write')
    add_output_arguments(p)
    p.set_defaults(func=run_filter)


def config_from_args(args: argparse.Namespace, columns: tuple[str, ...]) -> SmootherConfig:
    """The smoother for a log: the params file's, with the command line's options on top."""
    changes: dict[str, object] = {}
    if args.params:
        config, _, warnings = smoother_from_files(args.params)
        for w in warnings:
            print(f'vib-smoother: warning: {w}', file=sys.stderr)
    else:
        if not args.shaper or (args.frequency is None and args.cable_length is None):
            raise CliError('give SHAPER and --frequency or --cable-length, or --params')
        config = SmootherConfig()
        changes['axes'] = tuple(c for c in columns if c != 'linear.z')  # the hoist passes
        changes.update(synchronize_axes=False, **offline_overrides())
    if args.shaper:
        changes['shaper'] = args.shaper
    changes.update(design_values(args))
    if args.rate is not None:
        changes['rate_hz'] = tick_rate(args.rate)
    for name, value in (('max_velocity', args.max_velocity),
                        ('max_acceleration', args.max_acceleration)):
        if value is not None:
            changes[name] = (value,) * 6
    return config.replace(**changes) if changes else config


def _events(path: str, t0: float, max_gap_s: float, has_length: bool
            ) -> Iterator[tuple[int, str, object]]:
    for _, row in csvlog.rows(path, max_gap_s=max_gap_s):
        stamp = round((row['t'] - t0) * NS_PER_S)
        if has_length:
            yield stamp, 'length', (row[csvlog.LENGTH], 0)
        yield stamp, 'command', tuple(row.get(a, 0.0) for a in AXES)


def run_filter(args: argparse.Namespace) -> None:
    """Check the log, run the driver over it at the tick rate, write the smoothed commands."""
    gap = max_gap_s(args)
    info = csvlog.scan(args.input, max_gap_s=gap)
    config = config_from_args(args, info.columns)
    driver = Driver(config, name='filter')
    t0 = info.t_first
    end = offline_end_ns(round((info.t_last - t0) * NS_PER_S), config)
    cols = [AXES.index(c) for c in info.columns]
    inputs = [args.input, *args.params]
    with staged(args.output, overwrite=args.overwrite, inputs=inputs) as tmp, \
            tmp.open('w', newline='') as fh, progress_bar(args, 'filter') as bar:
        out = csv.writer(fh)
        out.writerow(['t', *info.columns])

        def on_tick(tick: Tick) -> None:
            if tick.ticks:  # not an e-stop's immediate zero
                out.writerow([repr(t0 + tick.stamp_ns / NS_PER_S),
                              *(repr(float(tick.command[i])) for i in cols)])
        run_offline(driver, _events(args.input, t0, gap, info.has_length),
                    start_ns=0, end_ns=end, on_tick=on_tick, progress=bar)
    s = driver.engine.status()
    if s.refused_commands or s.refused_lengths:
        print(f'vib-smoother filter: refused {s.refused_commands} command row(s) and '
              f'{s.refused_lengths} cable length(s) outside [{config.min_length_m:g}, '
              f'{config.max_length_m:g}] m (set min_length_m and max_length_m with --params)',
              file=sys.stderr)
