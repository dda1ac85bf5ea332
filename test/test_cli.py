"""The ``vib-smoother`` command line as engineers and external checks use it: in this process
(``run``, test/inprocess.py: what the console script runs, without an interpreter's start-up
per call), and as a real process where the process itself is the point (``run_process``: the
console script's exit code and stderr, a run that must end, Ctrl-C)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import lfilter

from test.inprocess import cli
from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import iter_messages, open_writer
from vib_smoother_ros.shaping.designs import two_piece
from vib_smoother_ros.shaping.discretize import fir_taps
from vib_smoother_ros.shaping.kernels import discrete_residual_vibration
from vib_smoother_ros.shaping.tuning import pendulum_hz

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / 'config').glob('*.yaml'))


def run(*args, check=True):
    """One command line in this process; with ``check`` it must exit 0."""
    proc = cli(*args)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def run_process(*args, check=True, timeout=300):
    """One command line as a real process of the console script."""
    proc = subprocess.run([str(Path(sys.executable).parent / 'vib-smoother'), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def one_line_error(proc, *words):
    """Exit 2, one line on stderr naming every word, no traceback."""
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert 'Traceback' not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    for w in words:
        assert str(w) in proc.stderr, (w, proc.stderr)


def write_log(path, rows, header='t,linear.x,linear.z,cable_length'):
    path.write_text(header + '\n' + '\n'.join(','.join(str(v) for v in r) for r in rows) + '\n')


def read_csv(path):
    return np.genfromtxt(path, delimiter=',', names=True)


def test_output_piped_into_head_ends_quietly():
    """Review finding: a reader that stops early (``| head``) made a long --json output end
    with ``error: [Errno 32] Broken pipe``, exit 2: BrokenPipeError is an OSError, a user
    error, and was caught as one.  It ends quietly, exit 0, as Unix tools do."""
    proc = subprocess.Popen([str(Path(sys.executable).parent / 'vib-smoother'), 'design',
                             'two-piece', '--frequency', '0.02', '--rate', '1000', '--json'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout.read(100)
    proc.stdout.close()
    assert proc.wait(timeout=60) == 0
    assert proc.stderr.read() == b''


def test_sensitivity_says_how_to_get_a_band_above_the_design_points_v():
    """Review finding: the default three-hump EI (5.02 % at its design point, equiripple) could
    not be analysed at the default level 5 %, and the error did not say what to do."""
    one_line_error(run('sensitivity', 'three-hump-ei', '--frequency', '1', check=False),
                   'above the level 0.05', '--level')
    assert run('sensitivity', 'three-hump-ei', '--frequency', '1', '--level', '0.06').returncode == 0


def test_version():
    """--version prints the package version and exits 0."""
    assert run_process('--version').stdout.startswith('vib-smoother ')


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


def test_design_none_reports_the_design_point_it_was_given():
    """Walkthrough finding: ``design none`` reported 1 Hz whatever it was asked for."""
    out = json.loads(run('design', 'none', '--frequency', '0.5', '--json').stdout)
    assert (out['frequency_hz'], out['taps']) == (0.5, [1.0])
    assert 'no shaping' in run('design', 'none', '--frequency', '0.5').stdout


def test_sensitivity_band_and_plot(tmp_path):
    """sensitivity reports the band (hi null when open) and writes a PNG."""
    png = tmp_path / 's.png'
    out = json.loads(run('sensitivity', 'two-piece', '--frequency', '1', '--json',
                         '--plot', png).stdout)
    assert out['band'][0] == pytest.approx(0.8079, abs=1e-4)
    assert out['band'][1] is None
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:4] == b'\x89PNG'


@pytest.mark.parametrize(('args', 'word'), [
    (('design', 'zv', '--cable-length', '-3'), 'cable-length'),
    (('design', 'zv', '--frequency', '1', '--damping', '1.0'), 'damping'),
    (('design', 'nope', '--frequency', '1'), 'nope'),
    (('design', 'ei', '--frequency', '1', '--vtol', '1.2'), 'vtol'),
    (('design', 'three-piece', '--frequency', '1', '--damping', '0.5'), 'no solution above'),
    (('sensitivity', 'zv', '--frequency', '1', '--level', '2'), 'level'),
    (('design', 'zv', '--cable-length', '5', '--rigging-offset', '-10'), '--rigging-offset'),
    (('design', 'two-piece', '--frequency', '1e-9'), 'outside [0.01, 100.0]'),
    (('design', 'zv', '--frequency', 'abc'), 'invalid float value'),  # argparse's own, one line
    (('design', 'zv'), 'is required'),
    (('sensitivity', 'zv', '--frequency', '1', '--plot', 's.txt'), 'suffix'),
    (('move', '--distance', 'nan', '--shaper', 'zv', '--frequency', '0.5', '--max-velocity', '1',
      '--max-acceleration', '0.5', '--output', 'm.csv'), 'finite'),
    (('move', '--distance', '0', '--shaper', 'zv', '--frequency', '0.5', '--max-velocity', '1',
      '--max-acceleration', '0.5', '--output', 'm.csv'), 'a move of 0 sends nothing'),
    (('move', '--distance', '1e12', '--shaper', 'zv', '--frequency', '0.5', '--max-velocity',
      '1', '--max-acceleration', '0.5', '--output', 'm.csv'), 'longer than the longest move'),
    (('move', '--distance', '1e307', '--shaper', 'zv', '--frequency', '0.5', '--max-velocity',
      '1', '--max-acceleration', '0.5', '--output', 'm.csv'), 'longer than the longest move'),
    (('move', '--distance=-1e308', '--shaper', 'zv', '--frequency', '0.5', '--max-velocity',
      '1', '--max-acceleration', '0.5', '--output', 'm.csv'), 'longer than the longest move'),
    # named as given, not as the hidden staging folder (/proc/.x.csv.partial-29484)
    (('move', '--distance', '1', '--shaper', 'zv', '--frequency', '0.5', '--max-velocity', '1',
      '--max-acceleration', '0.5', '--output', '/proc/x.csv'), '/proc/x.csv: cannot write in'),
    (('replay', str(ROOT / 'bags' / 'full_speed'), '--params',
      str(ROOT / 'config' / 'bridge_crane.yaml'), '--output', '/proc/a/out'),
     '/proc/a/out: cannot write in /proc/a'),
    (('identify', 'missing', '--output', 'x.png', '--plot', 'x.png'), 'the same file'),
])
def test_bad_input_is_one_line_and_exit_2(args, word):
    """Bad input: exit code 2 and a one-line message naming the problem, never a traceback."""
    one_line_error(run(*args, check=False), word)


@pytest.mark.parametrize('value', ['.inf', '-.inf', '.nan', '2.0'])
def test_an_integer_parameter_given_a_float_is_one_line(tmp_path, value):
    """Review finding: ``derivatives: .inf`` in a params file ended ``replay`` in an
    OverflowError traceback (int(inf)); every float for an integer parameter is one line."""
    params = tmp_path / 'p.yaml'
    text = (ROOT / 'config' / 'bridge_crane.yaml').read_text()
    params.write_text(text.replace('    derivatives: 1\n', f'    derivatives: {value}\n'))
    assert params.read_text() != text
    one_line_error(run('replay', ROOT / 'bags' / 'full_speed', '--params', params, '--output',
                       tmp_path / 'out', check=False), 'derivatives must be an integer')


def test_a_bad_view_port_is_refused_before_ros_is_imported():
    """Review finding: the port was checked after foxglove and rclpy were imported, so a machine
    without them answered a typo with a traceback.  One line, exit 2, and no rclpy loaded."""
    code = ('import sys; from vib_smoother_ros.cli.main import main; '
            'code = main(["view", "--port", "70000"]); '
            'sys.exit(10 if "rclpy" in sys.modules or "foxglove" in sys.modules else code)')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    one_line_error(proc, '--port must be 0..65535')


@pytest.mark.parametrize(('args', 'word'), [
    (('play', ROOT / 'bags' / 'full_speed', '--remap', '/cmd_vel:=bad//name'), 'not a topic'),
    (('view', '--topics', 'bad topic', '--port', '0'), 'not a topic name'),
], ids=['play', 'view'])
def test_bad_ros_input_is_one_line_and_exit_2(args, word):
    """The commands that speak ROS, as real processes (a check that failed would play or serve
    on the default domain, here within a timeout): one line, exit 2."""
    one_line_error(run_process(*args, check=False, timeout=60), word)


@pytest.mark.parametrize('args', [
    ('design', 'zv', '--frequency', 'abc'), ('design', 'nope', '--frequency', '1'),
    ('play', ROOT / 'bags' / 'full_speed', '--remap', '/cmd_vel:=bad//name')],
    ids=['usage', 'design', 'play'])
def test_the_console_script_fails_as_its_command_does_in_process(args):
    """The console script, a real process, exits 2 with the very line ``run`` sees in this
    process: what the in-process tests check is what users get."""
    proc = run_process(*args, check=False)
    one_line_error(proc)
    assert (proc.returncode, proc.stderr) == (run(*args, check=False).returncode,
                                              run(*args, check=False).stderr)


def interrupted_replay(command_body):
    """Run ``main`` in a fresh interpreter on a 'replay' whose work is ``command_body`` (the
    body of ``def interrupted(args):``, with ``sys`` imported)."""
    body = '\n'.join('    ' + line for line in command_body.strip().splitlines())
    script = ('import argparse, sys\n'
              'from vib_smoother_ros.cli import main as m\n'
              f'def interrupted(args):\n{body}\n'
              'class Parser:\n'
              '    def parse_args(self, argv):\n'
              "        return argparse.Namespace(func=interrupted, command='replay')\n"
              'm.build_parser = Parser\n'
              'sys.exit(m.main([]))\n')
    assert_interrupted(script, 'vib-smoother replay: interrupted; no partial output was left\n')


def assert_interrupted(script, line):
    """``script`` in a fresh interpreter exits 130 with ``line``, the whole of its stderr."""
    proc = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                          timeout=60, check=False)
    assert (proc.returncode, proc.stderr) == (130, line)


def test_ctrl_c_is_one_line_even_when_a_destructor_fails_at_exit():
    """Ctrl-C can leave a library's objects half-built (numba loading its kernels); their
    destructors failing at exit must not print tracebacks after the one line."""
    interrupted_replay("""
