"""Long bags through the command line: wall time and peak resident memory of ``replay`` with the
bridge-crane plant, and of ``report`` and ``report --json`` on its output.

Each command runs as its own process (``vib-smoother`` as a user runs it, progress bar off) and
reports its own peak resident set size on exit: ``VmHWM`` of ``/proc/self/status``, the high-water
mark of the process's memory since it was started.  (Not ``ru_maxrss``: Linux carries the
high-water mark of the forked parent's memory across ``exec`` into it.)
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vib_smoother_ros.bags.scenarios import scenarios, write_scenario

ROOT = Path(__file__).resolve().parents[1]


_PEAK = """
import atexit, runpy, sys
out = sys.argv.pop(1)
def peak():
    with open('/proc/self/status') as fh, open(out, 'w') as dst:
        dst.write(next(line for line in fh if line.startswith('VmHWM')).split()[1])
atexit.register(peak)
sys.argv[0] = 'vib-smoother'
runpy.run_module('vib_smoother_ros.cli.main', run_name='__main__')
"""


def _run(args: list[str], tmp: Path) -> tuple[float, float]:
    """Wall time [s] and peak resident memory [MB] of one ``vib-smoother`` command."""
    peak = tmp / 'peak_kib'
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, '-c', _PEAK, str(peak), *args], cwd=ROOT,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        msg = f'vib-smoother {" ".join(args)}: exit {proc.returncode}: {proc.stderr}'
        raise RuntimeError(msg)
    return wall, int(peak.read_text()) / 1024.0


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
                                        'bridge_crane', '--output', str(out), '--quiet'],
                                       Path(tmp))
            report_s, report_mb = _run(['report', str(out), '--quiet'], Path(tmp))
            json_s, json_mb = _run(['report', str(out), '--json', '--quiet'], Path(tmp))
        rows.append({'bag_s': hours * 3600.0, 'replay_s': replay_s, 'replay_mb': replay_mb,
                     'replay_real_time_factor': hours * 3600.0 / replay_s,
                     'report_s': report_s, 'report_mb': report_mb, 'report_json_s': json_s,
                     'report_json_mb': json_mb})
    return rows
