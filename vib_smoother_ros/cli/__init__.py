"""The ``vib-smoother`` command line (no ROS but ``play`` and ``view``): its subcommands are
registered in :mod:`.main`.

:func:`run` is the console script: it imports the command line (numpy, scipy, rosbags: about a
second) inside its own guard, so a Ctrl-C during start-up exits 130 with one line, like one
during the work (:mod:`.main`).
"""

import sys


def run() -> int:
    """Console script ``vib-smoother``."""
    try:
        from vib_smoother_ros.cli.main import main
    except KeyboardInterrupt:
        print('vib-smoother: interrupted', file=sys.stderr)
        return 130
    return main()