class HalfBuilt:
    def __del__(self):
        raise RuntimeError('a destructor left half-built by the interrupt')
sys.modules['__main__'].kept = HalfBuilt()  # lives until the interpreter's teardown
raise KeyboardInterrupt
""")


def test_filter_matches_lfilter_and_passes_the_hoist_through(tmp_path):
    """filter smooths linear.x (two-piece at the logged length), passes linear.z, settles
    exactly; with fast limits the output is the FIR filter of the held command (lfilter)."""
    rows = [(k * 0.05, 0.5 if 10 <= k < 60 else 0.0, 0.1 if k < 20 else 0.0, 3.0)
            for k in range(80)]
    src, dst = tmp_path / 'in.csv', tmp_path / 'out.csv'
    write_log(src, rows)
    run('filter', 'two-piece', '--cable-length', '3', '--rate', '100', '--max-acceleration',
        '1000', '--input', src, '--output', dst)
    out = read_csv(dst)
    assert out.dtype.names == ('t', 'linearx', 'linearz')
    assert np.allclose(np.diff(out['t']), 0.01)
    u = np.where((out['t'] >= 0.5) & (out['t'] < 3.0 - 1e-9), 0.5, 0.0)
    taps = fir_taps(two_piece(frequency_hz=pendulum_hz(length_m=3.0)), 100.0)
    assert np.allclose(out['linearx'], lfilter(taps, 1.0, u), atol=1e-9)
    assert out['linearx'][-1] == 0.0
    assert np.allclose(out['linearz'][:100], 0.1)
    assert not list(tmp_path.glob('.out.csv*'))


def test_filter_keeps_the_nodes_acceleration_limit(tmp_path):
    """By default filter limits acceleration as the node does (0.5 m/s^2): a ZV output never
    steps, here by at most 0.5 m/s^2 x 10 ms a tick."""
    src, dst = tmp_path / 'in.csv', tmp_path / 'out.csv'
    write_log(src, [(k * 0.05, 0.5 if 10 <= k < 60 else 0.0) for k in range(80)],
              header='t,linear.x')
    run('filter', 'zv', '--frequency', '0.5', '--input', src, '--output', dst)
    y = read_csv(dst)['linearx']
    assert np.abs(np.diff(y)).max() <= 1.1 * 0.5 * 0.01 + 1e-12


def test_filter_retunes_from_the_cable_length_column(tmp_path):
    """A changing cable_length column retunes: the output during the move differs from the
    constant-length run's and equals the engine fed the same lengths (it fails if the length
    column is not used)."""
    from vib_smoother_ros.engine.config import SmootherConfig
    from vib_smoother_ros.engine.driver import Driver

    rows = [(k * 0.1, 0.4 if k < 100 else 0.0, 0.0, 3.0 + 0.05 * k) for k in range(200)]
    src, varying, fixed = tmp_path / 'in.csv', tmp_path / 'a.csv', tmp_path / 'b.csv'
    write_log(src, rows)
    run('filter', 'two-piece', '--cable-length', '3', '--input', src, '--output', varying)
    write_log(src, [(*r[:3], 3.0) for r in rows])
    run('filter', 'two-piece', '--cable-length', '3', '--input', src, '--output', fixed)
    ya, yb = read_csv(varying)['linearx'], read_csv(fixed)['linearx']
    n = 1500  # samples 0..15 s: the move and its stop, before any tail
    assert np.abs(ya[:n] - yb[:n]).max() > 0.01
    cfg = SmootherConfig().replace(axes=('linear.x',), synchronize_axes=False,
                                   cable_length_m=3.0)
    d = Driver(cfg)
    ref = []
    for k in range(n):
        t = k * 10_000_000
        if k % 10 == 0 and k // 10 < len(rows):
            d.length(t, rows[k // 10][3])
            d.command(t, [rows[k // 10][1], 0, 0, 0, 0, 0])
        ref.append(d.tick(t).command[0])
    np.testing.assert_allclose(ya[:n], ref, atol=1e-12)


def _bag_of_rows(path, rows):
    """The same commands as a bag: /cmd_vel and /cable_length at the rows' times."""
    t0 = 1_700_000_000_000_000_000
    with open_writer(path) as w:
        for t, vx, length in rows:
            stamp = t0 + round(t * 1e9)
            w.write('/cable_length', codec.FLOAT64, stamp, codec.float64(length))
            w.write('/cmd_vel', codec.TWIST, stamp, codec.twist([vx, 0, 0, 0, 0, 0]))
    return t0


