"""``vib-smoother sweep``: a bag corpus under a grid of smoother settings (:mod:`..bags.sweep`)."""

from __future__ import annotations

import csv
import json
import math
import os
import sys
from typing import TYPE_CHECKING, Any

import yaml

from vib_smoother_ros.bags.io import staged
from vib_smoother_ros.bags.sweep import (
    METRICS,
    Job,
    WorkerDiedError,
    bags_under,
    is_sweep_dir,
    jobs,
    ordered,
    plot_pareto,
)
from vib_smoother_ros.cli import interrupt_status
from vib_smoother_ros.cli.common import (
    CliError,
    add_max_gap_argument,
    add_output_arguments,
    add_params_argument,
    distinct_bags,
    max_gap_s,
    progress_bar,
)
from vib_smoother_ros.engine.config import ConfigError
from vib_smoother_ros.engine.settings import smoother_from_files
from vib_smoother_ros.params_file import ParamsFileError
from vib_smoother_ros.plants.registry import PLANT_NAMES

if TYPE_CHECKING:
    import argparse
    from pathlib import Path

    from vib_smoother_ros.params import Value


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('sweep', help='replay bags under every combination of a parameter grid')
    p.add_argument('bags', nargs='+', metavar='BAG_OR_DIR',
                   help='bags, or folders whose bags are all taken')
    add_params_argument(p, 'ROS params file with the smoother (and plant) sections',
                        required=True)
    p.add_argument('--plant', choices=PLANT_NAMES, metavar='MODEL',
                   help='simulate this plant behind the smoother: ' + ', '.join(PLANT_NAMES))
    p.add_argument('--grid', action='append', required=True, metavar='NAME=V1,V2,...',
                   help='a smoother parameter and its values (repeat for more names)')
    p.add_argument('--workers', type=int, default=os.cpu_count() or 1, metavar='N',
                   help='processes on this machine, or Dask workers with --dask local, at '
                   'least 1 (default: the CPU count)')
    p.add_argument('--dask', metavar='ADDRESS|local',
                   help='run on a Dask cluster: a scheduler address, or local for a '
                   'LocalCluster (needs the optional dask[distributed] extra)')
    p.add_argument('--output', required=True, metavar='DIR',
                   help='folder for results.csv, results.json (and pareto.png)')
    p.add_argument('--plot', action='store_true', help='also write DIR/pareto.png')
    add_max_gap_argument(p, 'messages')
    add_output_arguments(p)
    p.set_defaults(func=run_sweep)


def parse_grid(items: list[str]) -> list[tuple[str, list[Value]]]:
    """``NAME=V1,V2`` items as (name, values); values read as YAML scalars, like ``-p``."""
    grid: list[tuple[str, list[Value]]] = []
    for item in items:
        name, sep, values = item.partition('=')
        name = name.strip()
        if not sep or not name or not values.strip():
            raise CliError(f'--grid takes NAME=V1,V2,..., got {item!r}')
        if name in (n for n, _ in grid):
            raise CliError(f'--grid names {name} twice')
        if any(not v.strip() for v in values.split(',')):
            raise CliError(f'--grid {item!r}: an empty value (V1,V2,...: one value between '
                           'each two commas)')
        try:
            parsed = [yaml.safe_load(v.strip()) for v in values.split(',')]
        except yaml.YAMLError as err:
            why = str(err).splitlines()[0]
            raise CliError(f'--grid {item!r}: not a list of values ({why})') from None
        wrong = [v for v in parsed if not isinstance(v, str | int | float | bool)]
        if wrong:
            raise CliError(f'--grid {name}: {wrong[0]!r} is not a single value (a grid takes '
                           'numbers, strings or booleans)')
        twice = [v for i, v in enumerate(parsed) if v in parsed[:i]]
        if twice:  # (1 and 1.0, true and True are one value too)
            raise CliError(f'--grid {name}: {_cell(twice[0])} is named twice (each combination '
                           'would run twice)')
        grid.append((name, parsed))
    return grid


def _cell(v: object) -> object:
    """A value as the CSV and the messages give it: booleans as YAML and ``-p`` write them
    (``true``), NaN and None empty."""
    if isinstance(v, bool):
        return 'true' if v else 'false'
    return '' if v is None or (isinstance(v, float) and math.isnan(v)) else v


