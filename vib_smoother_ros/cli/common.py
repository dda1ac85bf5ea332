"""What the subcommands share: the design-point options, user errors, progress and outputs."""

from __future__ import annotations

import json
import math
import shutil
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Final

from vib_smoother_ros.engine.config import BY_NAME
from vib_smoother_ros.params import ParamError
from vib_smoother_ros.shaping.designs import SHAPER_NAMES, design
from vib_smoother_ros.shaping.tuning import pendulum_hz
from vib_smoother_ros.types import MAX_GAP_S

if TYPE_CHECKING:
    import argparse
    from collections.abc import Callable, Iterable, Iterator

    from vib_smoother_ros.params import Value
    from vib_smoother_ros.shaping.kernels import Kernel


class CliError(Exception):
    """A user error: printed as one line, exit code 2."""


# the design options and the smoother parameters they stand for (their defaults and ranges)
DESIGN_OPTIONS: Final = {'rigging_offset': 'rigging_offset_m', 'damping': 'damping_ratio',
                         'vtol': 'vtol', 'derivatives': 'derivatives'}


def help_range(name: str, *, above: bool = False) -> str:
    """The range of the smoother parameter ``name`` as help text says it: ``LO to HI``, or
    ``above LO, at most HI`` where a command refuses the low end itself (``above``)."""
    spec = BY_NAME[name]
    return f'above {spec.lo:g}, at most {spec.hi:g}' if above else f'{spec.lo:g} to {spec.hi:g}'


def add_design_arguments(p: argparse.ArgumentParser, *, shaper: bool = True,
                         required: bool = True, params: bool = False) -> None:
    """Options that name a design point: shaper, frequency or cable length, damping, vtol
    (``params``: their defaults are a params file's)."""
    if shaper:
        p.add_argument('shaper', nargs=None if required else '?',
                       help='one of: ' + ' '.join(SHAPER_NAMES))
    src = p.add_mutually_exclusive_group(required=required)
    src.add_argument('--frequency', type=float, metavar='HZ',
                     help=f'design frequency [Hz], {help_range("frequency_hz")}')
    src.add_argument('--cable-length', type=float, metavar='M',
                     help=f'pendulum cable length [m], {help_range("cable_length_m")}; frequency = '
                     'sqrt(g/(L+offset))/(2 pi)')
    for option, metavar, kind, what in (
            ('rigging_offset', 'M', float, 'added to the cable length [m] (hook and rigging)'),
            ('damping', 'Z', float, 'design damping ratio'),
            ('vtol', 'V', float, 'tolerable vibration for EI-type and three-piece designs'),
            ('derivatives', 'N', int, 'two-piece family order: 1 two-piece, 2 s2D, 3 s3D')):
        spec = BY_NAME[DESIGN_OPTIONS[option]]
        p.add_argument('--' + option.replace('_', '-'), type=kind, metavar=metavar,
                       help=f'{what}, {help_range(DESIGN_OPTIONS[option])} (default: '
                       f'{"the params, else " if params else ""}{spec.default:g})')


def design_values(args: argparse.Namespace) -> dict[str, object]:
    """The smoother parameters the design options on the command line give, each checked
    against the range of the parameter it stands for; ``--frequency`` or ``--cable-length``
    also choose the tuning (``frequency`` or ``pendulum``)."""
    values: dict[str, object] = {}
    for option, name in DESIGN_OPTIONS.items():
        value = getattr(args, option)
        if value is not None:
            values[name] = _as_param(value, name, '--' + option.replace('_', '-'))
    if args.frequency is not None:
        values.update(tuning='frequency',
                      frequency_hz=_as_param(args.frequency, 'frequency_hz', '--frequency'))
    elif args.cable_length is not None:
        values.update(tuning='pendulum', cable_length_m=_as_param(
            args.cable_length, 'cable_length_m', '--cable-length'))
    return values


def _as_param(value: object, name: str, option: str) -> Value:
    try:
        return BY_NAME[name].coerce(value)
    except ParamError as err:
        raise CliError(f'{option}: {err}') from None


def design_point(args: argparse.Namespace) -> dict[str, Value]:
    """The design options given, over the smoother's defaults for the others."""
    defaults = {name: BY_NAME[name].default for name in DESIGN_OPTIONS.values()}
    return defaults | design_values(args)  # type: ignore[return-value]