def test_simulate_samples_the_swing_between_sparse_rows_and_takes_a_repeated_time(tmp_path):
    """Review findings: a log of the changes only (t = 0, 1, 10, 40 s) gave the state at those
    four rows, an eighth of the peak swing of the same command at 100 Hz; and a time given twice
    ended in a traceback (a state list shorter than the rows).  The state is sampled at least
    every 10 ms between rows, and of rows with one time the last holds."""
    sparse, dense, twice = tmp_path / 's.csv', tmp_path / 'd.csv', tmp_path / 't.csv'
    header = 't,linear.x'
    write_log(sparse, [(0, 0.0), (1, 1.0), (10, 0.0), (40, 0.0)], header)
    write_log(dense, [(k / 100, 1.0 if 100 <= k < 1000 else 0.0) for k in range(4001)], header)
    write_log(twice, [(0, 0.0), (1, 0.0), (1, 1.0), (10, 0.0), (40, 0.0)], header)
    peaks = []
    for src in (sparse, dense, twice):
        out = tmp_path / f'{src.stem}_state.csv'
        run('simulate', 'bridge_crane', '--input', src, '--output', out)
        data = read_csv(out)
        assert np.all(np.diff(data['t']) <= 0.01 + 1e-12)
        peaks.append(data['swing'].max())
    assert peaks[0] == pytest.approx(peaks[1], rel=1e-6)  # was 0.0177 against 0.142
    assert peaks[2] == peaks[0]


@pytest.mark.parametrize('config', CONFIGS, ids=lambda p: p.stem)
def test_filter_params_gives_the_replays_samples(tmp_path, config):
    """filter --params and replay --params (no plant) over the same commands: the same output
    samples at the same tick times relative to the first command, values within 1e-9."""
    rows = [(k * 0.05, 0.6 if 20 <= k < 140 else 0.0, 4.0 + 0.01 * k) for k in range(300)]
    src, dst, bag, out = (tmp_path / 'in.csv', tmp_path / 'out.csv', tmp_path / 'bag',
                          tmp_path / 'rep')
    src.write_text('t,linear.x,cable_length\n' + '\n'.join(f'{t!r},{v!r},{ell!r}'
                                                           for t, v, ell in rows) + '\n')
    t0 = _bag_of_rows(bag, rows)
    run('filter', '--params', config, '--input', src, '--output', dst)
    run('replay', bag, '--params', config, '--output', out)
    filt = read_csv(dst)
    rep = [(m.stamp_ns, codec.read_twist(m.data)[0]) for m in iter_messages(out)
           if m.topic == '/cmd_vel_smoothed']
    n = min(len(rep), filt.size)
    assert n > 500
    np.testing.assert_allclose(filt['t'][:n], [(s - t0) / 1e9 for s, _ in rep[:n]], atol=1e-9)
    np.testing.assert_allclose(filt['linearx'][:n], [v for _, v in rep[:n]], atol=1e-9)


