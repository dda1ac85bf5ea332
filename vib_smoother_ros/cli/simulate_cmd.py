"""``vib-smoother simulate``: run a plant on a command log and write (and plot) its state."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml

from vib_smoother_ros.cli.common import CliError
from vib_smoother_ros.cli.filter_cmd import read_log
from vib_smoother_ros.params import AXES
from vib_smoother_ros.plants.registry import PLANTS, make_plant
from vib_smoother_ros.plants.simulate import step

if TYPE_CHECKING:
    import argparse

    from vib_smoother_ros.plants.base import Plant
    from vib_smoother_ros.shaping.kernels import FloatArray


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('simulate', help='run a simulated plant on a command log')
    p.add_argument('plant', help='one of: ' + ' '.join(PLANTS))
    p.add_argument('--params', metavar='FILE.yaml', help='plant parameters (a flat mapping)')
    p.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                   help='override one plant parameter (repeatable)')
    p.add_argument('--input', required=True, metavar='CMD.csv',
                   help='command log (the format of vib-smoother filter)')
    p.add_argument('--output', required=True, metavar='STATE.csv', help='state trace to write')
    p.add_argument('--plot', metavar='FILE.png', help='plot commands and swing over time')
    p.add_argument('--compare', metavar='CMD2.csv',
                   help='a second command log drawn beside the first in the plot')
    p.set_defaults(func=run_simulate)


def plant_from_args(args: argparse.Namespace) -> Plant:
    """Build the plant from --params and --set."""
    overrides: dict[str, object] = {}
    if args.params:
        try:
            loaded = yaml.safe_load(Path(args.params).read_text()) or {}
        except (OSError, yaml.YAMLError) as err:
            raise CliError(f'{args.params}: {err}'.splitlines()[0]) from None
        if not isinstance(loaded, dict):
            raise CliError(f'{args.params}: expected a mapping of parameter names to values')
        overrides.update(loaded)
    for item in args.set:
        name, sep, value = item.partition('=')
        if not sep:
            raise CliError(f'--set takes NAME=VALUE, got {item!r}')
        overrides[name.strip()] = value.strip()
    try:
        return make_plant(args.plant, overrides)
    except ValueError as err:
        raise CliError(str(err)) from None


def run_log(plant: Plant, path: str) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Times, commands (n, 6) and states of the plant over a command log (zero-order hold)."""
    _cols, rows = read_log(path)
    t = np.array([r['t'] for r in rows])
    cmd = np.array([[r.get(a, 0.0) for a in AXES] for r in rows])
    if not np.all(np.isfinite(cmd)):
        raise CliError(f'{path}: non-finite command values')
    x = plant.initial_state()
    xs = [x]
    for k in range(len(t) - 1):
        x = step(plant, t[k] - t[0], x, cmd[k], t[k + 1] - t[k]) if t[k + 1] > t[k] else x
        xs.append(x)
    return t, cmd, np.array(xs)


def run_simulate(args: argparse.Namespace) -> None:
    """Simulate, write the state CSV through a temporary name, optionally plot."""
    plant = plant_from_args(args)
    t, cmd, xs = run_log(plant, args.input)
    outputs = [plant.outputs(x) for x in xs]
    names = list(outputs[0])
    tmp = Path(args.output + '.partial')
    with tmp.open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['t', *names, 'swing'])
        for tk, o, x in zip(t, outputs, xs, strict=True):
            w.writerow([f'{tk:.6f}', *(f'{o[n]:.9g}' for n in names), f'{plant.swing(x):.9g}'])
    tmp.replace(args.output)
    print(f'{plant.name}: {len(t)} samples over {t[-1] - t[0]:.3g} s, peak swing '
          f'{max(plant.swing(x) for x in xs):.4g}; state written to {args.output}')
    if args.plot:
        from vib_smoother_ros.plots import plot_runs

        runs = [(Path(args.input).stem, t, cmd, np.array([plant.swing(x) for x in xs]))]
        if args.compare:
            t2, cmd2, xs2 = run_log(plant, args.compare)
            runs.append((Path(args.compare).stem, t2, cmd2, np.array([plant.swing(x)
                                                                       for x in xs2])))
        plot_runs(runs, args.plot, title=f'{plant.name}')
        print(f'plot written to {args.plot}')
