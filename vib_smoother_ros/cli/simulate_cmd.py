"""``vib-smoother simulate``, ``move`` and ``modes``: the plants and target moves offline."""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Final

import numpy as np

from vib_smoother_ros.bags.io import staged
from vib_smoother_ros.cli import csvlog
from vib_smoother_ros.cli.common import (
    CliError,
    add_design_arguments,
    add_max_gap_argument,
    add_output_arguments,
    add_params_argument,
    add_rate_argument,
    check_compare,
    design_values,
    distinct_outputs,
    help_range,
    max_gap_s,
    offline_overrides,
    plot_file,
    tick_rate,
    write_plot,
)
from vib_smoother_ros.engine.config import SmootherConfig
from vib_smoother_ros.engine.driver import Driver
from vib_smoother_ros.engine.moves import trapezoid, trapezoid_duration_s
from vib_smoother_ros.params_file import parse_value
from vib_smoother_ros.plants.base import modes, swing_unit
from vib_smoother_ros.plants.registry import PLANT_NAMES, make_plant, plant_def
from vib_smoother_ros.plants.settings import plant_from_files
from vib_smoother_ros.plants.simulate import step
from vib_smoother_ros.shaping.discretize import fir_taps
from vib_smoother_ros.types import AXES, NS_PER_S

if TYPE_CHECKING:
    import argparse

    from vib_smoother_ros.plants.base import Plant

MAX_SAMPLE_S: Final = 0.01  # simulate samples the state at least this often between rows [s]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommands."""
    p = sub.add_parser('simulate', help='run a simulated plant on a command log')
    _plant_arguments(p)
    p.add_argument('--input', required=True, metavar='CMD.csv',
                   help='command log (the format of vib-smoother filter)')
    p.add_argument('--output', required=True, metavar='STATE.csv', help='state trace to write')
    p.add_argument('--plot', metavar='FILE.png', help='plot commands and swing over time')
    p.add_argument('--compare', metavar='CMD2.csv',
                   help='a second command log drawn beside the first in the plot')
    add_max_gap_argument(p, 'rows')
    add_output_arguments(p)
    p.set_defaults(func=run_simulate)

    p = sub.add_parser('modes', help="a plant's linearised modes (frequency, damping)")
    _plant_arguments(p)
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.set_defaults(func=run_modes)

    p = sub.add_parser('move', help='the command the node sends for a move_by, as a CSV')
    p.add_argument('--distance', type=float, required=True, metavar='D',
                   help='displacement along linear.x [m]')
    add_design_arguments(p, shaper=False)
    p.add_argument('--shaper', required=True, help='shaper or smoother (as for design)')
    p.add_argument('--max-velocity', type=float, required=True, metavar='V',
                   help=f'speed limit [m/s], {help_range("max_velocity", above=True)}')
    p.add_argument('--max-acceleration', type=float, required=True, metavar='A',
                   help=f'acceleration limit [m/s^2], {help_range("max_acceleration")}')
    add_rate_argument(p, 'tick rate')
    p.add_argument('--output', required=True, metavar='CMD.csv', help='command to write')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    add_output_arguments(p)
    p.set_defaults(func=run_move)


def _plant_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument('plant', help='one of: ' + ' '.join(PLANT_NAMES))
    add_params_argument(p, "a params file: its plant section's parameters")
    p.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                   help='override one plant parameter (repeatable)')


def plant_from_args(args: argparse.Namespace) -> Plant:
    """Build the plant from --params and --set."""
    values: dict[str, object] = {}
    if args.params:
        _, values, warnings = plant_from_files(args.params, model=args.plant)
        for w in warnings:
            print(f'vib-smoother: warning: {w}', file=sys.stderr)
    for item in args.set:
        name, sep, value = item.partition('=')
        if not sep or not value.strip():
            raise CliError(f'--set takes NAME=VALUE, got {item!r}')
        values[name.strip()] = parse_value(value.strip())
    return make_plant(args.plant, values)