def test_sensitivity_refuses_an_unknown_compare_name_without_a_plot():
    """Walkthrough finding: --compare zz was refused only with --plot; it is refused always."""
    proc = cli('sensitivity', 'zv', '--frequency', '1', '--compare', 'zz')
    assert proc.returncode == 2
    assert "--compare: unknown shaper 'zz'" in proc.stderr


def test_filter_options_override_only_what_they_name(tmp_path):
    """filter --params FILE with a shaper or a cable length keeps the file's damping, vtol,
    derivatives and rigging offset: options not given take nothing from their defaults (they
    used to reset the file's damping to 0, vtol to 0.05 and the offset to 0)."""
    import argparse

    from vib_smoother_ros.cli.filter_cmd import config_from_args, register

    params = tmp_path / 'p.yaml'
    params.write_text('smoother:\n  ros__parameters:\n    shaper: ei\n    damping_ratio: 0.1\n'
                      '    vtol: 0.1\n    rigging_offset_m: 2.0\n    derivatives: 2\n')
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    common = ['--params', str(params), '--input', 'in.csv', '--output', 'out.csv']
    for extra, changed in ((['zv'], {'shaper': 'zv'}),
                           (['--cable-length', '5'], {'cable_length_m': 5.0}),
                           (['zv', '--damping', '0.2'], {'shaper': 'zv', 'damping_ratio': 0.2})):
        cfg = config_from_args(parser.parse_args(['filter', *extra, *common]), ('linear.x',))
        expected = {'shaper': 'ei', 'damping_ratio': 0.1, 'vtol': 0.1, 'rigging_offset_m': 2.0,
                    'derivatives': 2, 'cable_length_m': 5.0} | changed
        assert {k: getattr(cfg, k) for k in expected} == expected, extra


@pytest.mark.parametrize(('args', 'words'), [
    (['--frequency', '1', '--damping', '0.97'], ['--damping', '0.95']),
    (['--frequency', '1', '--vtol', '0'], ['--vtol', '0.001']),
    (['--frequency', '1', '--derivatives', '9'], ['--derivatives']),
    (['--cable-length', '5', '--rigging-offset', '-1'], ['--rigging-offset']),
    (['--frequency', '1', '--rate', '2000'], ['--rate', '1000']),
    (['--frequency', '90', '--rate', '100'], ['--rate', 'samples per period']),
])
def test_design_refuses_what_the_node_refuses(args, words):
    """design takes its options in the ranges of the smoother parameters they stand for, and
    a rate that fits the design as the node requires: one line, exit 2 (a 90 Hz shaper at
    100 Hz used to print two taps, and damping 0.97 a design the node refuses)."""
    proc = cli('design', 'zv', *args)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
    assert all(w in proc.stderr for w in words), proc.stderr


@pytest.mark.parametrize(('content', 'words'), [
    ('x,y\n1,2\n', ['"t"', ':1']),
    ('t,linear.q\n0,1\n', ['columns']),
    ('t,linear.x\n0,abc\n', ['not a number', ':2']),
    ('t,linear.x\n0,1_0\n', ['not a number', ':2']),  # float() read 10
    ('t,linear.x\n1,0\n0,1\n', ['goes back', ':3']),
    ('t,linear.x\n', ['no data']),
    ('t,linear.x\ninf,0\n', ['not finite', ':2']),
    ('t,linear.x\nnan,0\n', ['not finite', ':2']),
    ('t,linear.x\n0,nan\n', ['not finite', ':2']),
    ('t,linear.x\n,0\n', ['empty', ':2']),
    ('t,linear.x\n0,\n', ['empty', ':2']),
    ('t,linear.x\n0,1,2\n', ['3 cells', ':2']),
    ('t,linear.x\n0,' + '1' * 140000 + '\n', ['field larger']),
    ('t,linear.x\n0,0.5\n1e9,0\n', ['gap', '--max-gap']),
])
def test_filter_bad_logs_are_one_line_errors(tmp_path, content, words):
    """Malformed logs: one line naming the file, the line and the problem, exit 2, no output and
    no staging file left behind, and never a run without end."""
    src = tmp_path / 'in.csv'
    src.write_text(content)
    out = tmp_path / 'o.csv'
    proc = run_process('filter', 'zv', '--frequency', '1', '--input', src, '--output', out,
                       check=False, timeout=60)
    one_line_error(proc, src, *words)
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ['in.csv']


@pytest.mark.parametrize('gap', ['inf', '1e301'])
def test_a_max_gap_beyond_a_day_is_refused(tmp_path, gap):
    """Review finding: ``--max-gap inf`` (or 1e301) let a row stamped 1e300 s through, and the
    run's end overflowed the tick count: a traceback.  One line and exit 2, nothing written."""
    src, out = tmp_path / 'in.csv', tmp_path / 'o.csv'
    src.write_text('t,linear.x\n0,1\n1e300,1\n')
    one_line_error(run('filter', 'zv', '--frequency', '0.5', '--input', src, '--output', out,
                       '--max-gap', gap, check=False), '--max-gap must be above 0 and at most')
    assert not out.exists()


