"""What the subcommands share: the design-point options, user errors, progress and outputs."""

from __future__ import annotations

import json
import math
import shutil
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from vib_smoother_ros.engine.config import BY_NAME
from vib_smoother_ros.params import ParamError
from vib_smoother_ros.shaping.designs import DERIVATIVES, SHAPER_NAMES, design
from vib_smoother_ros.shaping.tuning import pendulum_hz
from vib_smoother_ros.types import MAX_GAP_S

if TYPE_CHECKING:
    import argparse
    from collections.abc import Callable, Iterable, Iterator

    from vib_smoother_ros.shaping.kernels import Kernel


class CliError(Exception):
    """A user error: printed as one line, exit code 2."""


def add_design_arguments(p: argparse.ArgumentParser, *, shaper: bool = True,
                         required: bool = True) -> None:
    """Options that name a design point: shaper, frequency or cable length, damping, vtol."""
    if shaper:
        p.add_argument('shaper', nargs=None if required else '?',
                       help='one of: ' + ' '.join(SHAPER_NAMES))
    src = p.add_mutually_exclusive_group(required=required)
    src.add_argument('--frequency', type=float, metavar='HZ', help='design frequency [Hz]')
    src.add_argument('--cable-length', type=float, metavar='M',
                     help='pendulum cable length [m]; frequency = sqrt(g/(L+offset))/(2 pi)')
    p.add_argument('--rigging-offset', type=float, default=0.0, metavar='M',
                   help='added to the cable length [m] (hook and rigging), default 0')
    p.add_argument('--damping', type=float, default=0.0, metavar='Z',
                   help='design damping ratio, 0 <= Z < 1 (default 0)')
    p.add_argument('--vtol', type=float, default=0.05, metavar='V',
                   help='tolerable vibration for EI-type and three-piece designs (default 0.05)')
    p.add_argument('--derivatives', type=int, default=1, metavar='N',
                   help=f'two-piece family order {DERIVATIVES[0]}-{DERIVATIVES[1]}: 1 two-piece, '
                   '2 s2D, 3 s3D (default 1)')


def design_frequency_hz(args: argparse.Namespace) -> float:
    """The design frequency from ``--frequency`` or ``--cable-length`` [Hz], each option inside
    the range of the smoother parameter it stands for (``frequency_hz``, ``cable_length_m``,
    ``rigging_offset_m``)."""
    if args.frequency is not None:
        return _as_param(args.frequency, 'frequency_hz', '--frequency')
    return pendulum_hz(length_m=_as_param(args.cable_length, 'cable_length_m', '--cable-length'),
                       rigging_offset_m=_as_param(args.rigging_offset, 'rigging_offset_m',
                                                  '--rigging-offset'))


def _as_param(value: float, name: str, option: str) -> float:
    try:
        return float(BY_NAME[name].coerce(value))  # type: ignore[arg-type]
    except ParamError as err:
        raise CliError(f'{option}: {err}') from None


def kernel_from_args(args: argparse.Namespace, shaper: str | None = None) -> Kernel:
    """Design the kernel the options describe."""
    return design(shaper or args.shaper, frequency_hz=design_frequency_hz(args),
                  damping_ratio=args.damping, v_tol=args.vtol, derivatives=args.derivatives)


def positive_rate(rate: float) -> float:
    """Check a tick rate [Hz]."""
    if not (math.isfinite(rate) and 0.0 < rate <= 100_000.0):
        raise CliError(f'--rate must be in (0, 100000] Hz, got {rate}')
    return rate


def add_params_argument(p: argparse.ArgumentParser, what: str, *, required: bool = False
                        ) -> None:
    """``--params FILE`` (repeatable): params files read in order, later ones winning, as the
    nodes read several ``--params-file`` (a config, then an ``identify --output`` tuning)."""
    p.add_argument('--params', action='append', required=required, default=[],
                   metavar='config/X.yaml',
                   help=f'{what} (repeat for more files; later files win)')


def add_max_gap_argument(p: argparse.ArgumentParser, between: str) -> None:
    """``--max-gap S``: the longest gap ``between`` inputs (default :data:`MAX_GAP_S`)."""
    p.add_argument('--max-gap', type=float, default=MAX_GAP_S, metavar='S',
                   help=f'refuse a gap between {between} longer than this [s] (default '
                   f'{MAX_GAP_S:g})')


def max_gap_s(args: argparse.Namespace) -> float:
    """The ``--max-gap`` given, checked positive."""
    if not args.max_gap > 0.0:
        raise CliError(f'--max-gap must be positive, got {args.max_gap}')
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
