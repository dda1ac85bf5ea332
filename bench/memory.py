"""Long bags through the command line: wall time and peak resident memory of ``replay`` with the
bridge-crane plant, and of ``report`` and ``report --json`` on its output.

Each command runs as its own process (``vib-smoother`` as a user runs it, progress bar off); its
peak resident set size is the kernel's ``ru_maxrss`` of that child alone (``os.wait4``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vib_smoother_ros.bags.scenarios import scenarios, write_scenario

ROOT = Path(__file__).resolve().parents[1]


def _run(args: list[str]) -> tuple[float, float]:
    """Wall time [s] and peak resident memory [MB] of one ``vib-smoother`` command."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, '-m', 'vib_smoother_ros.cli.main', *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        msg = f'vib-smoother {" ".join(args)}: exit {proc.returncode}: {proc.stderr.read()}'
        raise RuntimeError(msg)
    proc.stderr.close()
    return wall, usage.ru_maxrss / 1024.0  # KiB on Linux


def long_bags(quick: bool) -> list[dict[str, float]]:
    """replay --plant bridge_crane, report and report --json on 10-minute and 1-hour bags of
    random teleoperation (one minute in quick mode)."""
    rows = []
    params = str(ROOT / 'config' / 'bridge_crane.yaml')
    for hours in ((1 / 60,) if quick else (1 / 6, 1.0)):
        with tempfile.TemporaryDirectory() as tmp:
            bag = write_scenario(scenarios(hours)[0], Path(tmp))
            out = Path(tmp) / 'replayed'
            replay_s, replay_mb = _run(['replay', str(bag), '--params', params, '--plant',
                                        'bridge_crane', '--output', str(out), '--quiet'])
            report_s, report_mb = _run(['report', str(out), '--quiet'])
            json_s, json_mb = _run(['report', str(out), '--json', '--quiet'])
        rows.append({'bag_s': hours * 3600.0, 'replay_s': replay_s, 'replay_mb': replay_mb,
                     'replay_real_time_factor': hours * 3600.0 / replay_s,
                     'report_s': report_s, 'report_mb': report_mb, 'report_json_s': json_s,
                     'report_json_mb': json_mb})
    return rows