def _run_log(plant: Plant, path: str, gap_s: float
             ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Times, commands and states of the plant over a command log, each row's command held
    until the next row (zero-order hold), refusing a gap between rows over ``gap_s`` [s] (a log in
    nanoseconds would simulate for decades).  The state is sampled at every row and at least
    every ``MAX_SAMPLE_S`` between rows: a log of the changes only (t = 0, 1, 10 s) showed an
    eighth of the peak swing, sampled where it happened to be small.  Of rows with one time, the
    last holds (its command is the one played)."""
    t: list[float] = []
    cmd: list[list[float]] = []
    xs: list[np.ndarray] = []
    x = plant.initial_state()
    for _, row in csvlog.rows(path, max_gap_s=gap_s):
        c = [row.get(a, 0.0) for a in AXES]
        if t and row['t'] == t[-1]:
            cmd[-1] = c
            continue
        if t:
            t0, held = t[-1], cmd[-1]
            n = max(1, math.ceil((row['t'] - t0) / MAX_SAMPLE_S - 1e-9))
            h = (row['t'] - t0) / n
            for k in range(n):
                x = step(plant, t0 + k * h - t[0], x, np.asarray(held), h)
                if k < n - 1:
                    t.append(t0 + (k + 1) * h)
                    cmd.append(held)
                    xs.append(x)
        t.append(row['t'])
        cmd.append(c)
        xs.append(x)
    if not t:
        raise CliError(f'{path}: no data rows')
    return np.array(t), np.array(cmd), xs


def run_simulate(args: argparse.Namespace) -> None:
    """Simulate (and the compared log), then write the state CSV and the plot through staging
    names: a bad compared log or plot name leaves nothing written."""
    check_compare(args)
    distinct_outputs(output=args.output, plot=args.plot)
    inputs = [p for p in (args.input, *args.params, args.compare) if p]
    plot_file(args.plot, overwrite=args.overwrite, inputs=inputs)
    gap = max_gap_s(args)
    plant = plant_from_args(args)
    info = csvlog.scan(args.input, max_gap_s=gap)
    if info.has_length:
        print(f'vib-smoother simulate: note: the {csvlog.LENGTH} column of {args.input} is '
              f'ignored; {plant.name} simulates its own hoist', file=sys.stderr)
    t, cmd, xs = _run_log(plant, args.input, gap)
    runs = [(Path(args.input).stem, t, cmd, np.array([plant.swing(x) for x in xs]))]
    if args.plot and args.compare:
        t2, cmd2, xs2 = _run_log(plant, args.compare, gap)
        runs.append((Path(args.compare).stem, t2, cmd2, np.array([plant.swing(x) for x in xs2])))
    with staged(args.output, overwrite=args.overwrite, inputs=inputs) as tmp, \
            tmp.open('w', newline='') as fh:
        w = csv.writer(fh)
        names = list(plant.joints(xs[0], cmd[0]))
        w.writerow(['t', *names, *(f'{n}_rate' for n in names), 'swing'])
        for tk, c, x in zip(t, cmd, xs, strict=True):
            joints = plant.joints(x, c)
            w.writerow([f'{tk:.6f}', *(f'{joints[n][0]:.9g}' for n in names),
                        *(f'{joints[n][1]:.9g}' for n in names), f'{plant.swing(x):.9g}'])
        if args.plot:  # inside: a plot that fails keeps the CSV from being written too
            from vib_smoother_ros.plots import plot_runs

            write_plot(args.plot, lambda path: plot_runs(runs, str(path), title=plant.name,
                                                           swing_unit=swing_unit(names)),
                       overwrite=args.overwrite, inputs=inputs)
    print(f'{plant.name}: {len(t)} samples over {t[-1] - t[0]:.3g} s, peak swing '
          f'{float(runs[0][3].max()):.4g} {swing_unit(names)}; state written to {args.output}')
    if args.plot:
        print(f'plot written to {args.plot}')


def run_modes(args: argparse.Namespace) -> None:
    """The plant's modes about its initial state, from the equations it integrates."""
    plant = plant_from_args(args)
    found = modes(plant)
    oscillatory = [{'frequency_hz': f, 'damping_ratio': z} for f, z in found.oscillatory]
    real = [{'rate_per_s': r} for r in found.real]
    if args.json:
        print(json.dumps({'plant': plant.name, 'modes': oscillatory, 'real_modes': real}))
        return
    print(f'{plant.name} ({plant_def(args.plant).description}): linearised about rest')
    print('  mode  frequency [Hz]  [rad/s]   damping ratio')
    for i, m in enumerate(oscillatory):
        print(f'  {i + 1:4d}  {m["frequency_hz"]:14.6g}  {2 * math.pi * m["frequency_hz"]:8.5g}'
              f'  {m["damping_ratio"]:13.4g}')
    if real:
        print('  real (non-oscillating) modes, decay rate [1/s]: '
              + ', '.join(f'{r["rate_per_s"]:.4g}' for r in real))


def run_move(args: argparse.Namespace) -> None:
    """The command a move_by gives, through the one driver, written as t, linear.x."""
    rate = tick_rate(args.rate)
    if not (math.isfinite(args.distance) and args.distance != 0.0):
        raise CliError(f'--distance must be finite and not 0 (a move of 0 sends nothing), '
                       f'got {args.distance}')
    for name in ('max_velocity', 'max_acceleration'):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0.0):
            raise CliError(f'--{name.replace("_", "-")} must be positive, got {v}')
    config = SmootherConfig.from_mapping({
        'shaper': args.shaper, 'rate_hz': rate, 'axes': ('linear.x',),
        'max_velocity': (args.max_velocity,) * 6, 'max_acceleration': (args.max_acceleration,) * 6,
        **offline_overrides(), **design_values(args)})
    driver = Driver(config, name='move')
    period = driver.period_ns
    driver.move(0, 0, args.distance)
    samples: list[float] = []
    limit = 0
    k = 0
    while k < 2 or not driver.engine.idle:
        tick = driver.tick(k * period)
        if driver.engine.status().refused_moves:
            raise CliError(f'move refused: {driver.engine.status().last_refusal}')
        if k == 0:  # planned, not refused (a 1e307 m move's tick count overflowed before)
            limit = round((config.settle_s() + trapezoid_duration_s(
                args.distance, args.max_velocity, args.max_acceleration) + 10.0) * rate)
        samples.append(float(tick.command[0]))
        k += 1
        if k > limit:
            raise CliError('the move did not finish; this is a bug, please report it')
    with staged(args.output, overwrite=args.overwrite) as tmp, tmp.open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['t', 'linear.x'])
        for i, v in enumerate(samples):
            w.writerow([repr(i * period / NS_PER_S), repr(v)])
    y = np.array(samples)
    moving = np.flatnonzero(np.abs(y) > 1e-12)
    last = int(moving[-1]) + 1 if moving.size else 0
    kernel = config.design(config.shaper, config.tunings[0], config.cable_length_m)
    out = {'distance_m': float(y.sum() / rate), 'duration_s': last / rate,
           'trapezoid_s': len(trapezoid(args.distance, args.max_velocity, args.max_acceleration,
                                        1.0 / rate)) / rate,
           'kernel_s': (fir_taps(kernel, rate).size - 1) / rate,
           'continuous_s': trapezoid_duration_s(args.distance, args.max_velocity,
                                                args.max_acceleration) + kernel.duration_s,
           'peak_velocity': float(np.abs(y).max()),
           'peak_acceleration': float(np.abs(np.diff(y)).max() * rate) if y.size > 1 else 0.0,
           'rate_hz': rate, 'output': args.output}
    if args.json:
        print(json.dumps(out))
    else:
        print(f'move of {args.distance:g} m: {out["distance_m"]:.6f} m travelled in '
              f'{out["duration_s"]:.3f} s (trapezoid {out["trapezoid_s"]:.3f} s + kernel '
              f'{out["kernel_s"]:.3f} s); peak {out["peak_velocity"]:.4g} m/s, '
              f'{out["peak_acceleration"]:.4g} m/s^2; written to {args.output}')
