"""The ``vib-smoother`` command line as engineers and external checks use it (a real process)."""

import json
import math
import subprocess
import sys

import pytest

from vib_smoother_ros.shaping.kernels import discrete_residual_vibration


def run(*args, check=True):
    proc = subprocess.run([sys.executable, '-m', 'vib_smoother_ros.cli.main', *args],
                          capture_output=True, text=True, timeout=120)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def test_design_json_contract():
    """--json prints shaper, frequency_hz, damping, duration_s, rate_hz, taps and impulses."""
    out = json.loads(run('design', 'zvd', '--frequency', '0.5', '--rate', '50', '--json').stdout)
    for key in ('shaper', 'frequency_hz', 'damping', 'duration_s', 'rate_hz', 'taps', 'impulses'):
        assert key in out
    assert out['shaper'] == 'zvd'
    assert math.isclose(math.fsum(out['taps']), 1.0, abs_tol=1e-15)
    assert [a for _, a in out['impulses']] == pytest.approx([0.25, 0.5, 0.25])
    assert [t for t, _ in out['impulses']] == pytest.approx([0.0, 1.0, 2.0])
    v = discrete_residual_vibration(out['taps'], rate_hz=50.0, frequency_hz=0.5)
    assert float(v) < 1e-12


def test_design_from_cable_length():
    """--cable-length L designs at sqrt(g/L)/(2 pi); a smoother has no impulses key."""
    out = json.loads(run('design', 'two-piece', '--cable-length', '9.81', '--json').stdout)
    assert out['frequency_hz'] == pytest.approx(1 / (2 * math.pi))
    assert 'impulses' not in out
    assert out['duration_s'] == pytest.approx(4 * math.pi)


def test_design_table_is_readable():
    """Without --json a table with the duration and the impulses is printed."""
    text = run('design', 'ei', '--frequency', '1').stdout
    assert 'duration' in text
    assert 'impulses' in text


def test_sensitivity_band_and_plot(tmp_path):
    """sensitivity reports the band (hi null when open) and writes a PNG."""
    png = tmp_path / 's.png'
    out = json.loads(run('sensitivity', 'two-piece', '--frequency', '1', '--json',
                         '--plot', str(png)).stdout)
    assert out['band'][0] == pytest.approx(0.8079, abs=1e-4)
    assert out['band'][1] is None
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:4] == b'\x89PNG'


@pytest.mark.parametrize('args', [
    ('design', 'zv', '--cable-length', '-3'),
    ('design', 'zv', '--frequency', '1', '--damping', '1.0'),
    ('design', 'nope', '--frequency', '1'),
    ('design', 'ei', '--frequency', '1', '--vtol', '1.2'),
    ('sensitivity', 'zv', '--frequency', '1', '--level', '2'),
])
def test_bad_input_is_one_line_and_exit_2(args):
    """Bad input: exit code 2 and a one-line message, never a traceback."""
    proc = run(*args, check=False)
    assert proc.returncode == 2
    assert 'Traceback' not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
