"""vib-smoother play: live playback over real DDS into real nodes, recording, loss checks."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import iter_messages
from vib_smoother_ros.bags.replay import replay
from vib_smoother_ros.bags.report import report
from vib_smoother_ros.bags.scenarios import (
    CMD_HZ,
    Scenario,
    _constant_length,
    _profile,
    scenarios,
    write_scenario,
)

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = sorted(p for p in (ROOT / 'bags').iterdir() if p.is_dir())


def read_messages(path, topics=None):
    return list(iter_messages(path, topics))


def config_of(bag):
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
    return meta['rosbag2_bagfile_information']['custom_data']['vib_smoother.config']


def play_cli(env, *args):
    return subprocess.run([sys.executable, '-m', 'vib_smoother_ros.cli.main', 'play', *args],
                          capture_output=True, text=True, timeout=300, env=env)


HOISTING = 'hoist_travel'  # its cable, and the smoother's live retune from it, change in play


def one_fixture_per_config():
    """A fixture of every shipped config: the hoisting one for its config, else the shortest.
    The fixtures of one config differ only in their commands, which the offline replay of every
    fixture covers (test/bags/test_bags.py); live, each plant and config is played once."""
    def seconds(bag):
        meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        return bag.name != HOISTING, meta['duration']['nanoseconds'], bag.name
    chosen = {}
    for bag in sorted(FIXTURES, key=seconds):
        chosen.setdefault(config_of(bag), bag)
    return sorted(chosen.values())


@pytest.mark.ros
@pytest.mark.parametrize('bag', one_fixture_per_config(), ids=lambda p: p.name)
def test_play_a_fixture_of_every_config_live_lossless_and_record(bag, procs, ros_env, tmp_path):
    """A fixture of each config plays into smoother_node + plant_node at 8x; nothing lost; the
    recording is read back by rosbags and by mcap-ros2-support."""
    cfg = str(ROOT / 'config' / f'{config_of(bag)}.yaml')
    procs.start('plant_node', '--params-file', cfg, name='plant')
    procs.start('smoother_node', '--params-file', cfg, name='smoother')
    out = tmp_path / 'rec'
    proc = play_cli(ros_env, str(bag), '--rate', '8', '--play-topics', '/cmd_vel', '--record',
                    str(out), '--topics', '/cmd_vel', '/cmd_vel_smoothed', '/joint_states')
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'lossless' in proc.stdout
    msgs = read_messages(out)
    counts = {t: sum(m.topic == t for m in msgs) for t in ('/cmd_vel', '/cmd_vel_smoothed',
                                                         '/joint_states')}
    assert counts['/cmd_vel'] == sum(m.topic == '/cmd_vel' for m in read_messages(bag))
    assert counts['/cmd_vel_smoothed'] > 10
    assert counts['/joint_states'] > 10
    with (tmp_path / 'rec.mcap').open('rb') as fh:
        decoded = list(make_reader(fh, decoder_factories=[DecoderFactory()])
                       .iter_decoded_messages())
    assert len(decoded) == len(msgs)
    rep = report(out).summary  # the live recording reports like an offline one
    assert rep['moves'] >= 1
    # at 8x the recording may end before the drive comes to rest: residual is then NaN, honestly
    assert all(np.isfinite(m['peak_swing_rad']) for m in rep['runs']['/']['moves'])


@pytest.mark.ros
def test_live_recording_matches_offline_replay_within_a_tick(procs, ros_env, tmp_path):
    """At 1x, smoother_node's recorded output equals the offline replay within the tick
    quantisation: each live sample lies within the offline output over +-1 tick of its time."""
    s = Scenario('short', 'bridge_crane', 'step', _profile(8.0, (1.0, 4.0, 0, 0.6)),
                 _constant_length(8.0, 1.5))
    bag = write_scenario(s, tmp_path)
    cfg = tmp_path / 'cfg.yaml'
    data = yaml.safe_load((ROOT / 'config' / 'bridge_crane.yaml').read_text())
    data['smoother']['ros__parameters'].update(cable_length_m=1.5, max_length_m=2.0,
                                               min_length_m=1.0)
    cfg.write_text(yaml.safe_dump(data))
    procs.start('smoother_node', '--params-file', str(cfg), name='smoother')
    live = tmp_path / 'live'
    proc = play_cli(ros_env, str(bag), '--record', str(live), '--topics', '/cmd_vel',
                    '/cmd_vel_smoothed')
    assert proc.returncode == 0, proc.stdout + proc.stderr
    offline = tmp_path / 'offline'
    replay(bag, cfg, offline)

    played = np.array([m.stamp_ns for m in read_messages(bag, ['/cmd_vel'])])

    def series(path):
        """Output times on the bag's clock: the recording's /cmd_vel stamps against the bag's,
        by their median offset (the first alone can be late: a sample sent before the
        recorder's reader matched comes again 50 ms on, which once shifted the series by five
        ticks and failed the test)."""
        msgs = read_messages(path)
        got = np.array([m.stamp_ns for m in msgs if m.topic == '/cmd_vel'])
        assert got.size == played.size
        t0 = np.median(got - played) + played[0]
        out = [(m.stamp_ns - t0, codec.read_twist(m.data)[0]) for m in msgs
               if m.topic == '/cmd_vel_smoothed']
        return np.array([o[0] for o in out]) / 1e9, np.array([o[1] for o in out])

    t_live, y_live = series(live)
    t_off, y_off = series(offline)
    dt = 1.0 / 100.0
    y_max = np.abs(np.diff(y_off)).max()  # largest change in one tick
    mask = (t_live > 0.0) & (t_live < t_off[-1] - 2 * dt)
    lo = np.interp(t_live[mask] - 2 * dt, t_off, y_off)
    hi = np.interp(t_live[mask] + 2 * dt, t_off, y_off)
    band_lo, band_hi = np.minimum(lo, hi) - y_max, np.maximum(lo, hi) + y_max
    inside = (y_live[mask] >= band_lo) & (y_live[mask] <= band_hi)
    assert inside.mean() > 0.99, f'{(~inside).sum()} of {inside.size} samples outside'
    assert y_live.max() == pytest.approx(y_off.max(), abs=y_max)


def test_play_bad_bag_is_one_line_exit_2(ros_env, tmp_path):
    """A missing bag: one line naming it, exit 2."""
    proc = play_cli(ros_env, str(tmp_path / 'nope'))
    assert proc.returncode == 2
    assert 'nope' in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.ros
def test_play_publishes_clock(ros, ros_env, tmp_path):
    """--clock drives /clock from the bag's timestamps."""
    from geometry_msgs.msg import Twist
    from rosgraph_msgs.msg import Clock

    s = Scenario('c', 'bridge_crane', 'x', _profile(1.0, (0.0, 1.0, 0, 0.1)), None)
    bag = write_scenario(s, tmp_path)
    got = []
    ros.node.create_subscription(Clock, '/clock', got.append, 100)
    # a listener on the played topic: play would otherwise wait out its discovery timeout
    ros.node.create_subscription(Twist, '/cmd_vel', lambda _m: None, 100)
    p = subprocess.Popen([sys.executable, '-m', 'vib_smoother_ros.cli.main', 'play', str(bag),
                          '--clock'], env=ros_env, stdout=subprocess.PIPE, text=True)
    ros.spin_until(lambda: p.poll() is not None, 30.0, 'play to finish')
    ros.spin_for(0.2)
    assert p.returncode == 0
    assert len(got) >= CMD_HZ * 0.5
    t = [c.clock.sec + 1e-9 * c.clock.nanosec for c in got]
    assert np.all(np.diff(t) > 0)