def kernel_from_args(args: argparse.Namespace, shaper: str | None = None) -> Kernel:
    """Design the kernel the options describe (:func:`design_point`)."""
    v = design_point(args)
    frequency = v['frequency_hz'] if v['tuning'] == 'frequency' else pendulum_hz(
        length_m=v['cable_length_m'], rigging_offset_m=v['rigging_offset_m'])
    return design(shaper or args.shaper, frequency_hz=frequency, damping_ratio=v['damping_ratio'],
                  v_tol=v['vtol'], derivatives=v['derivatives'])


def offline_overrides() -> dict[str, float]:
    """The settings of a smoother run over a log rather than live streams: each command holds
    until the next row, for as long as ``command_timeout_s`` allows, and the lengths in the log
    are no stream that can go stale."""
    return {'command_timeout_s': float(BY_NAME['command_timeout_s'].hi),  # type: ignore[arg-type]
            'length_timeout_s': 0.0}


def check_compare(args: argparse.Namespace) -> None:
    """``--compare`` only draws in the plot: refused without ``--plot`` (it did nothing)."""
    if args.compare is not None and not args.plot:
        raise CliError('--compare adds a second curve to the plot: give --plot FILE.png too')


def bag_output(path: str, option: str, note: str = '') -> None:
    """Check the name of a bag to write: it names the rosbag2 folder, so it has no ``.mcap``
    suffix (``X.mcap`` became a folder holding ``X.mcap.mcap``)."""
    if Path(path).suffix == '.mcap':
        raise CliError(f'{option} {path}: names the bag folder, without .mcap{note}')


def add_rate_argument(p: argparse.ArgumentParser, what: str, *, params: bool = False) -> None:
    """``--rate HZ``, in the range of the smoother's ``rate_hz`` (default: its default, or the
    params file's with ``params``)."""
    spec = BY_NAME['rate_hz']
    p.add_argument('--rate', type=float, default=None if params else spec.default, metavar='HZ',
                   help=f'{what} [Hz], {help_range("rate_hz")} (default: '
                   f'{"the params, else " if params else ""}{spec.default:g})')


def tick_rate(rate: float) -> float:
    """Check a ``--rate`` [Hz] against the smoother's ``rate_hz`` range."""
    return float(_as_param(rate, 'rate_hz', '--rate'))  # type: ignore[arg-type]


def add_params_argument(p: argparse.ArgumentParser, what: str, *, required: bool = False
                        ) -> None:
    """``--params FILE`` (repeatable): params files read in order, later ones winning, as the
    nodes read several ``--params-file`` (a config, then an ``identify --output`` tuning)."""
    p.add_argument('--params', action='append', required=required, default=[],
                   metavar='config/X.yaml',
                   help=f'{what} (repeat for more files; later files win)')


MAX_GAP_LIMIT_S: Final = 86_400.0
"""The largest ``--max-gap`` [s]: a day of ticks is minutes of work; ``inf`` would let a stray
stamp make the run endless (and its end overflowed the tick count)."""


def add_max_gap_argument(p: argparse.ArgumentParser, between: str) -> None:
    """``--max-gap S``: the longest gap ``between`` inputs (default :data:`MAX_GAP_S`)."""
    p.add_argument('--max-gap', type=float, default=MAX_GAP_S, metavar='S',
                   help=f'refuse a gap between {between} longer than this [s], above 0, at '
                   f'most {MAX_GAP_LIMIT_S:g} (default {MAX_GAP_S:g})')


def max_gap_s(args: argparse.Namespace) -> float:
    """The ``--max-gap`` given, checked in (0, :data:`MAX_GAP_LIMIT_S`]."""
    if not 0.0 < args.max_gap <= MAX_GAP_LIMIT_S:
        raise CliError(f'--max-gap must be above 0 and at most {MAX_GAP_LIMIT_S:g} s, got '
                       f'{args.max_gap}')
    return float(args.max_gap)


def plot_file(path: str | None, *, overwrite: bool, inputs: Iterable[str | Path] = ()) -> None:
    """Check a ``--plot`` file name before any work: its suffix names the format (``.png``,
    ``.pdf``, ``.svg`` ...), one matplotlib writes, and it may be written (the output rules)."""
    if path is None:
        return
    import matplotlib
    from matplotlib.backend_bases import FigureCanvasBase

    from vib_smoother_ros.bags.io import check_output

    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = Path(path).suffix.lstrip('.').lower()
    if suffix not in formats:
        raise CliError(f'--plot {path}: the suffix names the figure\'s format; use one of '
                       + ' '.join(f'.{f}' for f in sorted(formats)))
    tex = matplotlib.rcParams['pgf.texsystem']
    if suffix == 'pgf' and shutil.which(tex) is None:
        raise CliError(f'--plot {path}: a .pgf figure needs {tex}, which is not installed')
    check_output(path, overwrite=overwrite, inputs=inputs, kind='file')