def test_a_log_with_a_byte_order_mark_is_read(tmp_path):
    """Review finding: a CSV saved by a spreadsheet with a UTF-8 byte-order mark was refused
    ('no "t" column (header: \ufefft,linear.x)'); it is read like any other."""
    src, out = tmp_path / 'in.csv', tmp_path / 'o.csv'
    write_log(src, [(k * 0.01, 0.5 if k < 50 else 0.0) for k in range(100)], 't,linear.x')
    src.write_bytes(b'\xef\xbb\xbf' + src.read_bytes())
    run('filter', 'zv', '--frequency', '1', '--input', src, '--output', out)
    assert read_csv(out).dtype.names == ('t', 'linearx')
    assert read_csv(out)['linearx'].max() > 0.1  # the rows were read, not only the header


def test_outputs_are_never_replaced_without_overwrite(tmp_path):
    """An existing output is refused (exit 2, one line) unless --overwrite; an output that is
    its input is always refused; the refused file is left as it was."""
    src, dst = tmp_path / 'in.csv', tmp_path / 'out.csv'
    write_log(src, [(k * 0.05, 0.5 if k < 20 else 0.0) for k in range(40)], 't,linear.x')
    dst.write_text('precious\n')
    one_line_error(run('filter', 'zv', '--frequency', '1', '--input', src, '--output', dst,
                       check=False), dst, '--overwrite')
    assert dst.read_text() == 'precious\n'
    one_line_error(run('filter', 'zv', '--frequency', '1', '--input', src, '--output', src,
                       '--overwrite', check=False), 'is an input')
    assert src.read_text().startswith('t,linear.x')
    run('filter', 'zv', '--frequency', '1', '--input', src, '--output', dst, '--overwrite')
    assert dst.read_text().startswith('t,linear.x')


def test_no_output_replaces_or_lands_inside_an_input(tmp_path):
    """Inputs are more than the main one: the params file, a compared log, a bag's own files;
    each is refused as an output even with --overwrite, and left as it was.  A plot is an
    output like any other, and a bad compared log leaves nothing written."""
    src, params = tmp_path / 'in.csv', tmp_path / 'bc.yaml'
    write_log(src, [(k * 0.05, 0.5 if k < 20 else 0.0) for k in range(40)], 't,linear.x')
    params.write_text((ROOT / 'config' / 'bridge_crane.yaml').read_text())
    kept = params.read_text()
    one_line_error(run('filter', '--params', params, '--input', src, '--output', params,
                       '--overwrite', check=False), 'is an input')
    one_line_error(run('simulate', 'bridge_crane', '--params', params, '--input', src,
                       '--output', params, '--overwrite', check=False), 'is an input')
    other = tmp_path / 'other.csv'
    other.write_text(src.read_text())
    one_line_error(run('simulate', 'bridge_crane', '--input', src, '--compare', other,
                       '--plot', tmp_path / 'p.png', '--output', other, '--overwrite',
                       check=False), 'is an input')
    assert params.read_text() == kept
    assert other.read_text() == src.read_text()
    bag = tmp_path / 'bag'
    bag.mkdir()
    for f in (ROOT / 'bags' / 'full_speed').iterdir():
        (bag / f.name).write_bytes(f.read_bytes())
    inside = bag / 'full_speed.mcap'
    one_line_error(run('report', bag, '--plot', bag / 'plot.png', check=False), 'inside the input')
    one_line_error(run('report', bag, '--plot', inside.with_suffix('.png'), '--overwrite',
                       check=False), 'inside the input')
    assert sorted(p.name for p in bag.iterdir()) == ['full_speed.mcap', 'metadata.yaml']
    bad = tmp_path / 'bad.csv'
    bad.write_text('t,linear.x\n0,abc\n')
    out = tmp_path / 'state.csv'
    one_line_error(run('simulate', 'bridge_crane', '--input', src, '--compare', bad, '--plot',
                       tmp_path / 'q.png', '--output', out, check=False), 'bad.csv')
    assert not out.exists()
    assert not (tmp_path / 'q.png').exists()
    png = tmp_path / 'keep.png'
    png.write_bytes(b'precious')
    one_line_error(run('sensitivity', 'zv', '--frequency', '1', '--plot', png, check=False),
                   '--overwrite')
    assert png.read_bytes() == b'precious'
    run('sensitivity', 'zv', '--frequency', '1', '--plot', png, '--overwrite')
    assert png.read_bytes()[:4] == b'\x89PNG'


def test_replay_refuses_to_delete_or_replace_a_folder(tmp_path):
    """replay --output DIR never deletes what DIR holds: refused without --overwrite, and with
    it only a bag is ever replaced."""
    folder = tmp_path / 'results'
    folder.mkdir()
    (folder / 'notes.txt').write_text('keep me')
    args = ('replay', ROOT / 'bags' / 'inching', '--params', ROOT / 'config' / 'bridge_crane.yaml',
            '--output', folder)
    one_line_error(run(*args, check=False), folder, '--overwrite')
    one_line_error(run(*args, '--overwrite', check=False), 'not a bag')
    assert (folder / 'notes.txt').read_text() == 'keep me'
    one_line_error(run('replay', ROOT / 'bags' / 'inching', '--params',
                       ROOT / 'config' / 'bridge_crane.yaml', '--output',
                       ROOT / 'bags' / 'inching', '--overwrite', check=False), 'is an input')


def test_ctrl_c_that_a_library_turns_into_another_error_is_still_an_interrupt():
    """Review finding (3 runs in 40 of replay --plant under Ctrl-C): numba's loader turned the
    interrupt into a SystemError, which printed a traceback and exited 1."""
    interrupted_replay("""
try:
    raise KeyboardInterrupt
except KeyboardInterrupt:
    raise SystemError('CPUDispatcher(...) returned a result with an exception set')
""")


