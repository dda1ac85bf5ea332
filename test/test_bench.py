"""The benchmark runs (quick mode) so a broken benchmark fails CI; timings are not asserted."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.serial  # its node benchmarks load the machine (500 Hz nodes, a 1 kHz stream)
def test_bench_quick_runs_every_part(tmp_path, domain):
    """make bench --quick writes results.md/json with every part and finite figures."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_LOG_DIR=str(tmp_path / 'log'))
    proc = subprocess.run([sys.executable, '-m', 'bench.run', '--quick', '--out', str(tmp_path)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads((tmp_path / 'results.json').read_text())
    for part in ('tick_cost', 'offline', 'replay', 'swing', 'double_pendulum', 'hoisting',
                 'hoist_timing', 'latency', 'tick_to_publish', 'ei_family', 'moves',
                 'stop_prediction', 'reliability', 'identify_speed', 'tracking', 'commissioned',
                 'long_bags', 'sweep'):
        assert res[part]
    assert res['sweep']['rows']
    assert all(r['identical'] for r in res['sweep']['rows'])  # every executor, the same figures
    assert all(abs(r['command_error_mm']) < 1e-6 for r in res['stop_prediction'])
    assert res['reliability']['clock_jump']['stopped']
    assert all(math.isfinite(c['engine_us']) for c in res['tick_cost'])
    assert all(r['replay_mb'] > 0 and r['report_mb'] > 0 for r in res['long_bags'])
    assert all(r['smoother']['received'] > 0 and r['relay']['received'] > 0
               for r in res['latency'])
    text = (tmp_path / 'results.md').read_text()
    assert '## 1. Swing removed per second of delay' in text
    assert '## 4. Offline speed' in text
    assert '## 5. Reliability' in text
