"""Bags offline: fixtures, deterministic replay on every fixture, reports, bad input."""

import json
import struct
import subprocess
import sys
import zlib
from io import BytesIO
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from test.inprocess import cli
from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import BagError, iter_messages, open_writer
from vib_smoother_ros.bags.replay import replay
from vib_smoother_ros.bags.report import report
from vib_smoother_ros.bags.scenarios import LENGTH_HZ, scenarios, write_scenario
from vib_smoother_ros.plants.base import swing_of
from vib_smoother_ros.plants.registry import PLANTS

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = sorted(p for p in (ROOT / 'bags').iterdir() if p.is_dir())
PLANT_OF = {p.stem: yaml.safe_load(p.read_text())['plant']['ros__parameters']['model']
            for p in (ROOT / 'config').glob('*.yaml')}  # shipped config -> its plant


def read_messages(path, topics=None):
    return list(iter_messages(path, topics))


def config_of(bag):
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
    return meta['rosbag2_bagfile_information']['custom_data']['vib_smoother.config']


def test_fixtures_are_the_generators_output(tmp_path):
    """bags/ holds exactly what the committed, seeded generator writes (byte for byte)."""
    assert {p.name for p in FIXTURES} == {s.name for s in scenarios()}
    for s in scenarios():
        fresh = write_scenario(s, tmp_path)
        for f in (ROOT / 'bags' / s.name).glob('*.mcap'):
            assert (fresh / f.name).read_bytes() == f.read_bytes()
    assert sum(f.stat().st_size for p in FIXTURES for f in p.iterdir()) < 5_000_000


def test_a_fixtures_cable_changes_no_faster_than_its_hoist_may_move():
    """A cable-length trace that outruns the config's hoist limit describes a hoist the drive
    cannot follow (hoist_travel lifted at 0.4 m/s on a 0.3 m/s hoist until 2026-12-22)."""
    axes = ('linear.x', 'linear.y', 'linear.z', 'angular.x', 'angular.y', 'angular.z')
    hoisted = 0
    for s in scenarios():
        smoother = yaml.safe_load((ROOT / 'config' / f'{s.config}.yaml').read_text())
        params = smoother['smoother']['ros__parameters']
        if s.lengths is None or np.ptp(s.lengths) == 0.0:
            continue
        hoisted += 1
        hoist = axes.index(params['hoist_axis'])
        rate = np.abs(np.diff(s.lengths)).max() * LENGTH_HZ
        assert rate <= params['max_velocity'][hoist] + 1e-9, s.name
        assert np.abs(s.commands[:, hoist]).max() <= params['max_velocity'][hoist], s.name
    assert hoisted


@pytest.mark.parametrize('bag', FIXTURES, ids=lambda p: p.name)
def test_replay_every_fixture_deterministically(bag, tmp_path):
    """replay with the bag's config and plant: expected topics, byte-identical twice, readable
    by mcap-ros2-support as well, and a report with metrics for every move."""
    cfg = ROOT / 'config' / f'{config_of(bag)}.yaml'
    out1, out2 = tmp_path / 'a', tmp_path / 'b'
    proc = cli('replay', str(bag), '--params', str(cfg), '--plant', PLANT_OF[config_of(bag)],
               '--output', str(out1))
    assert proc.returncode == 0, proc.stderr
    replay(bag, cfg, out2, plant_model=PLANT_OF[config_of(bag)])
    a, b = read_messages(out1), read_messages(out2)
    assert [(m.topic, m.stamp_ns, m.data) for m in a] == [(m.topic, m.stamp_ns, m.data) for m in b]
    topics = {m.topic for m in a}
    assert {'/cmd_vel', '/cmd_vel_smoothed', '/joint_states', '/diagnostics'} <= topics
    with next(out1.glob('*.mcap')).open('rb') as fh:
        n = sum(1 for _ in make_reader(fh, decoder_factories=[DecoderFactory()])
                .iter_decoded_messages())
    assert n == len(a)
    smoothed = np.array([codec.read_twist(m.data)[0] + codec.read_twist(m.data)[5] for m in a
                         if m.topic == '/cmd_vel_smoothed'])
    assert np.all(np.isfinite(smoothed))
    rep = json.loads(cli('report', str(out1), '--json').stdout)
    moves = rep['runs']['/']['moves']
    assert len(moves) == rep['moves'] >= 1
    for m in moves:
        for key in ('peak_swing_rad', 'distance_m', 'stop_distance_m', 'peak_acceleration',
                    'peak_jerk'):
            assert np.isfinite(m[key])
        for key in ('residual_swing_rad', 'move_s', 'delay_s'):  # not shown by a move cut short
            assert (m[key] is None) if m['cut_short'] else np.isfinite(m[key])
        assert m['cut_short'] or m['peak_swing_rad'] >= m['residual_swing_rad']
    assert not moves[-1]['cut_short']  # replay runs on until the kernel has settled


def test_the_report_table_has_every_figure_with_units_in_line(tmp_path):
    """Review finding: README promises peak acceleration and jerk with units, and the table had
    no jerk and no units for coast, travel and acceleration; a '-' (not settled) shifted the rest
    of its row left.  Every heading has its unit, and every value ends under its heading's end."""
    import re

    from vib_smoother_ros.bags.report import format_report
    out = tmp_path / 'fs'
    replay(ROOT / 'bags' / 'full_speed', ROOT / 'config' / 'bridge_crane.yaml', out,
           plant_model='bridge_crane')
    rep = report(out)
    for settled in (True, False):
        if not settled:
            rep.summary['runs']['/']['moves'][0]['settle_s'] = None
        lines = format_report(rep).splitlines()
        k = next(i for i, line in enumerate(lines) if line.strip().startswith('move'))
        heads = [(m.group(), m.end()) for m in re.finditer(r'\S+(?: \S+)*', lines[k])]
        assert [h for h, _ in heads] == [
            'move', 'start[s]', 'residual[rad]', 'peak[rad]', 'settle[s]', 'delay[s]', 'coast[d]',
            'travel[d]', 'peak acc[d/s^2]', 'peak jerk[d/s^3]', 'reduction']
        ends = [m.end() for m in re.finditer(r'\S+', lines[k + 1])]
        assert ends == [end for _, end in heads][:-1] + ends[-1:], lines[k:k + 2]
        assert lines[k + 1].split()[4] == ('0.00' if settled else '-')