def test_ctrl_c_while_the_console_script_starts_is_one_line():
    """Review finding: a Ctrl-C in the first second (the imports) printed a traceback."""
    code = ('import builtins, sys\n'
            'real = builtins.__import__\n'
            'def slow(name, *a, **k):\n'
            '    if name == "vib_smoother_ros.cli.main":\n'
            '        raise KeyboardInterrupt\n'
            '    return real(name, *a, **k)\n'
            'builtins.__import__ = slow\n'
            'from vib_smoother_ros.cli import run\n'
            'sys.exit(run())\n')
    assert_interrupted(code, 'vib-smoother: interrupted\n')


@pytest.mark.parametrize(('entry', 'module', 'script'), [
    ('smoother', 'smoother_node', 'smoother_node'), ('plant', 'plant_node', 'plant_node')])
def test_ctrl_c_while_a_node_starts_is_one_line(entry, module, script):
    """Review finding: a Ctrl-C in a node's first second (its imports) printed a traceback.  The
    console script is the guarded entry (checked in the installed metadata)."""
    from importlib.metadata import entry_points

    scripts = {e.name: e.value for e in entry_points(group='console_scripts')}
    assert scripts[script] == f'vib_smoother_ros.nodes:{entry}'
    code = ('import importlib, sys\n'
            'real = importlib.import_module\n'
            'def slow(name, *a, **k):\n'
            f'    if name == "vib_smoother_ros.nodes.{module}":\n'
            '        raise KeyboardInterrupt\n'
            '    return real(name, *a, **k)\n'
            'importlib.import_module = slow\n'
            f'from vib_smoother_ros.nodes import {entry}\n'
            f'sys.exit({entry}())\n')
    assert_interrupted(code, f'{script}: interrupted\n')


def test_sweep_workers_ignore_the_terminals_ctrl_c():
    """Processes a sweep starts ignore SIGINT from the start (a Ctrl-C reaches the whole
    process group; workers still importing printed tracebacks): the sweep handles it."""
    import multiprocessing
    import signal
    from concurrent.futures import ProcessPoolExecutor

    from vib_smoother_ros.bags.sweep import _workers_deaf_to_ctrl_c

    ctx = multiprocessing.get_context('spawn')
    with ProcessPoolExecutor(1, mp_context=ctx) as pool:
        with _workers_deaf_to_ctrl_c():
            fut = pool.submit(signal.getsignal, signal.SIGINT)
        assert fut.result(timeout=60) == signal.SIG_IGN
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with ProcessPoolExecutor(1, mp_context=ctx) as pool:  # the control: a plain worker
        assert pool.submit(signal.getsignal, signal.SIGINT).result(
            timeout=60) is not signal.SIG_IGN


def test_a_plot_that_cannot_be_written_leaves_no_other_output(tmp_path):
    """Review finding: simulate (and identify) wrote their main output, then failed on the
    plot, exit 2 with the CSV left behind; a .pgf without LaTeX tracebacked."""
    src = tmp_path / 'cmd.csv'
    write_log(src, [(k * 0.05, 0.5 if k < 20 else 0.0) for k in range(60)], header='t,linear.x')
    out = tmp_path / 'state.csv'
    blocked = tmp_path / 'file'
    blocked.write_text('a file, not a folder')
    proc = run('simulate', 'bridge_crane', '--input', src, '--output', out, '--plot',
               blocked / 'p.png', check=False)
    one_line_error(proc)
    assert not out.exists()
    if not __import__('shutil').which('xelatex'):
        one_line_error(run('sensitivity', 'zv', '--frequency', '1', '--plot',
                           tmp_path / 's.pgf', check=False), 'xelatex')


def test_json_output_is_strict_json_with_null_for_non_finite_numbers():
    """Review finding: report --json of a NaN swing wrote NaN, which strict readers refuse."""
    from vib_smoother_ros.cli.common import json_text

    text = json_text({'residual': math.nan, 'moves': [{'peak': math.inf, 'n': 3}], 'ok': 1.5})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f'not JSON: {c}')) == {
        'residual': None, 'moves': [{'peak': None, 'n': 3}], 'ok': 1.5}


def test_play_record_takes_the_bag_folder_not_a_file_name(tmp_path):
    """Review finding: --record X.mcap recorded into X.mcap/, then refused its own single-file
    copy X.mcap (the folder itself).  Refused before anything is played."""
    one_line_error(run_process('play', ROOT / 'bags' / 'full_speed', '--record',
                               tmp_path / 'rec.mcap', check=False, timeout=60), 'without .mcap')
    assert not (tmp_path / 'rec.mcap').exists()


def test_replay_output_takes_the_bag_folder_not_a_file_name(tmp_path):
    """Walkthrough finding: replay --output q.mcap wrote a folder q.mcap holding q.mcap.mcap
    (play refused the same name): refused the same way, before any work."""
    proc = cli('replay', ROOT / 'bags' / 'full_speed', '--params',
               ROOT / 'config' / 'bridge_crane.yaml', '--output', tmp_path / 'q.mcap')
    assert proc.returncode == 2
    assert 'without .mcap' in proc.stderr
    assert not (tmp_path / 'q.mcap').exists()


