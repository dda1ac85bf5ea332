"""The ``vib-smoother`` command line run inside the test process: what the console script runs
(``cli.main.main``), without an interpreter's start-up per call.  test/test_cli.py checks that
the console script, as a real process, exits with what this sees."""

import contextlib
import io
import subprocess

from vib_smoother_ros.cli.main import main


def cli(*args):
    """Run one command line; its exit code, stdout and stderr as a CompletedProcess."""
    args = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(args)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code if isinstance(exc.code, int) else 2
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())
