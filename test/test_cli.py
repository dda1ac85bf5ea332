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


def write_log(path, rows, header='t,linear.x,linear.z,cable_length'):
    path.write_text(header + '\n' + '\n'.join(','.join(str(v) for v in r) for r in rows) + '\n')


def test_filter_matches_the_engine_and_passes_the_hoist_through(tmp_path):
    """filter smooths linear.x (two-piece at the logged length), passes linear.z, settles exactly."""
    import numpy as np
    from scipy.signal import lfilter

    from vib_smoother_ros.shaping.designs import two_piece
    from vib_smoother_ros.shaping.discretize import fir_taps
    from vib_smoother_ros.shaping.tuning import pendulum_hz

    rows = [(k * 0.05, 0.5 if 10 <= k < 60 else 0.0, 0.1 if k < 20 else 0.0, 3.0)
            for k in range(80)]
    src, dst = tmp_path / 'in.csv', tmp_path / 'out.csv'
    write_log(src, rows)
    run('filter', 'two-piece', '--cable-length', '3', '--rate', '100', '--input', str(src),
        '--output', str(dst))
    out = np.genfromtxt(dst, delimiter=',', names=True)
    assert out.dtype.names == ('t', 'linearx', 'linearz')
    assert_t = np.diff(out['t'])
    assert np.allclose(assert_t, 0.01)
    u = np.where((out['t'] >= 0.5) & (out['t'] < 3.0 - 1e-9), 0.5, 0.0)
    taps = fir_taps(two_piece(frequency_hz=pendulum_hz(length_m=3.0)), 100.0)
    assert np.allclose(out['linearx'], lfilter(taps, 1.0, u), atol=1e-9)
    assert out['linearx'][-1] == 0.0
    assert np.allclose(out['linearz'][:100], 0.1)
    assert not (tmp_path / 'out.csv.partial').exists()


def test_filter_retunes_from_the_cable_length_column(tmp_path):
    """A changing cable_length column retunes: output differs from a fixed-length run."""
    import numpy as np

    rows = [(k * 0.1, 0.4 if k < 100 else 0.0, 0.0, 3.0 + 0.05 * k) for k in range(200)]
    src = tmp_path / 'in.csv'
    write_log(src, rows)
    a, b = tmp_path / 'a.csv', tmp_path / 'b.csv'
    run('filter', 'two-piece', '--cable-length', '3', '--input', str(src), '--output', str(a))
    write_log(src, [(*r[:3], 3.0) for r in rows])
    run('filter', 'two-piece', '--cable-length', '3', '--input', str(src), '--output', str(b))
    ya = np.genfromtxt(a, delimiter=',', names=True)['linearx']
    yb = np.genfromtxt(b, delimiter=',', names=True)['linearx']
    assert ya.size > yb.size  # the longer rope takes longer to settle
    assert ya[-1] == 0.0


@pytest.mark.parametrize(('content', 'word'), [
    ('x,y\n1,2\n', '"t"'), ('t,linear.q\n0,1\n', 'columns'), ('t,linear.x\n0,abc\n', 'number'),
    ('t,linear.x\n1,0\n0,1\n', 'decrease'), ('t,linear.x\n', 'no data')])
def test_filter_bad_logs_are_one_line_errors(tmp_path, content, word):
    """Malformed logs: one line naming the file and the problem, exit 2, no output left."""
    src = tmp_path / 'in.csv'
    src.write_text(content)
    proc = run('filter', 'zv', '--frequency', '1', '--input', str(src), '--output',
               str(tmp_path / 'o.csv'), check=False)
    assert proc.returncode == 2
    assert word in proc.stderr
    assert str(src) in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / 'o.csv').exists()


def test_simulate_writes_state_and_plot(tmp_path):
    """simulate: state CSV with time, positions, swing angles and cable length, and a PNG."""
    import numpy as np

    src = tmp_path / 'cmd.csv'
    write_log(src, [(k * 0.05, 0.5 if k < 100 else 0.0, 0.0, 6.0) for k in range(300)])
    out, png = tmp_path / 'state.csv', tmp_path / 'p.png'
    params = tmp_path / 'p.yaml'
    params.write_text('cable_length_m: 6.0\nplanar: true\n')
    text = run('simulate', 'bridge_crane', '--params', str(params), '--set', 'damping_per_s=0.0',
               '--input', str(src), '--output', str(out), '--plot', str(png)).stdout
    assert 'peak swing' in text
    data = np.genfromtxt(out, delimiter=',', names=True)
    for col in ('t', 'trolley', 'swing_x', 'swing_x_rate', 'cable_length'):
        assert col in data.dtype.names
    assert np.allclose(data['cable_length'], 6.0)
    assert abs(data['trolley'][-1] - 2.5) < 1e-3  # 5 s at 0.5 m/s
    assert png.read_bytes()[:4] == b'\x89PNG'


@pytest.mark.parametrize(('extra', 'word'), [
    (('gantry',), 'valid: bridge_crane'), (('bridge_crane', '--set', 'cable=3'), 'valid:'),
    (('bridge_crane', '--set', 'cable_length_m=-3'), 'positive'),
    (('bridge_crane', '--set', 'planar=maybe'), 'true or false')])
def test_simulate_bad_names_list_the_valid_ones(tmp_path, extra, word):
    """Unknown plant or parameter names: one line listing the valid ones, exit 2."""
    src = tmp_path / 'cmd.csv'
    write_log(src, [(0.0, 0.0, 0.0, 5.0), (0.1, 0.0, 0.0, 5.0)])
    proc = run('simulate', *extra, '--input', str(src), '--output', str(tmp_path / 'o.csv'),
               check=False)
    assert proc.returncode == 2
    assert word in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize('plant', ['bridge_crane', 'double_pendulum', 'distributed_payload',
                                   'tower_crane', 'quadrotor_slung_load', 'flexible_link'])
def test_simulate_runs_every_plant(tmp_path, plant):
    """Every plant of the registry runs from the command line and moves."""
    import numpy as np

    src = tmp_path / 'cmd.csv'
    src.write_text('t,linear.x,angular.z\n' + '\n'.join(
        f'{k * 0.05:.2f},{0.3 if k < 40 else 0.0},{0.1 if k < 40 else 0.0}'
        for k in range(120)) + '\n')
    out = tmp_path / 'state.csv'
    run('simulate', plant, '--input', str(src), '--output', str(out))
    data = np.genfromtxt(out, delimiter=',', names=True)
    assert np.all(np.isfinite(data['swing']))
    assert data['swing'].max() > 0.0
