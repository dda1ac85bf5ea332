"""``vib-smoother design`` and ``vib-smoother sensitivity``."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

import numpy as np

from vib_smoother_ros.cli.common import (
    CliError,
    add_design_arguments,
    add_overwrite_argument,
    add_rate_argument,
    check_compare,
    design_point,
    kernel_from_args,
    plot_file,
    tick_rate,
    write_plot,
)
from vib_smoother_ros.engine.config import ConfigError, check_rate
from vib_smoother_ros.shaping.analysis import insensitivity_band, sensitivity_curve
from vib_smoother_ros.shaping.designs import SHAPER_NAMES
from vib_smoother_ros.shaping.discretize import fir_taps, taps_delay_s

if TYPE_CHECKING:
    import argparse

DEFAULT_COMPARE = 'zv,zvd,ei,one-piece,two-piece,three-piece'
LEVEL = (0.0, 1.0)  # sensitivity --level: a residual fraction strictly between
MAX_RATIO = (1.0, 50.0)  # sensitivity --max-ratio: above 1, at most 50 [omega/omega_m]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the two subcommands."""
    p = sub.add_parser('design', help='design a shaper or smoother and print its taps')
    add_design_arguments(p)
    add_rate_argument(p, 'tap rate')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.set_defaults(func=run_design)

    p = sub.add_parser('sensitivity', help='residual vibration over frequency, insensitivity band')
    add_design_arguments(p)
    p.add_argument('--level', type=float, default=0.05, metavar='L',
                   help=f'band level, above {LEVEL[0]:g} and below {LEVEL[1]:g} (default 0.05)')
    p.add_argument('--max-ratio', type=float, default=5.0, metavar='R',
                   help=f'largest omega/omega_m examined, above {MAX_RATIO[0]:g}, at most '
                   f'{MAX_RATIO[1]:g} (default 5)')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--plot', metavar='FILE.png', help='write sensitivity curves to a figure')
    p.add_argument('--compare', metavar='S2,S3,...',
                   help=f'shapers drawn beside it in the plot (default {DEFAULT_COMPARE})')
    add_overwrite_argument(p)
    p.set_defaults(func=run_sensitivity)


def run_design(args: argparse.Namespace) -> None:
    """Print the design: impulses (for shapers), taps at the rate, duration and delay."""
    kernel = kernel_from_args(args)
    rate = tick_rate(args.rate)
    try:
        check_rate(kernel, rate)
    except ConfigError as err:
        raise CliError(f'--rate: {err}') from None
    taps = fir_taps(kernel, rate)
    out = {
        'shaper': kernel.name, 'frequency_hz': kernel.frequency_hz,
        'damping': kernel.damping_ratio, 'vtol': design_point(args)['vtol'],
        'duration_s': kernel.duration_s,
        'delay_s': kernel.delay_s, 'taps_delay_s': taps_delay_s(taps, rate), 'rate_hz': rate,
        'taps': taps.tolist(), **{k: v for k, v in kernel.notes.items() if k != 'v_tol'},
    }
    if kernel.is_impulsive:
        out['impulses'] = [[t, a] for t, a in kernel.impulses()]
    if args.json:
        print(json.dumps(out))
        return
    none = ' (the identity: no shaping)' if kernel.name == 'none' else ''
    print(f'{kernel.name}{none} at {kernel.frequency_hz:.6g} Hz, damping {kernel.damping_ratio:g}')
    print(f'  duration {kernel.duration_s:.6g} s, mean delay {kernel.delay_s:.6g} s')
    for k, v in kernel.notes.items():
        print(f'  {k} = {v:.6g}')
    if kernel.is_impulsive:
        print('  impulses:   time [s]    amplitude')
        for t, a in kernel.impulses():
            print(f'           {t:10.6f}   {a:10.6f}')
    print(f'  {taps.size} taps at {rate:g} Hz (sum {taps.sum():.15f}); first ones:')
    print('  ' + ' '.join(f'{x:.5f}' for x in taps[:10]) + (' ...' if taps.size > 10 else ''))


def run_sensitivity(args: argparse.Namespace) -> None:
    """Print the band and the curve; optionally plot several shapers together."""
    if not LEVEL[0] < args.level < LEVEL[1]:
        raise CliError(f'--level must be above {LEVEL[0]:g} and below {LEVEL[1]:g}, got '
                       f'{args.level}')
    if not MAX_RATIO[0] < args.max_ratio <= MAX_RATIO[1]:
        raise CliError(f'--max-ratio must be above {MAX_RATIO[0]:g}, at most {MAX_RATIO[1]:g}, '
                       f'got {args.max_ratio}')
    compare = DEFAULT_COMPARE if args.compare is None else args.compare
    unknown = [n for n in compare.split(',') if n and n not in SHAPER_NAMES]
    if unknown:
        raise CliError(f'--compare: unknown shaper {unknown[0]!r}; valid: {" ".join(SHAPER_NAMES)}')
    check_compare(args)
    plot_file(args.plot, overwrite=args.overwrite)
    kernel = kernel_from_args(args)
    try:
        band = insensitivity_band(kernel, level=args.level, max_ratio=args.max_ratio)
    except ValueError as err:  # e.g. an equiripple EI at 5.02 % against the default 5 %
        raise CliError(f'{err}: no band to give at that level; raise it with --level') from None
    ratios = np.linspace(0.0, args.max_ratio, 501)[1:]
    curve = sensitivity_curve(kernel, ratios)
    if args.plot:
        from vib_smoother_ros.plots import plot_sensitivity

        names = [args.shaper] + [s for s in compare.split(',') if s and s != args.shaper]
        kernels = [kernel_from_args(args, n) for n in names]
        write_plot(args.plot, lambda path: plot_sensitivity(
            kernels, str(path), level=args.level, max_ratio=args.max_ratio),
            overwrite=args.overwrite)
    if args.json:
        print(json.dumps({'shaper': kernel.name, 'frequency_hz': kernel.frequency_hz,
                          'damping': kernel.damping_ratio, 'level': args.level,
                          'band': [band.lo, band.hi], 'duration_s': kernel.duration_s,
                          'ratio': ratios.tolist(), 'residual': curve.tolist()}))
        return
    hi = 'inf' if band.hi is None else f'{band.hi:.4f}'
    print(f'{kernel.name}: V <= {args.level:g} for omega/omega_m in [{band.lo:.4f}, {hi}]'
          f' (checked up to {args.max_ratio:g}); duration {kernel.duration_s:.4g} s')
    print('  omega/omega_m   V [%]')
    for r in (0.5, 0.75, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.2, 1.5, 2.0, 3.0):
        if r <= args.max_ratio:
            v = float(sensitivity_curve(kernel, np.array([r]))[0])
            print(f'  {r:12.3f}   {100 * v:7.3f}')
    if args.plot:
        print(f'  plot written to {args.plot}')
