"""Entry point of ``vib-smoother``: one subcommand per job, one-line errors with exit code 2.

User errors (bad options, files, bags, parameters, designs) print one line naming the problem and
exit 2; Ctrl-C exits 130 after the command has cleaned up (no partial output is left), a SIGTERM
143 after the same clean-up; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from importlib.metadata import PackageNotFoundError, version
from typing import NoReturn

from vib_smoother_ros.bags.io import BagError
from vib_smoother_ros.cli import (
    bag_cmd,
    design_cmd,
    filter_cmd,
    identify_cmd,
    interrupt_status,
    simulate_cmd,
    sweep_cmd,
    view_cmd,
)
from vib_smoother_ros.cli.common import CliError
from vib_smoother_ros.codec import DecodeError
from vib_smoother_ros.engine.config import ConfigError
from vib_smoother_ros.params import ParamError
from vib_smoother_ros.params_file import ParamsFileError
from vib_smoother_ros.plants.simulate import DivergenceError
from vib_smoother_ros.shaping.kernels import ShaperDesignError

USER_ERRORS = (CliError, BagError, ConfigError, ParamError, ParamsFileError, ShaperDesignError,
               DecodeError, DivergenceError, OSError)
"""Errors of the user's input: one line, exit 2 (OSError: a file named cannot be read or
written; DivergenceError: plant parameters or a motion beyond the model's validity)."""


def _version() -> str:
    try:
        return version('vib_smoother_ros')
    except PackageNotFoundError:
        return 'unknown'


def _quiet(_unraisable: object) -> None:
    """An unraisable-exception hook that prints nothing (see :func:`main`)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line like every other user error (exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f'{self.prog}: error: {message} (see {self.prog} --help)\n')


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every subcommand registered (subparsers take its class)."""
    parser = _Parser(
        prog='vib-smoother', description='Swing-free command shaping for cranes and flexible '
        'systems (Huang 2023): design, analyse and run input shapers and command smoothers.')
    parser.add_argument('--version', action='version', version=f'%(prog)s {_version()}')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for module in (design_cmd, filter_cmd, simulate_cmd, bag_cmd, identify_cmd, sweep_cmd,
                   view_cmd):
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; user errors print one line and return 2, Ctrl-C returns 130."""
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except BrokenPipeError:  # e.g. piped into head (an OSError: before the user errors)
        _quiet_stdout()
        return 0
    except USER_ERRORS as err:
        print(f'vib-smoother {args.command}: error: {err}'.splitlines()[0], file=sys.stderr)
        return 2
    except KeyboardInterrupt as stop:
        return _interrupted(args.command, stop)
    except Exception as err:
        stop = _from_interrupt(err)
        if stop is not None:  # numba re-raises an interrupt in its loader as SystemError
            return _interrupted(args.command, stop)
        raise
    return 0


def _quiet_stdout() -> None:
    """Point stdout at devnull: the reader went away, and the interpreter's flush at exit
    would fail again (Python's documented recipe for SIGPIPE)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def _from_interrupt(err: BaseException) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt ``err`` was raised while handling, or because of; None if none."""
    seen: set[int] = set()
    cause: BaseException | None = err
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return cause
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return None


def _interrupted(command: str, stop: KeyboardInterrupt) -> int:
    word, status = interrupt_status(stop)
    print(f'vib-smoother {command}: {word}; no partial output was left', file=sys.stderr)
    # The interrupt can leave a library's objects half-built (numba's compiled kernels loading);
    # their destructors may then fail at exit, which Python would print as 'Exception ignored'
    # tracebacks after the line above.  The outputs are cleaned up by now.
    sys.unraisablehook = _quiet
    return status


if __name__ == '__main__':  # python -m: the console script's entry, SIGTERM handler included
    from vib_smoother_ros.cli import run

    sys.exit(run())
