"""The ``vib-smoother`` command line run inside the test process: what the console script runs
(``cli.main.main``), without an interpreter's start-up per call.  test/test_cli.py checks that
the console script, as a real process, exits with what this sees."""

import contextlib
import io
import subprocess
import warnings
from typing import Final

from vib_smoother_ros.cli.main import main

# What a plain interpreter ignores (the warnings filter it starts with, outside __main__)
QUIET: Final = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


def cli(*args):
    """Run one command line; its exit code, stdout and stderr as a CompletedProcess.  Warnings
    go to stderr under a plain interpreter's filter, and ``SystemExit`` gives the exit code a
    process would (None: 0; a message: printed, 1), so stderr is what a user would see."""
    args = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    with (contextlib.redirect_stdout(out), contextlib.redirect_stderr(err),
          warnings.catch_warnings()):
        warnings.resetwarnings()
        for category in QUIET:
            warnings.simplefilter('ignore', category)

        def show(message, category, filename, lineno, _file=None, line=None):
            err.write(warnings.formatwarning(message, category, filename, lineno, line))
        warnings.showwarning = show
        try:
            code = main(args)
        except SystemExit as exc:  # argparse's --help, --version and usage errors
            code = exc.code
            if code is None:
                code = 0
            elif not isinstance(code, int):
                print(code, file=err)
                code = 1
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())
