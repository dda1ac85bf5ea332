"""vib-smoother sweep: the same figures on every executor, error rows, and bad input."""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from test.inprocess import cli as in_process
from vib_smoother_ros.bags.scenarios import Scenario, _constant_length, _profile, write_scenario

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'config' / 'bridge_crane.yaml'
COLUMNS = ['bag', 'shaper', 'cable_length_m', 'move', 'residual_swing_rad', 'peak_swing_rad',
           'delay_s', 'settle_s', 'distance_m', 'cut_short', 'error']


def cli(*args):
    return subprocess.run([sys.executable, '-m', 'vib_smoother_ros.cli.main', *map(str, args)],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope='module')
def corpus(tmp_path_factory):
    """Two short bags (one move, two moves) and a damaged copy of the first."""
    root = tmp_path_factory.mktemp('corpus')
    write_scenario(Scenario('one', 'bridge_crane', 'one move', _profile(
        6.0, (0.5, 2.0, 0, 0.5)), _constant_length(6.0, 5.0)), root)
    write_scenario(Scenario('two', 'bridge_crane', 'two moves', _profile(
        9.0, (0.5, 1.5, 0, 0.5), (5.0, 6.0, 0, -0.3)), _constant_length(9.0, 5.0)), root)
    shutil.copytree(root / 'one', root / 'zz_damaged')
    mcap = root / 'zz_damaged' / 'one.mcap'
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    return root


def sweep(corpus, out, *extra, run=cli):
    """The sweep of the tests, as a process (``run=in_process``: in this one)."""
    return run('sweep', corpus, '--params', CONFIG, '--plant', 'bridge_crane',
               '--grid', 'shaper=zv,two-piece', '--grid', 'cable_length_m=5.0', '--output', out,
               *extra)


def test_same_figures_on_every_executor_and_a_damaged_bag_is_an_error_row(corpus, tmp_path):
    """Inline, two processes and a Dask LocalCluster write the same results.csv byte for byte;
    rows per bag x combination x move in grid order; the damaged bag is one error row per
    combination and the run still succeeds; results.json holds the same rows."""
    outs = {}
    for label, extra in (('one', ['--workers', '1', '--plot']), ('pool', ['--workers', '2']),
                         ('dask', ['--workers', '2', '--dask', 'local'])):
        proc = sweep(corpus, tmp_path / label, *extra)
        assert proc.returncode == 0, proc.stderr
        outs[label] = (tmp_path / label / 'results.csv').read_bytes()
    assert outs['one'] == outs['pool'] == outs['dask']
    with (tmp_path / 'one' / 'results.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == COLUMNS
    assert [(Path(r['bag']).name, r['shaper'], r['move']) for r in rows] == [
        ('one', 'zv', '1'), ('one', 'two-piece', '1'),
        ('two', 'zv', '1'), ('two', 'zv', '2'), ('two', 'two-piece', '1'), ('two', 'two-piece', '2'),
        ('zz_damaged', 'zv', ''), ('zz_damaged', 'two-piece', '')]
    good, bad = rows[:6], rows[6:]
    assert all(not r['error'] and float(r['peak_swing_rad']) > 0 for r in good)
    assert [r['cut_short'] for r in good] == ['false'] * 4 + ['true', 'false']  # (the two-piece's
    # 9 s kernel had not brought the drive to rest when the second move began)
    assert all('zz_damaged' in r['error'] and r['residual_swing_rad'] == r['cut_short'] == ''
               for r in bad)
    zv, two_piece = (float(r['residual_swing_rad']) for r in rows[:2])
    assert two_piece < 0.1 * zv  # the grid really changed the smoother (the one-move bag)
    data = json.loads((tmp_path / 'one' / 'results.json').read_text())
    assert data['complete'] is True
    assert data['grid'] == {'shaper': ['zv', 'two-piece'], 'cable_length_m': [5.0]}
    assert len(data['rows']) == len(rows)
    assert (tmp_path / 'one' / 'pareto.png').read_bytes()[:4] == b'\x89PNG'


@pytest.mark.parametrize(('grid', 'word'), [
    ('shapr=zv', 'shapr'), ('shaper=zv,bogus', 'bogus'), ('shaper', 'NAME=V1,V2'),
    ('vtol=-1', 'vtol'), ('shaper=zv,[1', '--grid'), ('shaper={a', '--grid'),
    ('axes=[linear.x]', 'single value'), ('shaper=1', '--grid shaper=1'),
    ('shaper=zv,,zvd', 'an empty value'), ('shaper=zv,two-piece,zv', 'zv is named twice'),
    ('use_stamped=true,True', 'true is named twice'),
    ('shapper=zv,two-piece', '--grid shapper=zv: shapper: unknown parameter')])
def test_a_bad_grid_is_one_line_and_writes_nothing(corpus, tmp_path, grid, word):
    """Unknown names and bad values fail before any run: one line, exit 2, no output."""
    proc = in_process('sweep', corpus / 'one', '--params', CONFIG, '--grid', grid, '--output',
               tmp_path / 'out')
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
    assert word in proc.stderr
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('twice', [('one', 'one'), ('.', 'one'), ('one', 'one/one.mcap')],
                         ids=['named-twice', 'and-its-folder', 'and-its-mcap'])
def test_a_bag_named_twice_is_refused(corpus, tmp_path, twice):
    """Review finding: a bag named twice, once by the folder of bags it is in, or once by its
    own MCAP file, ran twice and wrote its rows twice.  One line, exit 2, nothing written."""
    proc = in_process('sweep', *(corpus / n for n in twice), '--params', CONFIG, '--grid',
                      'shaper=zv', '--output', tmp_path / 'out')
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1
    assert 'the bag is named twice' in proc.stderr
    assert not (tmp_path / 'out').exists()


def test_an_existing_output_needs_overwrite(corpus, tmp_path):
    """A sweep's output is replaced with --overwrite (review finding: it asked for
    --overwrite, then refused it, since the folder was no bag); a folder of other things never
    is.  In this process: only the handling of the output is under test."""
    (tmp_path / 'out').mkdir()
    proc = sweep(corpus / 'one', tmp_path / 'out', run=in_process)
    assert proc.returncode == 2
    assert '--overwrite' in proc.stderr
    proc = sweep(corpus / 'one', tmp_path / 'out', '--overwrite', run=in_process)
    assert proc.returncode == 2
    assert 'not replacing it' in proc.stderr
    (tmp_path / 'out').rmdir()
    assert sweep(corpus / 'one', tmp_path / 'out', '--workers', '1', run=in_process).returncode == 0
    first = (tmp_path / 'out' / 'results.csv').read_bytes()
    proc = sweep(corpus / 'one', tmp_path / 'out', '--workers', '1', '--overwrite', run=in_process)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / 'out' / 'results.csv').read_bytes() == first


