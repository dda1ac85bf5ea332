"""The ``vib-smoother`` command line (no ROS but ``play`` and ``view``): its subcommands are
registered in :mod:`.main`.

:func:`run` is the console script: it imports the command line (numpy, scipy, rosbags: about a
second) inside its own guard, so a Ctrl-C during start-up exits 130 with one line, like one
during the work (:mod:`.main`).  A SIGTERM (``kill``, a service manager's stop) is raised as
:class:`Terminated`, a KeyboardInterrupt: the same clean-up as a Ctrl-C, exit 143.
"""

import signal
import sys
from types import FrameType


class Terminated(KeyboardInterrupt):
    """A SIGTERM, raised where a Ctrl-C raises KeyboardInterrupt (exit 128 + 15)."""


def interrupt_status(interrupt: KeyboardInterrupt) -> tuple[str, int]:
    """What stopped the command, in a word, and its exit status: 130 for SIGINT, 143 for SIGTERM
    (the shells' 128 + signal number)."""
    if isinstance(interrupt, Terminated):
        return 'terminated', 128 + signal.SIGTERM
    return 'interrupted', 128 + signal.SIGINT


def _terminate(_signum: int, _frame: FrameType | None) -> None:
    raise Terminated


def run() -> int:
    """Console script ``vib-smoother``."""
    signal.signal(signal.SIGTERM, _terminate)
    try:
        from vib_smoother_ros.cli.main import main
    except KeyboardInterrupt as stop:
        word, status = interrupt_status(stop)
        print(f'vib-smoother: {word}', file=sys.stderr)
        return status
    return main()