def test_simulate_writes_state_and_plot(tmp_path):
    """simulate: state CSV with time, joint positions and rates, the swing, and a PNG."""
    src = tmp_path / 'cmd.csv'
    write_log(src, [(k * 0.05, 0.5 if k < 100 else 0.0, 0.0, 6.0) for k in range(300)])
    out, png = tmp_path / 'state.csv', tmp_path / 'p.png'
    proc = run('simulate', 'bridge_crane', '--set', 'cable_length_m=6.0', '--set', 'planar=true',
               '--input', src, '--output', out, '--plot', png)
    assert 'peak swing' in proc.stdout
    assert 'cable_length column' in proc.stderr  # said, not silently ignored
    data = read_csv(out)
    for col in ('t', 'trolley', 'swing_x', 'swing_x_rate', 'cable', 'swing'):
        assert col in data.dtype.names
    assert np.allclose(data['cable'], 6.0)
    assert abs(data['trolley'][-1] - 2.5) < 1e-3  # 5 s at 0.5 m/s
    assert png.read_bytes()[:4] == b'\x89PNG'


@pytest.mark.parametrize('config', CONFIGS, ids=lambda p: p.stem)
def test_every_shipped_config_loads_into_simulate(tmp_path, config):
    """simulate --params takes the project's own params files (their plant section)."""
    import yaml

    model = yaml.safe_load(config.read_text())['plant']['ros__parameters']['model']
    src = tmp_path / 'cmd.csv'
    write_log(src, [(k * 0.05, 0.3 if k < 20 else 0.0) for k in range(60)], 't,linear.x')
    run('simulate', model, '--params', config, '--input', src, '--output', tmp_path / 's.csv')


@pytest.mark.parametrize(('extra', 'word'), [
    (('gantry',), 'valid: bridge_crane'), (('bridge_crane', '--set', 'cable=3'), 'valid:'),
    (('bridge_crane', '--set', 'cable_length_m=-3'), 'outside'),
    (('bridge_crane', '--set', 'planar=maybe'), 'true or false'),
    (('bridge_crane', '--set', 'cable_length_m='), 'NAME=VALUE'),  # ("got None" before)
    (('tower_crane', '--set', 'planar=true'), 'slewing jib'),
    (('pendulum_sloshing', '--set', 'hinge_offset_m=10', '--set', 'cable_length_m=0.1'),
     'may not exceed cable_length_m')])
def test_simulate_bad_names_list_the_valid_ones(tmp_path, extra, word):
    """Unknown plant or parameter names: one line listing the valid ones, exit 2; so are values
    the model has no meaning for (review: a planar slewing crane, a slosh hinge above the
    suspension point, which hung unstable)."""
    src = tmp_path / 'cmd.csv'
    write_log(src, [(0.0, 0.0, 0.0, 5.0), (0.1, 0.0, 0.0, 5.0)])
    one_line_error(run('simulate', *extra, '--input', src, '--output', tmp_path / 'o.csv',
                       check=False), word)


def test_simulate_refuses_a_diverging_model_a_wild_gap_and_takes_list_values(tmp_path):
    """Review findings: a softening tank driven past its barrier wrote NaN rows and exited 0; a
    log stamped in nanoseconds simulated for decades (killed after 60 s of CPU); ``--set`` took
    no list (``eta``).  Now: one line and exit 2 with nothing written, the --max-gap rule of
    filter and replay, and list values read as ROS reads ``-p``."""
    src, out = tmp_path / 'cmd.csv', tmp_path / 'o.csv'
    write_log(src, [(k * 0.01, 3.0 if k < 300 else 0.0) for k in range(500)], 't,linear.x')
    one_line_error(run('simulate', 'sloshing_tank', '--set', 'slosh_model=duffing', '--input',
                       src, '--output', out, check=False), 'diverged', "model's validity")
    assert not out.exists()
    ns = tmp_path / 'ns.csv'
    write_log(ns, [(k * 10_000_000, 0.5) for k in range(50)], 't,linear.x')
    one_line_error(run('simulate', 'bridge_crane', '--input', ns, '--output', out,
                       check=False), 'gap', '--max-gap')
    one_line_error(run('simulate', 'bridge_crane', '--input', src, '--output', out,
                       '--max-gap', '0', check=False), '--max-gap must be above 0')
    eta = '[1, 1, 0, 0, 0, 0, 1, 1]'
    assert run('modes', 'flexible_link', '--set', f'eta={eta}').returncode == 0
    one_line_error(run('modes', 'flexible_link', '--set', 'eta=[1, 1]', check=False), 'eta')


def test_move_integrates_to_the_distance_within_the_limits_and_time(tmp_path):
    """move: the command integrates to D within 1 mm, stays within the limits, and lasts no
    longer than the time-optimal profile plus the kernel."""
    out = tmp_path / 'mv.csv'
    info = json.loads(run('move', '--distance', '7.5', '--shaper', 'two-piece',
                          '--cable-length', '6', '--max-velocity', '0.8',
                          '--max-acceleration', '0.4', '--output', out, '--json').stdout)
    y = read_csv(out)['linearx']
    assert abs(y.sum() / 100.0 - 7.5) < 1e-3
    assert abs(info['distance_m'] - 7.5) < 1e-3
    assert np.abs(y).max() <= 0.8 + 1e-12
    assert np.abs(np.diff(y)).max() <= 0.4 * 0.01 * (1 + 1e-9)
    assert info['duration_s'] <= info['trapezoid_s'] + info['kernel_s'] + 1e-9
    assert info['trapezoid_s'] == pytest.approx(7.5 / 0.8 + 0.8 / 0.4, abs=0.02)


def test_modes_json_matches_the_double_pendulum_formula():
    """modes --json: the double pendulum's two modes (2.8931, 8.7550 rad/s, book-style example)."""
    out = json.loads(run('modes', 'double_pendulum', '--set', 'cable_length_m=1',
                         '--set', 'rigging_length_m=0.3', '--set', 'hook_mass_kg=10',
                         '--set', 'payload_mass_kg=10', '--json').stdout)
    w = [2 * math.pi * m['frequency_hz'] for m in out['modes']]
    assert w == pytest.approx([2.8931, 8.7550], abs=5e-4)


