"""Entry point of ``vib-smoother``: one subcommand per job, one-line errors with exit code 2."""

from __future__ import annotations

import argparse
import sys

from vib_smoother_ros.cli import bag_cmd, design_cmd, filter_cmd, simulate_cmd
from vib_smoother_ros.cli.common import CliError


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog='vib-smoother', description='Swing-free command shaping for cranes and flexible '
        'systems (Huang 2023): design, analyse and run input shapers and command smoothers.')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    design_cmd.register(sub)
    filter_cmd.register(sub)
    simulate_cmd.register(sub)
    bag_cmd.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; user errors print one line and return 2."""
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except (CliError, ValueError, OSError) as err:
        print(f'vib-smoother {args.command}: error: {err}', file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. piped into head
        return 0
    return 0


if __name__ == '__main__':
    sys.exit(main())
