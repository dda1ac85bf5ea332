"""make demo under load: the live demo keeps its result with two competing busy processes."""

import re
import subprocess
import sys

import pytest

from vib_smoother_ros.bags.scenarios import Scenario, _constant_length, _profile, write_scenario

BUSY = 'while True: pass'


@pytest.mark.ros
@pytest.mark.serial
def test_demo_under_two_busy_processes_removes_99_percent(ros_env, tmp_path):
    """Two busy processes compete for the 2 cores; the demo (live nodes, real DDS) still
    removes >= 99 % of the swing and reports its timing (and any loss)."""
    # 5 m cable (4.5 s period): the shaped move rests near 12.5 s, two periods before the end
    s = Scenario('short', 'bridge_crane', 'step', _profile(22.0, (1.0, 8.0, 0, 1.0)),
                 _constant_length(22.0, 5.0))
    bag = write_scenario(s, tmp_path / 'bags')
    busy = [subprocess.Popen([sys.executable, '-c', BUSY]) for _ in range(2)]
    try:
        p = subprocess.run([sys.executable, '-m', 'vib_smoother_ros.nodes.demo', '--bag',
                            str(bag), '--out', str(tmp_path / 'out')], env=ros_env,
                           capture_output=True, text=True, timeout=240)
    finally:
        for b in busy:
            b.kill()
            b.wait()
    assert p.returncode == 0, p.stdout + p.stderr
    assert 'lossless' in p.stdout or 'DEGRADED' in p.stdout  # losses are reported, not hidden
    assert 'demo: timing:' in p.stdout
    reductions = [float(x) for x in re.findall(r'residual swing reduced by ([\d.]+) %', p.stdout)]
    assert reductions
    assert min(reductions) >= 99.0, p.stdout