def test_replay_keeps_the_swing_small_and_report_plots(tmp_path, monkeypatch):
    """full_speed through the bridge crane: residual swing below 1 mrad; the plot is written."""
    out = tmp_path / 'fs'
    replay(ROOT / 'bags' / 'full_speed', ROOT / 'config' / 'bridge_crane.yaml', out,
           plant_model='bridge_crane')
    rep = report(out)
    assert rep.summary['runs']['/']['moves'][0]['residual_swing_rad'] < 1e-3
    png = tmp_path / 'r.png'
    proc = cli('report', str(out), '--plot', str(png))
    assert proc.returncode == 0, proc.stderr
    assert png.read_bytes()[:4] == b'\x89PNG'
    # walkthrough finding: the operator's envelope had no edge, so on a short bag (min = max in
    # every bin) the legend named a command the plot did not draw
    import matplotlib.figure

    from vib_smoother_ros.bags.report import plot_report
    saved = []
    monkeypatch.setattr(matplotlib.figure.Figure, 'savefig', lambda fig, *a, **k: saved.append(fig))
    plot_report(rep, tmp_path / 'x.png')
    operator = next(c for c in saved[0].axes[0].collections
                    if c.get_label().startswith('operator'))
    assert operator.get_linewidth()[0] > 0


def test_the_report_plots_labels_overlap_neither_each_other_nor_a_legend(tmp_path, monkeypatch):
    """Six inching pulses 3 s apart: each move's figures were written at its rest on the swing
    axis, ~13 s of text each, over one another and over the curve (a review, 2026-12-22); the
    command's axes were drawn alike.  Now numbers mark the moves and the figures are listed
    under the axes."""
    import matplotlib.figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from vib_smoother_ros.bags.report import plot_report
    out = tmp_path / 'inching'
    replay(ROOT / 'bags' / 'inching', ROOT / 'config' / 'bridge_crane.yaml', out,
           plant_model='bridge_crane')
    rep = report(out)
    assert len(rep.runs[0].moves) == 6
    saved = []
    monkeypatch.setattr(matplotlib.figure.Figure, 'savefig', lambda fig, *a, **k: saved.append(fig))
    plot_report(rep, tmp_path / 'x.png')
    fig = saved[0]
    renderer = FigureCanvasAgg(fig).get_renderer()
    labels = [t for a in fig.axes for t in a.texts] + list(fig.texts)
    boxes = [t.get_window_extent(renderer) for t in labels if t.get_text()]
    assert len(boxes) >= 6
    legends = [a.get_legend().get_window_extent(renderer) for a in fig.axes if a.get_legend()]
    for k, box in enumerate(boxes):
        assert not any(box.overlaps(other) for other in boxes[k + 1:] + legends), k
    curves = [a.get_window_extent(renderer) for a in fig.axes]
    assert not any(fig.texts[0].get_window_extent(renderer).overlaps(c) for c in curves)
    assert 'move 6' in fig.texts[0].get_text()


def test_report_reduction_against_an_unshaped_reference(tmp_path):
    """A bag with /raw and /shaped runs reports the reduction of residual swing per move."""
    shaped, raw = tmp_path / 's', tmp_path / 'r'
    cfg = ROOT / 'config' / 'bridge_crane.yaml'
    bypass = tmp_path / 'bypass.yaml'
    data = yaml.safe_load(cfg.read_text())
    data['smoother']['ros__parameters']['mode'] = 'bypass'
    bypass.write_text(yaml.safe_dump(data))
    replay(ROOT / 'bags' / 'full_speed', cfg, shaped, plant_model='bridge_crane')
    replay(ROOT / 'bags' / 'full_speed', bypass, raw, plant_model='bridge_crane')
    from vib_smoother_ros.bags.io import open_writer

    both = tmp_path / 'both'
    with open_writer(both) as w:
        for prefix, bag in (('/shaped', shaped), ('/raw', raw)):
            for m in read_messages(bag):
                if m.topic in ('/cmd_vel_smoothed', '/joint_states'):
                    w.write(prefix + m.topic, m.msgtype, m.stamp_ns, m.data)
                elif m.topic == '/cmd_vel' and prefix == '/raw':
                    w.write(m.topic, m.msgtype, m.stamp_ns, m.data)
    rep = report(both).summary
    assert rep['runs']['/shaped']['reduction'][0] > 0.99
    assert 'reduction' not in rep['runs']['/raw']


@pytest.mark.parametrize('damage', ['missing', 'truncated', 'corrupt', 'no_cmd_vel', 'not_a_bag',
                                    'magic_only', 'no_metadata', 'summary'])