def test_a_bag_with_an_input_of_the_wrong_type_is_an_error_row(corpus, tmp_path):
    """Review finding: a /cable_length that is not a Float64 aborted the whole sweep with a
    traceback (the good runs lost)."""
    from vib_smoother_ros import codec
    from vib_smoother_ros.bags.io import iter_messages, open_writer

    bad = tmp_path / 'bool_length'
    with open_writer(bad) as w:
        for m in iter_messages(corpus / 'one'):
            kind, data = ((codec.BOOL, codec.boolean(True)) if m.topic == '/cable_length'
                          else (m.msgtype, m.data))
            w.write(m.topic, kind, m.stamp_ns, data)
    proc = cli('sweep', corpus / 'one', bad, '--params', CONFIG, '--plant', 'bridge_crane',
               '--grid', 'shaper=zv', '--workers', '1', '--output', tmp_path / 'out')
    assert proc.returncode == 0, proc.stderr
    with (tmp_path / 'out' / 'results.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    assert [bool(r['error']) for r in rows] == [False, True]
    assert '/cable_length' in rows[1]['error']


@pytest.mark.parametrize('address', ['foo', 'http://x:y:z'])
def test_a_malformed_dask_address_is_one_line(corpus, tmp_path, address):
    pytest.importorskip('dask.distributed')
    proc = sweep(corpus / 'one', tmp_path / 'out', '--dask', address)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert '--dask' in proc.stderr
    assert not (tmp_path / 'out').exists()


def test_a_sweep_whose_every_run_fails_writes_them_and_exits_2(corpus, tmp_path):
    """Review finding: without --plant every row was an error ('no run to report', naming a
    scratch folder), and the command exited 0."""
    proc = cli('sweep', corpus / 'one', '--params', CONFIG, '--grid', 'shaper=zv', '--workers',
               '1', '--output', tmp_path / 'out')
    assert proc.returncode == 2
    assert 'every run failed' in proc.stderr
    assert '--plant' in proc.stderr
    with (tmp_path / 'out' / 'results.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1
    assert rows[0]['error'].startswith(f'{corpus / "one"} (replayed): no run to report')


@pytest.mark.serial  # two workers saturate both cores for seconds: live node tests would lag
@pytest.mark.parametrize(('sig', 'status', 'word'), [('SIGINT', 130, 'interrupted'),
                                                    ('SIGTERM', 143, 'terminated')])
def test_ctrl_c_to_the_process_group_ends_a_pool_sweep_at_once(corpus, tmp_path, sig, status,
                                                               word):
    """A terminal's Ctrl-C reaches the sweep and its workers alike (review findings: workers
    still importing printed tracebacks; told to ignore it, they kept the sweep waiting for the
    runs under way).  Exit 130 soon after, one line, the finished runs written.  A SIGTERM to
    the group (a service manager's stop) the same, exit 143: it killed the sweep with nothing
    written."""
    import os
    import signal
    import time

    values = ','.join(f'{0.01 + 0.01 * k:.2f}' for k in range(30))
    proc = subprocess.Popen(
        [sys.executable, '-m', 'vib_smoother_ros.cli.main', 'sweep', str(corpus / 'one'),
         str(corpus / 'two'), '--params', str(CONFIG), '--plant', 'bridge_crane', '--grid',
         f'vtol={values}', '--workers', '2', '--output', str(tmp_path / 'out'), '--quiet'],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    time.sleep(8.0)
    os.killpg(proc.pid, getattr(signal, sig))
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    assert 'Traceback' not in err
    assert err.strip().splitlines()[-1].endswith(f'{word}; the finished runs were written')
    assert time.monotonic() - t0 < 10.0  # not the remaining runs (tens of seconds of them)
    data = json.loads((tmp_path / 'out' / 'results.json').read_text())
    assert data['complete'] is False
    assert data['finished'] < data['runs'] == 60


def test_a_worker_that_died_is_one_line_and_the_finished_runs_are_written(corpus, tmp_path,
                                                                         monkeypatch):
    """The command line's side of a killed worker: exit 2, one line that says so, and the runs
    finished before it written (``complete`` false), as after a Ctrl-C."""
    from vib_smoother_ros.bags import sweep

    def dies_after_one(todo, _workers, done):
        done(todo[0], sweep.run_job(todo[0]))
        raise sweep.WorkerDiedError('a worker ended unexpectedly (exit code -9)')

    monkeypatch.setattr(sweep, 'run_local', dies_after_one)
    proc = in_process('sweep', corpus / 'one', corpus / 'two', '--params', CONFIG, '--plant',
                      'bridge_crane', '--grid', 'shaper=zv', '--workers', '2', '--output',
                      tmp_path / 'out', '--quiet')
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1
    assert 'exit code -9); the finished runs were written' in proc.stderr
    data = json.loads((tmp_path / 'out' / 'results.json').read_text())
    assert (data['finished'], data['runs'], data['complete']) == (1, 2, False)


def test_a_folder_gives_its_bags_and_mcap_files_and_names_what_it_skips(corpus, tmp_path):
    """Review finding: a single ``.mcap`` (which replay reads) was refused as a sweep argument
    and skipped without a word inside a folder, as was any folder that is no bag.  Both are
    bags now, and what is skipped is named."""
    from vib_smoother_ros.bags.sweep import bags_under

    folder = tmp_path / 'fleet'
    shutil.copytree(corpus / 'one', folder / 'a_bag')
    shutil.copyfile(corpus / 'two' / 'two.mcap', folder / 'b_file.mcap')
    (folder / 'notes').mkdir()
    (folder / '.hidden').mkdir()
    skipped = []
    assert bags_under([folder], skipped) == [folder / 'a_bag', folder / 'b_file.mcap']
    assert skipped == [folder / 'notes']
    assert bags_under([folder / 'b_file.mcap']) == [folder / 'b_file.mcap']
    proc = in_process('sweep', folder, '--params', CONFIG, '--plant', 'bridge_crane', '--grid',
                      'shaper=zv', '--workers', '1', '--output', tmp_path / 'out')
    assert proc.returncode == 0, proc.stderr
    assert f'{folder / "notes"}: not a bag, skipped' in proc.stderr
    rows = json.loads((tmp_path / 'out' / 'results.json').read_text())['rows']
    assert {Path(r['bag']).name for r in rows} == {'a_bag', 'b_file.mcap'}
    assert all(r['error'] == '' for r in rows)



_KILLED_WORKERS = '''
import multiprocessing, sys
from vib_smoother_ros.bags.sweep import Job, WorkerDiedError, run_local
config = (sys.argv[1],)
todo = [Job(0, sys.argv[2], (('shaper', 'zv'),), config, 'bridge_crane'),
        Job(1, sys.argv[3], (('shaper', 'zv'),), config, 'bridge_crane')]
got = []
def done(job, rows):
    got.append(job.index)
    for worker in multiprocessing.active_children():  # as an out-of-memory killer would
        worker.kill()
if __name__ == '__main__':
    try:
        run_local(todo, 2, done)
    except WorkerDiedError as err:
        print(got, err)
'''


def test_a_killed_worker_ends_the_sweep_with_one_line_not_a_hang(tmp_path):
    """multiprocessing's Pool never returns when a worker is killed during a run (it starts
    another, and waits for the lost result without end).  The sweep's own workers: a killed
    one ends the sweep at once, and the command says so in one line (the finished runs are
    written)."""
    script = tmp_path / 'sweep_killed.py'
    script.write_text(_KILLED_WORKERS)
    proc = subprocess.run([sys.executable, str(script), str(CONFIG), str(ROOT / 'bags' / 'inching'),
                           str(ROOT / 'bags' / 'random_teleop')], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith('[0] a worker ended unexpectedly (exit code -9')


def test_max_gap_reaches_each_replay(corpus, tmp_path):
    """Review finding: README lists --max-gap among the shared options, and sweep had none: a
    corpus with a long pause could be replayed but not swept.  A 30 s pause in a bag passes
    under the default (600 s) and is an error row under --max-gap 10."""
    from vib_smoother_ros.bags.io import iter_messages, open_writer

    paused = tmp_path / 'paused'
    start = min(m.stamp_ns for m in iter_messages(corpus / 'one'))
    with open_writer(paused) as w:
        for m in iter_messages(corpus / 'one'):
            late = m.stamp_ns - start > 4_000_000_000  # after the move
            w.write(m.topic, m.msgtype, m.stamp_ns + (30_000_000_000 if late else 0), m.data)
    args = ('sweep', paused, '--params', CONFIG, '--plant', 'bridge_crane', '--grid',
            'shaper=zv', '--workers', '1', '--quiet')
    for extra, error in (((), ''), (('--max-gap', '10'), 'give --max-gap to allow it')):
        out = tmp_path / f'out{len(extra)}'
        assert in_process(*args, *extra, '--output', out).returncode == (2 if error else 0)
        with (out / 'results.csv').open() as fh:
            rows = list(csv.DictReader(fh))
        assert rows[0]['error'].endswith(error)
        assert bool(rows[0]['error']) == bool(error)


def test_a_move_cut_short_by_the_next_shows_no_delay_and_leaves_the_medians(tmp_path):
    """Review finding: inching (pulses 3 s apart under a 9 s kernel) reported each move's delay
    as the gap to the next pulse (2.49 s) and its residual from a 0.01 s window, and the sweep's
    plot put every shaper at that one delay.  A move the next one begins before the drive came
    to rest is ``cut_short``: no delay, settle or residual, left out of the medians, and named
    under the report's table."""
    from vib_smoother_ros.bags.replay import replay
    from vib_smoother_ros.bags.report import format_report, report
    from vib_smoother_ros.bags.sweep import summary

    write_scenario(Scenario('inch', 'bridge_crane', 'two pulses', _profile(
        12.0, (0.5, 1.0, 0, 0.3), (3.0, 3.5, 0, 0.3)), _constant_length(12.0, 5.0)), tmp_path)
    proc = sweep(tmp_path / 'inch', tmp_path / 'out', '--workers', '1')
    assert proc.returncode == 0, proc.stderr
    with (tmp_path / 'out' / 'results.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r['shaper'], r['move'], r['cut_short']) for r in rows] == [
        ('zv', '1', 'true'), ('zv', '2', 'false'), ('two-piece', '1', 'true'),
        ('two-piece', '2', 'false')]
    assert all(r['delay_s'] == r['settle_s'] == r['residual_swing_rad'] == '' for r in rows[::2])
    delays = [float(r['delay_s']) for r in rows[1::2]]
    assert delays[1] > delays[0] + 2.0  # the two-piece's longer kernel shows
    medians = summary(json.loads((tmp_path / 'out' / 'results.json').read_text())['rows'],
                      ['shaper', 'cable_length_m'])
    assert [d for _, d, _ in medians] == delays
    replay(tmp_path / 'inch', CONFIG, tmp_path / 'r', plant_model='bridge_crane')
    assert '(move 1 cut short: the drive still moving when the next began' in format_report(
        report(tmp_path / 'r'))