def wait_for(pred, timeout, what):
    end = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < end, f'timed out waiting for {what}'
        time.sleep(0.05)


@pytest.mark.ros
def test_ctrl_c_during_play_record_keeps_a_valid_bag_of_what_was_received(procs, ros_env,
                                                                          tmp_path):
    """SIGINT mid-play: the recording is closed as a valid bag of everything received so far,
    the counts are printed and the exit code is 0 (like ros2 bag record)."""
    cfg = str(ROOT / 'config' / 'bridge_crane.yaml')
    procs.start('smoother_node', '--params-file', cfg, name='smoother')
    out = tmp_path / 'rec'
    p = subprocess.Popen([sys.executable, '-m', 'vib_smoother_ros.cli.main', 'play',
                          str(ROOT / 'bags' / 'random_teleop'), '--play-topics', '/cmd_vel',
                          '--record', str(out), '--topics', '/cmd_vel', '/cmd_vel_smoothed'],
                         env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: any(tmp_path.glob('.rec.partial-*/rec/*.mcap')), 60, 'the recording')
    time.sleep(3.0)  # a few seconds of a 90 s bag: then interrupt
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 0, stderr
    assert 'interrupted' in stdout
    msgs = read_messages(out)
    n_cmd = sum(m.topic == '/cmd_vel' for m in msgs)
    assert 20 < n_cmd < 2700  # some, not all, of the bag's 20 Hz commands
    assert sum(m.topic == '/cmd_vel_smoothed' for m in msgs) > 50
    assert f'/cmd_vel {n_cmd}' in stdout  # the printed counts are what the bag holds
    assert (tmp_path / 'rec.mcap').is_file()
    assert not list(tmp_path.glob('.rec.partial-*'))