def _write(out: Path, rows: list[dict[str, Any]], names: list[str], meta: dict[str, Any],
           plot: bool) -> None:
    out.mkdir()
    columns = ['bag', *names, 'move', *METRICS, 'cut_short', 'error']
    with (out / 'results.csv').open('w', newline='') as fh:
        w = csv.DictWriter(fh, columns, lineterminator='\n')
        w.writeheader()
        for r in rows:
            w.writerow({k: _cell(r[k]) for k in columns})
    clean = [{k: None if isinstance(v, float) and math.isnan(v) else v for k, v in r.items()}
             for r in rows]
    (out / 'results.json').write_text(json.dumps({**meta, 'rows': clean}, indent=1) + '\n')
    if plot:
        plot_pareto(rows, names, out / 'pareto.png')


def run_sweep(args: argparse.Namespace) -> None:
    """Check everything first, then run; Ctrl-C writes what finished and exits 130."""
    if args.workers < 1:
        raise CliError(f'--workers must be at least 1, got {args.workers}')
    grid = parse_grid(args.grid)
    names = [n for n, _ in grid]
    skipped: list[Path] = []
    bags = bags_under(args.bags, skipped)
    distinct_bags(bags)
    for path in skipped:
        print(f'vib-smoother sweep: warning: {path}: not a bag, skipped', file=sys.stderr)
    todo = jobs(bags, grid, tuple(map(str, args.params)), args.plant, max_gap_s(args))
    smoother_from_files(args.params)  # the files' own errors name the file
    # bad names or values fail here, not in a worker: each value alone, then each combination
    singles = [((name, v),) for name, values in grid for v in values]
    for combo in [*singles, *dict.fromkeys(j.combo for j in todo)]:
        try:
            smoother_from_files(args.params, overrides=dict(combo))
        except (ParamsFileError, ConfigError) as err:
            values = ' '.join(f'{k}={_cell(v)}' for k, v in combo)
            why = str(err).removeprefix('-p: ').removeprefix('-p ')
            raise CliError(f'--grid {values}: {why}') from None
    results: dict[int, list[dict[str, Any]]] = {}
    interrupted: KeyboardInterrupt | None = None
    died = ''
    with staged(args.output, overwrite=args.overwrite, inputs=[*bags, *args.params],
                kind=is_sweep_dir) as out, \
            progress_bar(args, f'sweep ({len(todo)} runs)') as bar:

        def done(job: Job, rows: list[dict[str, Any]]) -> None:
            results[job.index] = rows
            bar(len(results) / len(todo))

        try:
            if args.dask:
                try:
                    from vib_smoother_ros.bags.sweep import run_dask
                    run_dask(todo, args.dask, args.workers, done)
                except ImportError:
                    raise CliError('--dask needs the optional extra: pip install '
                                   '"dask[distributed]"') from None
                except (OSError, ValueError) as err:  # unreachable, or not an address
                    raise CliError(f'--dask {args.dask}: {err}') from None
            else:
                from vib_smoother_ros.bags.sweep import run_local
                run_local(todo, args.workers, done)
        except KeyboardInterrupt as stop:
            interrupted = stop
        except WorkerDiedError as err:
            died = str(err)
        rows = ordered(results)
        meta = {'grid': dict(grid), 'params': list(map(str, args.params)), 'plant': args.plant,
                'bags': [str(b) for b in bags], 'runs': len(todo), 'finished': len(results),
                'complete': interrupted is None and not died}
        _write(out, rows, names, meta, args.plot)
    failed = sum(1 for r in rows if r['error'])
    print(f'{len(results)} of {len(todo)} runs ({len(bags)} bag(s) x '
          f'{len(todo) // max(len(bags), 1)} combination(s)): {len(rows)} rows, {failed} '
          f'error row(s); written to {args.output}')
    if interrupted is not None:
        word, status = interrupt_status(interrupted)
        print(f'vib-smoother sweep: {word}; the finished runs were written', file=sys.stderr)
        raise SystemExit(status)
    if died:
        raise CliError(f'{died}; the finished runs were written')
    if rows and failed == len(rows):  # written, but nothing to compare: say so, and fail
        hint = '' if args.plant else ' (give --plant MODEL: the swing is measured on a plant)'
        raise CliError(f'every run failed{hint}; the error column says why')
