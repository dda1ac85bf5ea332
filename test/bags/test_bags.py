"""Bags offline: fixtures, deterministic replay on every fixture, reports, bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from vib_smoother_ros.bags.io import BagError, decode, read_messages
from vib_smoother_ros.bags.replay import replay
from vib_smoother_ros.bags.report import report
from vib_smoother_ros.bags.scenarios import scenarios, write_scenario

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = sorted(p for p in (ROOT / 'bags').iterdir() if p.is_dir())
PLANT_OF = {'bridge_crane': 'bridge_crane', 'double_pendulum_crane': 'double_pendulum',
            'tower_crane': 'tower_crane', 'quadrotor_slung_load': 'quadrotor_slung_load',
            'flexible_link': 'flexible_link'}


def config_of(bag):
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
    return meta['rosbag2_bagfile_information']['custom_data']['vib_smoother.config']


def cli(*args):
    return subprocess.run([sys.executable, '-m', 'vib_smoother_ros.cli.main', *args],
                          capture_output=True, text=True, timeout=300)


def test_fixtures_are_the_generators_output(tmp_path):
    """bags/ holds exactly what the committed, seeded generator writes (byte for byte)."""
    assert {p.name for p in FIXTURES} == {s.name for s in scenarios()}
    for s in scenarios():
        fresh = write_scenario(s, tmp_path)
        for f in (ROOT / 'bags' / s.name).glob('*.mcap'):
            assert (fresh / f.name).read_bytes() == f.read_bytes()
    assert sum(f.stat().st_size for p in FIXTURES for f in p.iterdir()) < 5_000_000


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
    smoothed = np.array([decode(m).linear.x + decode(m).angular.z for m in a
                         if m.topic == '/cmd_vel_smoothed'])
    assert np.all(np.isfinite(smoothed))
    rep = json.loads(cli('report', str(out1), '--json').stdout)
    moves = rep['runs']['/']['moves']
    assert len(moves) == rep['moves'] >= 1
    for m in moves:
        for key in ('residual_swing', 'peak_swing', 'settling_time_s', 'move_time_s',
                    'added_delay_s', 'peak_acceleration', 'peak_jerk'):
            assert np.isfinite(m[key])


def test_replay_keeps_the_swing_small_and_report_plots(tmp_path):
    """full_speed through the bridge crane: residual swing below 1 mrad; the plot is written."""
    out = tmp_path / 'fs'
    replay(ROOT / 'bags' / 'full_speed', ROOT / 'config' / 'bridge_crane.yaml', out,
           plant_model='bridge_crane')
    rep = report(out)
    assert rep.summary['runs']['/']['moves'][0]['residual_swing'] < 1e-3
    png = tmp_path / 'r.png'
    proc = cli('report', str(out), '--plot', str(png))
    assert proc.returncode == 0, proc.stderr
    assert png.read_bytes()[:4] == b'\x89PNG'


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
                    w.write_raw(prefix + m.topic, m.msgtype, m.stamp_ns, m.data)
                elif m.topic == '/cmd_vel' and prefix == '/raw':
                    w.write_raw(m.topic, m.msgtype, m.stamp_ns, m.data)
    rep = report(both).summary
    assert rep['runs']['/shaped']['reduction'][0] > 0.99
    assert 'reduction' not in rep['runs']['/raw']


@pytest.mark.parametrize('damage', ['missing', 'truncated', 'corrupt', 'no_cmd_vel', 'not_a_bag'])
def test_bad_bags_give_one_line_and_no_partial_output(tmp_path, damage):
    """Missing, truncated or corrupt bags and bags without the topics: one line, exit 2, and no
    output bag left behind (it is written under a temporary name and renamed at the end)."""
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
            from vib_smoother_ros.bags.io import open_writer
            msgs = read_messages(bag, ['/cable_length'])
            import shutil
            shutil.rmtree(bag)
            with open_writer(bag) as w:
                for m in msgs:
                    w.write_raw(m.topic, m.msgtype, m.stamp_ns, m.data)
        elif damage == 'not_a_bag':
            import shutil
            shutil.rmtree(bag)
            bag.write_text('hello')
    out = tmp_path / 'out'
    for args in (('replay', str(bag), '--params', str(ROOT / 'config' / 'bridge_crane.yaml'),
                  '--output', str(out)), ('report', str(bag))):
        proc = cli(*args)
        assert proc.returncode == 2, (damage, proc.stdout, proc.stderr)
        assert 'Traceback' not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
        assert str(bag) in proc.stderr
        assert not out.exists()
        assert not list(tmp_path.glob('.out.partial*'))


def test_unknown_message_type_is_reported():
    """Decoding an unknown type raises BagError naming the type."""
    from vib_smoother_ros.bags.io import RawMessage
    with pytest.raises(BagError, match='no_pkgs/msg/Nope'):
        decode(RawMessage('/x', 'no_pkgs/msg/Nope', 0, b''))