@pytest.mark.parametrize(('plant', 'sets', 'expected'), [
    ('bridge_crane', ['cable_length_m=4', 'planar=true'], [math.sqrt(9.81 / 4)]),
    ('sloshing_tank', ['tank_length_m=1', 'liquid_depth_m=0.5'], [5.3166, 9.6147]),
    ('dual_crane', ['cable_length_m=4'], [math.sqrt(9.81 / 4), math.sqrt(3 * 9.81 / 4)]),
])
def test_modes_json_matches_the_closed_forms(plant, sets, expected):
    """modes --json within 0.5 %: the pendulum, the tank's first two (L = 1 m, h = 0.5 m) and
    the 3-D dual crane's sway sqrt(g/l) and twist sqrt(3g/l), sorted by frequency."""
    args = [a for s in sets for a in ('--set', s)]
    out = json.loads(run('modes', plant, *args, '--json').stdout)
    w = [2 * math.pi * m['frequency_hz'] for m in out['modes']]
    assert w == sorted(w)
    assert w[:len(expected)] == pytest.approx(expected, rel=0.005)


def _option_help(command, option):
    from vib_smoother_ros.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == 'command')
    return next(a.help for a in sub.choices[command]._actions if option in a.option_strings)


@pytest.mark.parametrize(('command', 'option', 'bounds', 'outside'), [
    ('design', '--frequency', '0.01 to 100', '100.5'),
    ('design', '--cable-length', '0.05 to 500', '0.04'),
    ('sensitivity', '--level', 'above 0 and below 1', '1'),
    ('sensitivity', '--max-ratio', 'above 1, at most 50', '51'),
    ('move', '--max-velocity', 'above 0, at most 100', '0'),
    ('move', '--max-acceleration', '1e-06 to 1000', '1001'),
    ('filter', '--max-velocity', '0 to 100', '101'),
    ('filter', '--max-acceleration', '1e-06 to 1000', '0'),
    ('filter', '--max-gap', 'above 0, at most 86400', '0'),
    ('sweep', '--workers', 'at least 1', '0'),
    ('play', '--rate', 'above 0', '0'),
    ('view', '--port', '0 to 65535', '70000'),
])
def test_help_gives_the_range_an_option_is_refused_outside(tmp_path, command, option, bounds,
                                                           outside):
    """Review finding: README says --help lists the ranges, and these options had none.  Each
    help names its bounds, and a value just outside them is refused in one line."""
    assert bounds in _option_help(command, option)
    src = tmp_path / 'in.csv'
    write_log(src, [(k * 0.05, 0.5 if k < 20 else 0.0) for k in range(60)], header='t,linear.x')
    point = ('--cable-length', '5') if option == '--cable-length' else ('--frequency', '1')
    base = {'design': ('design', 'zv', *point),
            'sensitivity': ('sensitivity', 'zv', '--frequency', '1'),
            'move': ('move', '--distance', '1', '--shaper', 'zv', '--frequency', '1',
                     '--max-velocity', '1', '--max-acceleration', '1', '--output',
                     tmp_path / 'm.csv'),
            'filter': ('filter', 'zv', '--frequency', '1', '--input', src, '--output',
                       tmp_path / 'f.csv')}.get(command)
    if base is None:  # the commands that run ROS or many replays: only the refusal, no control
        args = (command, *{'sweep': (ROOT / 'bags' / 'inching', '--params',
                                     ROOT / 'config' / 'bridge_crane.yaml', '--grid',
                                     'shaper=zv', '--output', tmp_path / 'sw'),
                           'play': (ROOT / 'bags' / 'inching',), 'view': ()}[command],
                option, outside)
        one_line_error(run(*args, check=False))
        return
    args = list(base)
    if option in args:
        args[args.index(option) + 1] = outside
    else:
        args += [option, outside]
    assert run(*base).returncode == 0  # the control: inside the bounds
    proc = run(*args, check=False)
    assert proc.returncode == 2, proc.stdout
    assert proc.stderr.count('\n') == 1


@pytest.mark.parametrize('command', ['simulate', 'sensitivity'])
def test_compare_without_a_plot_is_refused(tmp_path, command):
    """Review finding: --compare only draws in the plot, and without --plot it did nothing,
    without a word.  Now one line, exit 2, and nothing written."""
    src = tmp_path / 'cmd.csv'
    write_log(src, [(k * 0.05, 0.5 if k < 20 else 0.0) for k in range(60)], header='t,linear.x')
    args = {'simulate': ('simulate', 'bridge_crane', '--input', src, '--output',
                         tmp_path / 'state.csv', '--compare', src),
            'sensitivity': ('sensitivity', 'zv', '--frequency', '1', '--compare', 'zvd')}[command]
    one_line_error(run(*args, check=False), '--compare', '--plot')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['cmd.csv']
    assert run(*args, '--plot', tmp_path / 'p.png').returncode == 0  # with it: drawn


def test_a_split_recording_is_not_a_bag_named_twice(tmp_path):
    """Review finding: the files of a split rosbag2 recording, named one by one, were refused as
    one bag named twice; the folder and one of its files still are."""
    from vib_smoother_ros.cli.common import CliError, distinct_bags

    bag = tmp_path / 'rec'
    bag.mkdir()
    for name in ('metadata.yaml', 'rec_0.mcap', 'rec_1.mcap'):
        (bag / name).write_text(name)
    distinct_bags([bag / 'rec_0.mcap', bag / 'rec_1.mcap'])
    with pytest.raises(CliError, match=r'rec_1\.mcap: the bag is named twice \(as .*rec\)'):
        distinct_bags([bag, bag / 'rec_1.mcap'])