def test_ctrl_c_during_replay_leaves_nothing(tmp_path):
    """SIGINT during an offline replay: no output, no staged leftovers, exit 130, one line.
    The bag is a 6-minute one (about a second of replay), so the signal lands mid-run."""
    bag = write_scenario(scenarios(long_hours=0.1)[0], tmp_path / 'in')
    out = tmp_path / 'out'
    p = subprocess.Popen([sys.executable, '-m', 'vib_smoother_ros.cli.main', 'replay',
                          str(bag), '--params',
                          str(ROOT / 'config' / 'bridge_crane.yaml'), '--output', str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: any(tmp_path.glob('.out.partial-*/out/*.mcap')), 60, 'the replay to start')
    p.send_signal(signal.SIGINT)
    _, stderr = p.communicate(timeout=60)
    assert p.returncode == 130
    assert stderr.count('\n') == 1, stderr
    assert 'interrupted' in stderr
    assert list(tmp_path.iterdir()) == [tmp_path / 'in']


def short_bag(tmp_path, name='short'):
    """A 1.5 s trolley pulse, no cable."""
    return write_scenario(Scenario(name, 'bridge_crane', 'x', _profile(1.5, (0.0, 1.0, 0, 0.1)),
                                   None), tmp_path)


def test_play_refuses_what_it_cannot_do_before_it_starts(ros_env, tmp_path):
    """Review findings: ``--record take --overwrite`` of the input file ``take.mcap`` replaced
    the input with the recording; a remap onto another played topic counted two streams as one
    (a false LOSS, or an incompatible-type traceback); a type name of two parts was a
    traceback.  Each is one line and exit 2, and the input is untouched."""
    from vib_smoother_ros.nodes.player import ros_type

    source = tmp_path / 'take.mcap'
    source.write_bytes((ROOT / 'bags' / 'inching' / 'inching.mcap').read_bytes())
    before = source.read_bytes()
    proc = play_cli(ros_env, str(source), '--record', str(tmp_path / 'take'), '--topics',
                    '/cmd_vel', '--overwrite')
    assert proc.returncode == 2, proc.stderr
    assert 'is an input' in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert source.read_bytes() == before
    proc = play_cli(ros_env, str(ROOT / 'bags' / 'inching'), '--remap',
                    '/cable_length:=/cmd_vel')
    assert proc.returncode == 2, proc.stderr
    assert 'would carry two played topics' in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    with pytest.raises(Exception, match='unknown message type std_msgs/Float64'):
        ros_type('std_msgs/Float64')


@pytest.mark.ros
def test_a_record_topic_no_publisher_can_serve_is_not_lossless(ros, ros_env, tmp_path):
    """Review finding: a best-effort publisher on a recorded topic (the recorder is reliable)
    left the topic out of the bag and the run said lossless, exit 0.  It now names the topic
    and exits 2.  The recording's copy keeps a dotted name whole (``run.v1.mcap``, it was
    ``run.mcap``), and rcl no longer reads the command line (it took ``--remap A:=B`` as a
    deprecated remap rule of its own)."""
    from rclpy.qos import qos_profile_sensor_data
    from std_msgs.msg import Float64

    pub = ros.node.create_publisher(Float64, '/ext', qos_profile_sensor_data)
    timer = ros.node.create_timer(0.05, lambda: pub.publish(Float64(data=1.0)))
    p = subprocess.Popen([sys.executable, '-m', 'vib_smoother_ros.cli.main', 'play',
                          str(short_bag(tmp_path)), '--remap', '/cmd_vel:=/renamed', '--record',
                          str(tmp_path / 'run.v1'), '--topics', '/ext', '/renamed'],
                         env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ros.spin_until(lambda: p.poll() is not None, 60.0, 'play to finish')
    timer.cancel()
    stdout, stderr = p.communicate()
    assert p.returncode == 2, (stdout, stderr)
    assert 'a publisher with incompatible QoS, its messages not recorded, on /ext' in stdout
    assert 'Found remap rule' not in stderr
    assert (tmp_path / 'run.v1.mcap').is_file()
    assert not (tmp_path / 'run.mcap').exists()
    assert {m.topic for m in read_messages(tmp_path / 'run.v1')} == {'/renamed'}


@pytest.mark.ros
def test_a_second_ctrl_c_ends_at_once_and_leaves_nothing(ros_env, tmp_path):
    """Review finding: the second signal's os._exit left the staging folder (and a 0-byte MCAP)
    behind.  It unwinds now: exit 130, no recording and no staging folder.  (The two signals
    come from inside the playback, 50 ms apart, so that both land while it plays.)"""
    work = tmp_path / 'work'
    work.mkdir()
    script = ('import os, signal, sys, time\n'
              'from vib_smoother_ros.nodes import player\n'
              'real = player.iter_messages\n'
              'def interrupting(*args, **kwargs):\n'
              '    for i, m in enumerate(real(*args, **kwargs)):\n'
              '        if i == 20:\n'
              '            for _ in range(2):\n'
              '                os.kill(os.getpid(), signal.SIGINT)\n'
              '                time.sleep(0.05)\n'
              '        yield m\n'
              'player.iter_messages = interrupting\n'
              'from vib_smoother_ros.cli.main import main\n'
              f"sys.exit(main(['play', {str(ROOT / 'bags' / 'random_teleop')!r}, '--play-topics', "
              f"'/cmd_vel', '--record', {str(work / 'rec')!r}, '--topics', '/cmd_vel']))\n")
    proc = subprocess.run([sys.executable, '-c', script], env=ros_env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 130, proc.stderr
    assert 'Traceback' not in proc.stderr
    assert list(work.iterdir()) == []