def distinct_outputs(**outputs: str | None) -> None:
    """Refuse two options naming the same file (``--output x --plot x``); names are the options
    without dashes."""
    seen: dict[Path, str] = {}
    for option, path in outputs.items():
        if path is None:
            continue
        key = Path(path).resolve()
        if key in seen:
            raise CliError(f'--{seen[key]} and --{option} name the same file {path}')
        seen[key] = option


def distinct_bags(bags: Iterable[str | Path]) -> None:
    """Refuse bags that share a storage file: one named twice, or once by its rosbag2 folder and
    once by a file in it.  It would count twice in a fit, or run twice in a sweep.  (The files
    of a split recording, named one by one, are distinct.)"""
    from vib_smoother_ros.bags.io import storage_files

    seen: dict[Path, str | Path] = {}
    for bag in bags:
        path = Path(bag).resolve()
        files = storage_files(path) or [path]
        twice = next((seen[f] for f in files if f in seen), None)
        if twice is not None:
            also = '' if str(twice) == str(bag) else f' (as {twice})'
            raise CliError(f'{bag}: the bag is named twice{also}; each bag counts once')
        seen.update(dict.fromkeys(files, bag))


def topic_names(option: str, names: Iterable[str]) -> None:
    """Refuse any of ``names`` that is not a ROS topic name (rclpy's rules; a relative name is
    checked as it resolves in the root namespace)."""
    from rclpy.exceptions import InvalidTopicNameException
    from rclpy.validate_full_topic_name import validate_full_topic_name

    for name in names:
        try:
            validate_full_topic_name(name if name.startswith('/') else f'/{name}')
        except InvalidTopicNameException as err:
            why = str(err).splitlines()[0].removeprefix('Invalid topic name: ').rstrip(':')
            raise CliError(f'{option}: {name!r} is not a topic name: {why}') from None


def json_text(obj: object) -> str:
    """``obj`` as strict JSON, non-finite numbers (a swing that was NaN) as ``null``: NaN and
    Infinity are not JSON, and strict readers (jq, JavaScript) refuse them."""
    def clean(x: object) -> object:
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [clean(v) for v in x]
        return x
    return json.dumps(clean(obj), allow_nan=False)


def add_overwrite_argument(p: argparse.ArgumentParser) -> None:
    """``--overwrite``, for every command that writes a file."""
    p.add_argument('--overwrite', action='store_true',
                   help='replace an existing output (never an input)')


def add_output_arguments(p: argparse.ArgumentParser) -> None:
    """``--overwrite`` and ``--quiet``, shared by every command that writes and takes long."""
    add_overwrite_argument(p)
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def write_plot(path: str, draw: Callable[[Path], None], *, overwrite: bool,
               inputs: Iterable[str | Path] = ()) -> None:
    """Draw a figure into ``path`` by the output rules (a staging name, ``--overwrite``, never
    an input); ``draw`` saves it to the path it is given, whose suffix is ``path``'s."""
    from vib_smoother_ros.bags.io import staged

    with staged(path, overwrite=overwrite, inputs=inputs) as tmp:
        draw(tmp)


@contextmanager
def progress_bar(args: argparse.Namespace, what: str) -> Iterator[Callable[[float], None]]:
    """A progress callback (fraction done) drawn as a tqdm bar with an ETA on a terminal.

    Quiet with ``--quiet`` or when stderr is not a TTY.  Library code only ever calls back;
    rendering is the command line's business.
    """
    show = not getattr(args, 'quiet', False) and sys.stderr.isatty()
    if not show:
        yield lambda _f: None
        return
    from tqdm import tqdm

    bar = tqdm(total=1000, desc=what, unit='‰', file=sys.stderr, leave=False,
               bar_format='{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}')

    def update(fraction: float) -> None:
        bar.update(max(0, round(1000 * fraction) - bar.n))
    try:
        yield update
    finally:
        bar.close()