def test_bad_bags_give_one_line_and_no_partial_output(tmp_path, damage):
    """Missing, truncated or corrupt bags and bags without the topics: one line, exit 2, and no
    output bag left behind (it is written under a temporary name and renamed at the end).  A
    review (2026-12-22): an MCAP file cut to its 8-byte magic read "TypeError: ord() expected a
    character", a folder without metadata.yaml "Expected metadata file ... does not exist",
    and a summary section zeroed over 20 bytes, against its CRC, read as if whole; now they say
    what they are."""
    bag = tmp_path / 'in'
    if damage != 'missing':
        write_scenario(scenarios()[0], tmp_path)
        (tmp_path / scenarios()[0].name).rename(bag)
        mcap = next(bag.glob('*.mcap'))
        raw = mcap.read_bytes()
        if damage == 'truncated':
            mcap.write_bytes(raw[: len(raw) // 2])
        elif damage == 'corrupt':
            mcap.write_bytes(raw[:200] + bytes(range(256)) * 40 + raw[-100:])
        elif damage == 'no_cmd_vel':
            msgs = read_messages(bag, ['/cable_length'])
            import shutil
            shutil.rmtree(bag)
            with open_writer(bag) as w:
                for m in msgs:
                    w.write(m.topic, m.msgtype, m.stamp_ns, m.data)
        elif damage == 'not_a_bag':
            import shutil
            shutil.rmtree(bag)
            bag.write_text('hello')
        elif damage == 'magic_only':
            mcap.write_bytes(raw[:8])
        elif damage == 'no_metadata':
            (bag / 'metadata.yaml').unlink()
        elif damage == 'summary':  # 20 bytes into the summary section, the footer untouched
            start = struct.unpack_from('<Q', raw, len(raw) - 37 + 9)[0]
            mcap.write_bytes(raw[:start + 30] + bytes(20) + raw[start + 50:])
    says = {'magic_only': 'not an MCAP file, or truncated (8 bytes)',
            'no_metadata': 'not a bag (a rosbag2 folder holds a metadata.yaml)',
            'summary': 'damaged bag (its summary section fails its CRC'}.get(damage, '')
    out = tmp_path / 'out'
    for args in (('replay', str(bag), '--params', str(ROOT / 'config' / 'bridge_crane.yaml'),
                  '--output', str(out)), ('report', str(bag))):
        proc = cli(*args)
        assert proc.returncode == 2, (damage, proc.stdout, proc.stderr)
        assert 'Traceback' not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
        assert str(bag) in proc.stderr
        expect = '' if damage == 'summary' and args[0] == 'report' else says  # (no run: unread)
        assert expect in proc.stderr
        assert not (expect and 'Error:' in proc.stderr), proc.stderr
        assert not out.exists()
        assert not list(tmp_path.glob('.out.partial*'))


def _bag(path, messages):
    """A bag of (topic, type, stamp, bytes)."""
    with open_writer(path) as w:
        for topic, kind, stamp, data in messages:
            w.write(topic, kind, stamp, data)
    return path


T0 = 1_700_000_000_000_000_000


def _commands(n=200, speed=0.5, topic='/cmd_vel'):
    return [(topic, codec.TWIST, T0 + k * 50_000_000,
             codec.twist([speed if 10 <= k < 100 else 0.0, 0, 0, 0, 0, 0])) for k in range(n)]


def test_the_chunk_reader_gives_what_rosbags_gives(monkeypatch, tmp_path):
    """The fast path (bags/io.py reads the chunks itself) yields every fixture's messages, and
    those of a recording logged out of order, exactly as rosbags' general reader does: topics,
    types, log times, bytes and order."""
    from vib_smoother_ros.bags import io
    unordered = tmp_path / 'unordered'
    with open_writer(unordered) as w:
        for k, stamp in enumerate((3, 1, 2, 2, 0)):
            w.write('/cable_length', codec.FLOAT64, stamp, codec.float64(float(k)))
    bare = next(FIXTURES[0].glob('*.mcap'))  # rosbags also reads a bare .mcap file
    for bag in [*FIXTURES, unordered, bare]:
        assert io._chunked(bag, {'/cmd_vel'}) is not None  # the fast path is the one taken
        fast = read_messages(bag)
        with monkeypatch.context() as m:
            m.setattr(io, '_chunked', lambda *_: None)
            assert fast == read_messages(bag), bag.name


@pytest.mark.parametrize('damage', ['crc', 'bounds'])
def test_a_chunk_damaged_part_way_is_one_line_when_reached(tmp_path, damage):
    """A chunk whose bytes no longer match its CRC, or (CRC unset, as other writers leave it) a
    record whose length runs past its chunk: the summary is intact, so the bag opens, and the
    reading raises a BagError naming the bag when it gets there."""
    s = scenarios()[0]
    write_scenario(s, tmp_path)
    bag = tmp_path / s.name
    mcap = next(bag.glob('*.mcap'))
    with mcap.open('rb') as fh:
        first = make_reader(fh).get_summary().chunk_indexes[0].chunk_start_offset
    raw = bytearray(mcap.read_bytes())
    records = first + 9 + 28 + 4 + 8  # after the chunk's header: its first record's opcode
    if damage == 'crc':
        raw[records + 40] ^= 0xFF  # a byte of the first message's payload
    else:
        raw[first + 9 + 24:first + 9 + 28] = bytes(4)  # uncompressed_crc 0: not checked
        raw[records + 1:records + 9] = (2**40).to_bytes(8, 'little')
    mcap.write_bytes(bytes(raw))
    with pytest.raises(BagError, match='damaged bag') as err:
        read_messages(bag)
    assert str(bag) in str(err.value)
    assert ('damaged' if damage == 'crc' else 'runs past its chunk') in str(err.value)
    assert len(str(err.value).splitlines()) == 1


def test_our_mcap_writer_is_read_alike_by_rosbags_mcap_and_the_chunk_reader(tmp_path):
    """bags/mcap_records.py's storage against rosbags' own MCAP storage, on a bag of several
    chunks whose second topic first appears after the first chunk has closed: rosbags, the mcap
    library (every CRC checked, messages decoded by mcap-ros2-support) and the chunk reader read
    the same messages, and metadata.yaml is the one rosbags writes."""
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer

    from vib_smoother_ros.bags import io
    msgs = [('/cmd_vel', codec.TWIST, T0 + k * 10_000_000, codec.twist([k * 1e-3, 0, 0, 0, 0, 0]))
            for k in range(30_000)]  # 2.4 MB: three chunks
    msgs[20_000:20_000] = [('/cable_length', codec.FLOAT64, T0 + k * 10_000_000,
                            codec.float64(5.0 + k)) for k in range(20_000, 20_100)]
    ours = _bag(tmp_path / 'ours', msgs)
    theirs = tmp_path / 'theirs'
    with Writer(theirs, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for topic, kind, stamp, data in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, kind, typestore=io.TYPESTORE)
            w.write(conns[topic], stamp, data)
    expected = [(t, k, s, d) for t, k, s, d in sorted(msgs, key=lambda m: m[2])]
    with Reader(ours) as r:
        assert [(c.topic, c.msgtype, t, bytes(d)) for c, t, d in r.messages()] == expected
    with next(ours.glob('*.mcap')).open('rb') as fh:
        reader = make_reader(fh, validate_crcs=True, decoder_factories=[DecoderFactory()])
        assert len(reader.get_summary().chunk_indexes) >= 3
        got = [(c.topic, s.name, m.log_time, m.data, decoded)
               for s, c, m, decoded in reader.iter_decoded_messages(log_time_order=True)]
    assert [g[:4] for g in got] == expected
    stats = reader.get_summary().statistics
    assert (stats.message_count, stats.schema_count, stats.channel_count, stats.chunk_count) == (
        len(msgs), 2, 2, len(reader.get_summary().chunk_indexes))
    assert (stats.message_start_time, stats.message_end_time) == (expected[0][2], expected[-1][2])
    assert sorted(stats.channel_message_counts.values()) == [100, 30_000]
    assert _check_records(next(ours.glob('*.mcap')).read_bytes()) == len(msgs)
    assert got[0][4].linear.x == 0.0
    assert got[-1][4].linear.x == pytest.approx(29.999)
    assert io._chunked(ours, {'/cmd_vel', '/cable_length'}) is not None
    assert [tuple(m) for m in read_messages(ours)] == expected
    assert (ours / 'metadata.yaml').read_text() == (theirs / 'metadata.yaml').read_text(
        ).replace('theirs.mcap', 'ours.mcap')


def _check_records(raw):
    """Every Message Index entry points at a Message of its channel and log time in the chunk
    before it, and the footer's summary CRC is the CRC of the bytes the MCAP specification names
    (summary start through the footer's summary_offset_start).  Returns the entries seen."""
    from mcap.records import Chunk, Footer, MessageIndex
    from mcap.stream_reader import StreamReader
    chunk, indexed, footers = None, 0, 0
    for rec in StreamReader(BytesIO(raw), emit_chunks=True, validate_crcs=True).records:
        if isinstance(rec, Chunk):
            chunk = rec.data
        elif isinstance(rec, MessageIndex):
            for log_time, offset in rec.records:
                assert chunk[offset] == 0x05  # a Message record
                channel, _, stamp = struct.unpack_from('<HIQ', chunk, offset + 9)
                assert (channel, stamp) == (rec.channel_id, log_time)
                indexed += 1
        elif isinstance(rec, Footer):
            end = len(raw) - 8 - 4  # magic, then the crc field
            assert rec.summary_crc == zlib.crc32(raw[rec.summary_start:end])
            footers += 1
    assert footers == 1
    return indexed


def test_an_empty_bag_from_our_writer_opens(tmp_path):
    """A bag with no message (a replay of nothing) is a valid MCAP file to both libraries."""
    bag = _bag(tmp_path / 'empty', [])
    assert read_messages(bag) == []
    with next(bag.glob('*.mcap')).open('rb') as fh:
        reader = make_reader(fh, validate_crcs=True)
        assert reader.get_summary().statistics.message_count == 0
        assert list(reader.iter_messages()) == []


def test_a_wild_stamp_is_refused_not_run(tmp_path):
    """A message stamped 0 among real stamps: one line naming the gap and --max-gap, at once."""
    bag = _bag(tmp_path / 'wild', [('/cmd_vel', codec.TWIST, 0, codec.twist([0] * 6)),
                                   *_commands()])
    proc = cli('replay', str(bag), '--params', str(ROOT / 'config' / 'bridge_crane.yaml'),
               '--output', str(tmp_path / 'out'))
    assert proc.returncode == 2
    assert 'gap' in proc.stderr
    assert '--max-gap' in proc.stderr
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('first', [float('nan'), -1.0])
def test_a_bad_first_length_is_refused_alone(tmp_path, first):
    """A first /cable_length of NaN or -1 is refused as the node would refuse it (counted), the
    replay runs, and the plant starts at the first good length."""
    lengths = [('/cable_length', codec.FLOAT64, T0 - 1, codec.float64(first))] + [
        ('/cable_length', codec.FLOAT64, T0 + k * 100_000_000, codec.float64(6.0))
        for k in range(100)]
    bag = _bag(tmp_path / 'b', sorted([*lengths, *_commands()], key=lambda m: m[2]))
    summary = replay(bag, ROOT / 'config' / 'bridge_crane.yaml', tmp_path / 'no_plant')
    assert summary.refused_lengths == 1
    replay(bag, ROOT / 'config' / 'bridge_crane.yaml', tmp_path / 'out',
           plant_model='bridge_crane')
    cables = [codec.read_joint_state(m.data) for m in iter_messages(tmp_path / 'out',
                                                                    ['/joint_states'])]
    names = cables[0][1]
    assert cables[0][2][names.index('cable')] == pytest.approx(6.0)


def test_report_reads_a_stamped_recording(tmp_path):
    """report on a TwistStamped recording (use_stamped) works like on Twist."""
    cmds = [('/cmd_vel', codec.TWIST_STAMPED, T0 + k * 50_000_000,
             codec.twist_stamped(T0 + k * 50_000_000, 'base',
                                 [0.5 if 10 <= k < 100 else 0.0, 0, 0, 0, 0, 0]))
            for k in range(400)]
    runs = []
    for k in range(400):
        stamp = T0 + k * 50_000_000
        v = 0.5 if 12 <= k < 102 else 0.0
        runs.append(('/cmd_vel_smoothed', codec.TWIST_STAMPED, stamp,
                     codec.twist_stamped(stamp, 'base', [v, 0, 0, 0, 0, 0])))
        runs.append(('/joint_states', codec.JOINT_STATE, stamp,
                     codec.joint_state(stamp, ['swing_x'], [0.01 * np.sin(k / 5.0)], [0.0])))
    bag = _bag(tmp_path / 'st', sorted([*cmds, *runs], key=lambda m: m[2]))
    rep = report(bag).summary
    assert rep['moves'] == 1
    assert rep['runs']['/']['moves'][0]['distance_m'] == pytest.approx(0.5 * 4.5, rel=0.02)


@pytest.mark.parametrize('content', ['- 1\n- 2\n', '42\n', 'smoother: nope\n',
                                     'smoother:\n  ros__parameters: [1, 2]\n', ': :\n'])
def test_malformed_params_files_are_one_line_errors(tmp_path, content):
    """A params file that is a list, a scalar, a string section or bad YAML: one line, exit 2."""
    params = tmp_path / 'p.yaml'
    params.write_text(content.replace('\\n', '\n'))
    proc = cli('replay', str(ROOT / 'bags' / 'inching'), '--params', str(params), '--output',
               str(tmp_path / 'out'))
    assert proc.returncode == 2, proc.stderr
    assert 'Traceback' not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert str(params) in proc.stderr


@pytest.mark.parametrize(('content', 'where'), [
    ('smoother:\n  ros__parameters:\n    shaper: [zv\n    rate_hz: 100\n',
     "line 4, column 12: expected ',' or ']', but got ':'"),
    ('a: b: c\n', 'line 1, column 5: mapping values are not allowed here')])
def test_bad_yaml_names_its_line_and_the_problem(tmp_path, content, where):
    """Review finding: bad YAML gave only the parser's context ('while parsing a flow
    sequence'), neither the line nor the problem, where README promises both."""
    params = tmp_path / 'p.yaml'
    params.write_text(content)
    proc = cli('replay', str(ROOT / 'bags' / 'inching'), '--params', str(params), '--output',
               str(tmp_path / 'out'))
    assert proc.returncode == 2
    assert proc.stderr == f'vib-smoother replay: error: {params}: {where}\n'


@pytest.mark.parametrize(('content', 'sections'), [('', 'none'),
                                                   ('plant:\n  ros__parameters: {}\n', 'plant')])
def test_a_params_file_without_the_smoother_is_said(tmp_path, content, sections):
    """An empty file, or one for another node only, is no error (a ROS params file may serve
    other nodes), but a command reading it says that nothing in it applies."""
    from vib_smoother_ros.engine.settings import smoother_from_files

    params = tmp_path / 'p.yaml'
    params.write_text(content)
    _, _, warnings = smoother_from_files([params])
    assert warnings == [f'{params}: no section applies to smoother (sections: {sections}): '
                        'nothing in it is read']
    _, _, warnings = smoother_from_files([ROOT / 'config' / 'bridge_crane.yaml'])
    assert warnings == []


@pytest.mark.parametrize(('sig', 'status', 'word'), [('SIGINT', 130, 'interrupted'),
                                                    ('SIGTERM', 143, 'terminated')])
def test_interrupted_replay_leaves_nothing(tmp_path, sig, status, word):
    """Ctrl-C during replay: exit 130, a one-line note, no output and no staging folder.  A
    SIGTERM (kill, a service manager's stop) the same, exit 143: it left the staging folder."""
    import signal
    import time

    long_bag = tmp_path / 'long'
    from vib_smoother_ros.bags.scenarios import scenarios as all_scenarios
    write_scenario(all_scenarios(long_hours=0.1)[0], tmp_path)
    (tmp_path / 'teleop_long').rename(long_bag)
    out = tmp_path / 'out'
    proc = subprocess.Popen([sys.executable, '-m', 'vib_smoother_ros.cli.main', 'replay',
                             str(long_bag), '--params', str(ROOT / 'config' / 'bridge_crane.yaml'),
                             '--plant', 'bridge_crane', '--output', str(out)],
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(tmp_path.glob('.out.partial*')):
        time.sleep(0.05)
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    assert err == f'vib-smoother replay: {word}; no partial output was left\n'
    assert 'Traceback' not in err
    assert not out.exists()
    assert not list(tmp_path.glob('.out*'))


def test_a_damaged_message_is_one_line(tmp_path):
    """A /cmd_vel whose bytes do not decode: the replay fails with one line naming the bag."""
    bag = _bag(tmp_path / 'bad', [*_commands(20), ('/cmd_vel', codec.TWIST, T0 + 2_000_000_000,
                                                   b'\x00\x01\x00\x00\x01')])
    with pytest.raises(BagError, match=str(bag)):
        replay(bag, ROOT / 'config' / 'bridge_crane.yaml', tmp_path / 'out')
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('entry', PLANTS, ids=lambda e: e.name)
def test_replay_runs_every_plant(entry, tmp_path):
    """replay --plant works for every registry entry: its evidence axis moves, the plant's
    joint states are written and their swing measure is finite and non-zero."""
    axis, speed, _ = entry.evidence[0]
    vec = [0.0] * 6
    vec[axis] = speed
    bag = _bag(tmp_path / 'in', [('/cmd_vel', codec.TWIST, T0 + k * 50_000_000,
                                  codec.twist(vec if 10 <= k < 60 else [0.0] * 6))
                                 for k in range(200)])
    shipped = {m: ROOT / 'config' / f'{c}.yaml' for c, m in PLANT_OF.items()}
    cfg = shipped.get(entry.name, ROOT / 'config' / 'bridge_crane.yaml')
    proc = cli('replay', str(bag), '--params', str(cfg), '--plant', entry.name, '--output',
               str(tmp_path / 'out'))
    assert proc.returncode == 0, proc.stderr
    states = [codec.read_joint_state(m.data) for m in iter_messages(tmp_path / 'out',
                                                                      ['/joint_states'])]
    assert len(states) > 100
    swing = [swing_of(dict(zip(names, pos, strict=True))) for _, names, pos, _ in states]
    assert np.all(np.isfinite(swing))
    assert max(swing) > 0.0



@pytest.mark.parametrize('failing', [{2}, {2, 3}], ids=['restored', 'kept'])
def test_an_output_that_cannot_be_renamed_leaves_the_old_one(tmp_path, monkeypatch, failing):
    """--overwrite renames three times at most: the old output aside (1), the new one into place
    (2), and, should 2 fail, the old one back (3).  When 2 fails the old output is back; when 3
    fails too, the staging folder that holds it is kept, never deleted."""
    from vib_smoother_ros.bags.io import staged
    out = tmp_path / 'out.csv'
    out.write_text('old')
    real, calls = Path.rename, []

    def rename(self, target):
        calls.append(self)
        if len(calls) in failing:
            raise OSError('cannot rename')
        return real(self, target)

    monkeypatch.setattr(Path, 'rename', rename)
    with pytest.raises(OSError, match='cannot rename'), staged(out, overwrite=True) as built:
        built.write_text('new')
    monkeypatch.undo()
    if failing == {2}:
        assert out.read_text() == 'old'
        assert not list(tmp_path.glob('.out.csv.partial-*'))
    else:
        assert not out.exists()
        kept = [p / '.old' for p in tmp_path.glob('.out.csv.partial-*')]
        assert len(kept) == 1
        assert kept[0].read_text() == 'old'


def test_parent_folders_made_for_an_output_go_when_no_output_comes(tmp_path):
    """Missing parent folders are made; a run that fails (or is interrupted) left them behind,
    empty.  Now they go, and a folder someone else wrote into meanwhile stays."""
    from vib_smoother_ros.bags.io import staged
    out = tmp_path / 'new' / 'deep' / 'out.csv'

    def fail_with(error, meanwhile=None):
        with staged(out) as built:
            built.write_text('half')
            if meanwhile is not None:
                meanwhile.write_text('precious')
            raise error
    with pytest.raises(KeyboardInterrupt):
        fail_with(KeyboardInterrupt)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(RuntimeError):
        fail_with(RuntimeError, meanwhile=tmp_path / 'new' / 'notes.txt')
    assert sorted(p.name for p in (tmp_path / 'new').iterdir()) == ['notes.txt']
    with staged(out) as built:
        built.write_text('done')
    assert out.read_text() == 'done'
    (tmp_path / 'mine').mkdir()  # a folder of the user's, named through one that is missing
    with pytest.raises(RuntimeError), staged(tmp_path / 'missing' / '..' / 'mine' / 'x.csv'):
        raise RuntimeError
    assert sorted(p.name for p in tmp_path.iterdir()) == ['mine', 'new']


@pytest.mark.parametrize('overwrite', [False, True])
def test_an_output_that_appears_during_the_work_is_checked_again(tmp_path, overwrite):
    """Data safety: a file that appears at the output path while the output is built is
    refused without --overwrite, and a folder that is not a bag is never replaced, even with
    it; what appeared stays as it was and the staging folder goes."""
    from vib_smoother_ros.bags.io import staged
    out = tmp_path / 'rec'

    def build_while_a_folder_appears():
        with staged(out, overwrite=overwrite, kind='bag') as built:
            built.mkdir()
            (built / 'metadata.yaml').write_text('new')
            out.mkdir()
            (out / 'notes.txt').write_text('precious')
    with pytest.raises(BagError, match='exists'):
        build_while_a_folder_appears()
    assert (out / 'notes.txt').read_text() == 'precious'
    assert sorted(p.name for p in out.iterdir()) == ['notes.txt']
    assert not list(tmp_path.glob('.rec.partial-*'))


@pytest.mark.parametrize(('topic', 'msgtype', 'data', 'plant'), [
    ('/cable_length', codec.BOOL, codec.boolean(True), 'bridge_crane'),
    ('/cable_length', codec.FLOAT64, codec.float64(6.0)[:6], 'bridge_crane'),
    ('/cable_length', codec.TWIST, codec.twist([6.0, 0, 0, 0, 0, 0]), None),
    ('/estop', codec.TWIST, codec.twist([1.0, 0, 0, 0, 0, 0]), None)])
def test_inputs_of_the_wrong_type_or_damaged_are_one_line(tmp_path, topic, msgtype, data, plant):
    """Review findings: a /cable_length that is not a Float64 tracebacked with --plant (the
    first length was read outside the guard), and one of another type, or an /estop Twist, was
    read as if it were one (exit 0)."""
    bag = _bag(tmp_path / 'b', sorted([(topic, msgtype, T0 + 5, data), *_commands()],
                                      key=lambda m: m[2]))
    proc = cli('replay', bag, '--params', ROOT / 'config' / 'bridge_crane.yaml', '--output',
               tmp_path / 'out', *(('--plant', plant) if plant else ()))
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert topic in proc.stderr
    assert not (tmp_path / 'out').exists()


def test_metadata_that_overstates_the_span_does_not_make_replay_run_on(tmp_path):
    """Review finding: a metadata.yaml whose duration was edited 100x made replay tick through
    the claimed span (an unbounded run for a large factor).  The replay now ends where the
    messages give, with the same output as the untouched bag."""
    bag = _bag(tmp_path / 'b', _commands())
    edited = tmp_path / 'edited'
    edited.mkdir()
    (edited / 'edited.mcap').write_bytes((bag / 'b.mcap').read_bytes())
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    info['duration']['nanoseconds'] *= 100
    info['relative_file_paths'] = ['edited.mcap']
    info['files'][0]['path'] = 'edited.mcap'
    (edited / 'metadata.yaml').write_text(yaml.safe_dump(meta))
    params = ROOT / 'config' / 'bridge_crane.yaml'
    good = replay(bag, params, tmp_path / 'good')
    odd = replay(edited, params, tmp_path / 'odd')
    assert odd.ticks == good.ticks
    assert odd.duration_s == good.duration_s
    assert [(m.topic, m.stamp_ns, m.data) for m in iter_messages(tmp_path / 'odd')] == [
        (m.topic, m.stamp_ns, m.data) for m in iter_messages(tmp_path / 'good')]


@pytest.mark.parametrize('shift', range(4))
def test_replay_ends_on_the_tick_the_metadata_gives(tmp_path, shift):
    """Review finding: the stop after the last message missed rosbag2's end (the last stamp plus
    1 ns), so a bag whose end fell on the tick grid lost its last tick.  Ticks as many as
    from start to offline_end_ns(end) on the grid, for last stamps around a grid point."""
    from vib_smoother_ros.bags.io import bag_span
    from vib_smoother_ros.engine.driver import offline_end_ns
    from vib_smoother_ros.engine.settings import smoother_from_files

    params = ROOT / 'config' / 'bridge_crane.yaml'
    config = smoother_from_files([params])[0]
    period = round(1e9 / config.rate_hz)
    tail = offline_end_ns(0, config)
    msgs = _commands()
    last = T0 + ((msgs[-1][2] - T0 + tail) // period + 1) * period - tail - 1 - 1 + shift
    msgs.append(('/cmd_vel', codec.TWIST, last, codec.twist([0.0] * 6)))
    bag = _bag(tmp_path / 'b', msgs)
    start, end, _ = bag_span(bag)
    summary = replay(bag, params, tmp_path / 'out')
    assert summary.ticks == (offline_end_ns(end, config) - start) // period + 1


def test_later_params_files_win(tmp_path):
    """Review finding: a second ``--params`` replaced the first without a word (an ``identify``
    tuning given after its config dropped the config).  The files are read in order, later ones
    winning, as the nodes read several ``--params-file``: the replay equals one of the merged
    file, and differs from either alone."""
    config = ROOT / 'config' / 'bridge_crane.yaml'
    tuning = tmp_path / 'tuned.yaml'
    tuning.write_text('smoother:\n  ros__parameters:\n    shaper: "zv"\n')
    merged = yaml.safe_load(config.read_text())
    merged['smoother']['ros__parameters']['shaper'] = 'zv'
    (tmp_path / 'merged.yaml').write_text(yaml.safe_dump(merged))
    bag = ROOT / 'bags' / 'full_speed'

    def commands(*params):
        out = tmp_path / f'out{len(list(tmp_path.iterdir()))}'
        args = [a for p in params for a in ('--params', p)]
        proc = cli('replay', bag, *args, '--output', out, '--quiet')
        assert proc.returncode == 0, proc.stderr
        return [m.data for m in iter_messages(out, ['/cmd_vel_smoothed'])]

    both = commands(config, tuning)
    assert both == commands(tmp_path / 'merged.yaml')
    assert both != commands(config)
    proc = cli('replay', bag, '--params', tuning, '--output', tmp_path / 'alone', '--quiet')
    assert proc.returncode == 0, proc.stderr  # the tuning alone runs on the defaults
    assert both != [m.data for m in iter_messages(tmp_path / 'alone', ['/cmd_vel_smoothed'])]


def _rewritten(src, dst, keep):
    """``src`` rewritten to ``dst`` with each message ``m`` written ``keep(m)`` times (0-2)."""
    with open_writer(dst) as w:
        for m in read_messages(src):
            for _ in range(keep(m)):
                w.write(m.topic, m.msgtype, m.stamp_ns, m.data)
    return dst


FIGURES = ('start_s', 'operator_end_s', 'rest_s', 'residual_swing_rad', 'peak_swing_rad',
           'settle_s', 'delay_s', 'distance_m', 'stop_distance_m')


def assert_same_moves(expected, moves, rel=0.0):
    """The per-move FIGURES agree (to ``rel``; NaN, a move that did not settle, equals NaN)."""
    assert len(moves) == len(expected)
    for a, b in zip(expected, moves, strict=True):
        for key in FIGURES:
            assert b[key] == pytest.approx(a[key], rel=rel, abs=rel * 1e-3, nan_ok=True), key


@pytest.fixture(scope='module')
def teleop(tmp_path_factory):
    """The random teleoperation fixture replayed through the crane, and its report's moves."""
    out = tmp_path_factory.mktemp('teleop') / 'replayed'
    replay(ROOT / 'bags' / 'random_teleop', ROOT / 'config' / 'bridge_crane.yaml', out,
           plant_model='bridge_crane')
    return out, report(out).summary['runs']['/']['moves']


def test_report_holds_each_command_until_the_next(teleop, tmp_path):
    """Review findings: commands logged only when they change gave the whole travel as coast and
    3.28 s of delay (the release was the last non-zero sample, seconds before the command went to
    zero); a stamp written twice gave NaN peak acceleration.  A command holds until the next
    message: the release is the first zero, and the figures are the fixed-rate recording's.  (The
    recording repeats a held command each second, as a teleop node that may not time out does;
    two seconds of silence end a move, below.)"""
    bag, full = teleop
    last = {}

    def changed(m):
        if m.topic not in ('/cmd_vel', '/cmd_vel_smoothed'):
            return 1
        data, ns = last.get(m.topic, (None, 0))
        new = data != m.data or m.stamp_ns - ns >= 1_000_000_000
        if new:
            last[m.topic] = (m.data, m.stamp_ns)
        return int(new)

    sparse = report(_rewritten(bag, tmp_path / 'sparse', changed)).summary['runs']['/']['moves']
    assert len(full) == 3
    assert_same_moves(full, sparse, rel=1e-9)
    twice = report(_rewritten(bag, tmp_path / 'twice', lambda m: 1 + (m.topic in (
        '/cmd_vel', '/cmd_vel_smoothed')))).summary['runs']['/']['moves']
    assert [m['peak_acceleration'] for m in twice] == [m['peak_acceleration'] for m in full]
    assert_same_moves(full, twice)
    ops = [m for m in read_messages(bag, ['/cmd_vel'])]
    t0 = read_messages(bag)[0].stamp_ns
    after = [(m.stamp_ns - t0) / 1e9 for m in ops if not any(codec.read_twist(m.data))
             and (m.stamp_ns - t0) / 1e9 > full[0]['start_s']]
    assert full[0]['operator_end_s'] == pytest.approx(after[0], abs=1e-9)  # the first zero


def test_an_operator_who_falls_silent_released_at_the_last_command(teleop, tmp_path):
    """Review finding (of the hold above): a publisher that stops without a zero held its last
    command for ever, merging every later move into the first and then dropping it as running
    (exit 2).  Two seconds of silence (MERGE_GAP_S) release it at its last message, as the
    fixed-rate recording's last non-zero sample."""
    bag, full = teleop
    t0 = read_messages(bag)[0].stamp_ns
    quiet = [(t0 + round(m['operator_end_s'] * 1e9), t0 + round((m['operator_end_s'] + 2.0)
                                                                * 1e9)) for m in full]
    silent = _rewritten(bag, tmp_path / 'silent', lambda m: int(m.topic != '/cmd_vel' or not any(
        a <= m.stamp_ns < b for a, b in quiet)))  # no zeros for 2 s after each release
    moves = report(silent).summary['runs']['/']['moves']
    assert len(moves) == len(full) == 3
    for a, b in zip(full, moves, strict=True):
        assert b['operator_end_s'] == pytest.approx(a['operator_end_s'] - 0.05, abs=1e-9)
        assert b['start_s'] == a['start_s']
        assert b['cut_short'] == a['cut_short']
        assert b['residual_swing_rad'] == a['residual_swing_rad'] or a['cut_short']


@pytest.mark.parametrize(('pause_s', 'moves'), [(1.9, 1), (2.1, 2)])
def test_moves_merge_across_pauses_shorter_than_two_seconds(tmp_path, pause_s, moves):
    """Mutation survivor: MERGE_GAP_S could change value unnoticed.  Two 2 s pushes with the
    operator's zeros between them for 1.9 s are one move; for 2.1 s, two (README, "Reports")."""
    period = 50_000_000
    pushes = [(0, 40), (40 + round(pause_s * 20), 80 + round(pause_s * 20))]
    n = pushes[1][1] + 800
    ops = _bag(tmp_path / 'ops', [('/cmd_vel', codec.TWIST, T0 + k * period, codec.twist(
        [0.5 if any(a <= k < b for a, b in pushes) else 0.0, 0, 0, 0, 0, 0])) for k in range(n)])
    replay(ops, ROOT / 'config' / 'bridge_crane.yaml', tmp_path / 'replayed',
           plant_model='bridge_crane')
    found = report(tmp_path / 'replayed').summary['runs']['/']['moves']
    assert len(found) == moves
    assert found[0]['start_s'] == pytest.approx(0.0, abs=1e-9)


def test_a_move_running_when_the_bag_ends_is_not_reported(teleop, tmp_path):
    """Review finding: a bag cut 1.5 s into a move reported it as finished (delay 0, the swing
    while moving as its residual).  It is left out and named; the moves before keep their
    figures."""
    bag, full = teleop
    start = read_messages(bag)[0].stamp_ns
    cut_ns = start + round((full[2]['start_s'] + 1.5) * 1e9)
    cut = _rewritten(bag, tmp_path / 'cut', lambda m: int(m.stamp_ns < cut_ns))
    summary = report(cut).summary
    moves = summary['runs']['/']['moves']
    assert summary['running_at_end_s'] == pytest.approx(full[2]['start_s'])
    assert_same_moves(full[:2], moves)
    proc = cli('report', cut)
    assert 'still running when the bag ended' in proc.stdout
    first_ns = start + round((full[0]['start_s'] + 1.5) * 1e9)
    only = _rewritten(bag, tmp_path / 'only', lambda m: int(m.stamp_ns < first_ns))
    proc = cli('report', only)
    assert proc.returncode == 2
    assert 'still running when the bag ended' in proc.stderr


@pytest.mark.parametrize(('section', 'namespace', 'applies'), [
    ('smoother', '/crane1', True), ('/crane1/smoother', '/crane1', True),
    ('/crane1/*', '/crane1', True), ('/**/smoother', '/crane1', True),
    ('/**/smoother', '/', True), ('/*/smoother', '/crane1', True), ('/*/smoother', '/', False),
    ('/**', '/site/crane1', True), ('/site/**/smoother', '/site/a/b', True),
    ('/crane2/smoother', '/crane1', False), ('/smoother', '/crane1', False),
    ('/crane1/plant', '/crane1', False)])
def test_sections_apply_by_rcls_wildcards(tmp_path, section, namespace, applies):
    """Review finding: ``/**/smoother``, the standard rcl wildcard, applied to nothing (a warning
    said so, and the tuning kept its defaults while rcl applied the section's use_sim_time)."""
    from vib_smoother_ros.engine.settings import smoother_from_files

    params = tmp_path / 'p.yaml'
    params.write_text(f'{section}:\n  ros__parameters:\n    shaper: "zv"\n')
    config, _, _ = smoother_from_files([params], namespace=namespace)
    assert (config.shaper == 'zv') is applies


@pytest.mark.parametrize(('section', 'own'), [
    ('smoother', True), ('/**/smoother', True), ('/crane1/smoother', True), ('/**', False),
    ('/**/*', False), ('/crane1/*', False), ('/crane1/**', False)])
def test_an_unknown_key_is_an_error_only_in_a_section_naming_the_node(tmp_path, section, own):
    """Review finding: ``/**/*:`` (which matches what ``/**:`` matches) was taken for the node's
    own section, so a smoother-only key in it stopped plant_node; a section ending in a wildcard
    gets a warning, one ending in the node's name an error."""
    from vib_smoother_ros.engine.settings import smoother_from_files
    from vib_smoother_ros.params_file import ParamsFileError

    params = tmp_path / 'p.yaml'
    params.write_text(f'{section}:\n  ros__parameters:\n    trolley_mass_kg: 3.0\n')
    if own:
        with pytest.raises(ParamsFileError, match='unknown parameter'):
            smoother_from_files([params], namespace='/crane1')
    else:
        _, _, warnings = smoother_from_files([params], namespace='/crane1')
        assert any('applies to other nodes too' in w for w in warnings)


def test_a_bag_with_a_command_topic_but_no_messages_is_one_line(tmp_path):
    """Walkthrough finding: a bag with a /cmd_vel connection and no messages (what a recorder
    writes when nothing was published) replayed with exit 0 over -9.2e9 s; it is one line and
    exit 2, and nothing is written."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from vib_smoother_ros.bags.io import TYPESTORE

    bag = tmp_path / 'empty'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        w.add_connection('/cmd_vel', codec.TWIST, typestore=TYPESTORE)
    proc = cli('replay', bag, '--params', ROOT / 'config' / 'bridge_crane.yaml', '--output',
               tmp_path / 'out')
    assert proc.returncode == 2
    assert 'no /cmd_vel messages' in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / 'out').exists()


def test_an_unknown_plant_key_lists_the_model_parameters_among_the_valid(tmp_path):
    """Review finding: a typo in a ``plant:`` section (``hook_ofset_m``) was refused with a list
    of the node's own parameters only, without ``hook_offset_m`` or any other model parameter."""
    from vib_smoother_ros.params_file import ParamsFileError
    from vib_smoother_ros.plants.settings import plant_from_files

    params = tmp_path / 'p.yaml'
    params.write_text('plant:\n  ros__parameters:\n    model: bridge_crane\n    hook_ofset_m: 0.6\n')
    with pytest.raises(ParamsFileError, match="unknown parameter 'hook_ofset_m'") as err:
        plant_from_files([params])
    assert 'hook_offset_m' in str(err.value).split('valid: ')[1].split(', ')
