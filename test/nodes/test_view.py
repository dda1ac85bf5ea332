"""The Foxglove side: the layout file, and ``vib-smoother view`` end to end over real DDS and a
real WebSocket client speaking the Foxglove protocol (advertise, subscribe, binary message data).
"""

import asyncio
import json
import re
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from geometry_msgs.msg import Twist
from rosbags.typesys import Stores, get_typestore

from vib_smoother_ros import codec
from vib_smoother_ros.bags.io import bag_topics, iter_messages
from vib_smoother_ros.bags.scenarios import Scenario, _constant_length, _profile, write_scenario
from vib_smoother_ros.nodes.common import COMMAND_QOS
from vib_smoother_ros.nodes.demo import RECORD

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
LAYOUT = json.loads((ROOT / 'foxglove' / 'layout.json').read_text())
PROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']  # the SDK answers with the second
TYPES = get_typestore(Stores.ROS2_JAZZY).fielddefs


def layout_paths():
    """(topic, field path) of every plotted series and every diagnostics panel."""
    out = []
    for panel in LAYOUT['configById'].values():
        for p in panel.get('paths', []):
            topic, _, field = re.match(r'(/[\w/]+)\.(.*)', p['value']).group(1, 0, 2)
            out.append((topic, field))
        if 'topicToRender' in panel:
            out.append((panel['topicToRender'], ''))
    return out


def panels_in(node):
    return [node] if isinstance(node, str) else panels_in(node['first']) + panels_in(node['second'])


def test_layout_is_complete_and_names_only_what_the_demo_records():
    """Every panel is placed; every topic it reads is one the demo records."""
    assert sorted(panels_in(LAYOUT['layout'])) == sorted(LAYOUT['configById'])
    topics = {t for t, _ in layout_paths()}
    assert topics <= set(RECORD), topics - set(RECORD)
    assert {'/cmd_vel', '/shaped/cmd_vel_smoothed', '/shaped/joint_states',
            '/shaped/stop_distance', '/diagnostics'} <= topics


def resolve(type_name, field, msg):
    """Follow ``a.b[2]`` through the message definition and the decoded fields, or fail."""
    for part in field.split('.'):
        name, index = re.match(r'(\w+)(?:\[(\d+)\])?$', part).groups()
        defs = dict(TYPES[type_name][1])
        assert name in defs, f'{type_name} has no field {name}'
        kind = defs[name]
        if index is not None:
            assert int(index) < len(msg[name]), f'{name}[{index}] out of {len(msg[name])}'
            return msg[name][int(index)]
        if kind[0] == 2:  # Nodetype.NAME: a nested message
            type_name = kind[1]
            msg = msg[name]
        else:
            return msg[name]
    return msg


UNKNOWN_CHANNEL = re.compile(r'Unknown channel ID: (\d+)')  # the status foxglove-sdk 0.30 sends


async def _subscribe(ws, subs):
    await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
        {'id': i, 'channelId': c['id']} for i, c in subs.items()]}))


async def foxglove_session(port, want, *, count=3, timeout=30.0):
    """Connect, collect advertised channels until every topic of ``want`` is there, subscribe
    to them and gather ``count`` binary messages each.  Returns (subprotocol, channels by
    topic, {topic: [payload]})."""
    from websockets.asyncio.client import connect
    from websockets.exceptions import ConnectionClosed

    channels, got = {}, {}
    try:
        async with asyncio.timeout(timeout), connect(f'ws://127.0.0.1:{port}',
                                                     subprotocols=PROTOCOLS, max_size=None) as ws:
            info = json.loads(await ws.recv())
            assert info['op'] == 'serverInfo'
            while not want <= set(channels):
                m = await ws.recv()
                if isinstance(m, str) and json.loads(m)['op'] == 'advertise':
                    channels.update({c['topic']: c for c in json.loads(m)['channels']})
            subs = {i: channels[t] for i, t in enumerate(sorted(want))}
            await _subscribe(ws, subs)
            while any(len(got.get(c['topic'], [])) < count for c in subs.values()):
                frame = await ws.recv()
                if isinstance(frame, bytes) and frame[0] == 0x01:  # Message Data
                    sub_id, _log_time = struct.unpack_from('<IQ', frame, 1)
                    got.setdefault(subs[sub_id]['topic'], []).append(frame[13:])
                elif isinstance(frame, str):
                    op = json.loads(frame)
                    if op['op'] == 'advertise':
                        channels.update({c['topic']: c for c in op['channels']})
                    elif op['op'] == 'status' and (m := UNKNOWN_CHANNEL.search(op['message'])):
                        # foxglove-sdk 0.30 can refuse a subscription sent right after the
                        # channel's advertisement (one demo run in three to eight): ask again
                        await asyncio.sleep(0.1)
                        await _subscribe(ws, {i: c for i, c in subs.items()
                                              if c['id'] == int(m.group(1))})
            return ws.subprotocol, channels, got
    except (TimeoutError, ConnectionClosed) as err:  # out of time, or the server went away
        short = sorted(t for t in want if len(got.get(t, [])) < count)
        raise AssertionError(f'{type(err).__name__}: no {count} message(s) on: '
                             f'{", ".join(short)} (advertised: {", ".join(sorted(channels))}; '
                             f'received on: {", ".join(sorted(got))})') from None


def start_view(env, tmp_path, *args):
    """``vib-smoother view --port 0``; returns (process, port) once it serves."""
    log = tmp_path / 'view.log'
    with log.open('w') as fh:
        p = subprocess.Popen([str(BIN / 'vib-smoother'), 'view', '--port', '0', *args], env=env,
                             stdout=fh, stderr=subprocess.STDOUT)
    end = time.monotonic() + 30
    while time.monotonic() < end and p.poll() is None:
        if m := re.search(r'ws://127\.0\.0\.1:(\d+)', log.read_text()):
            return p, int(m.group(1))
        time.sleep(0.05)
    p.kill()
    raise AssertionError(f'view did not start: {log.read_text()}')


@pytest.mark.ros
def test_view_serves_the_selected_live_topics_with_schemas(ros, ros_env, tmp_path):
    """Only the ``--topics`` named are advertised, with ros2msg schemas; a subscription
    delivers the published CDR, decodable to the values sent.  The name is given relative, as
    ``play`` takes it (review: a relative name served nothing)."""
    view, port = start_view(ros_env, tmp_path, '--topics', 'op_cmd')
    try:
        pub = ros.node.create_publisher(Twist, '/op_cmd', COMMAND_QOS)
        other = ros.node.create_publisher(Twist, '/not_served', COMMAND_QOS)
        ros.wait_matched(pub, timeout=20)
        msg = Twist()
        msg.linear.x, msg.angular.z = 0.25, -0.5
        stop = threading.Event()

        def publish():
            while not stop.is_set():
                pub.publish(msg)
                other.publish(msg)
                stop.wait(0.02)

        publisher = threading.Thread(target=publish)
        publisher.start()
        try:  # 60 messages: over a second, so the view looked at the graph again meanwhile
            proto, channels, got = asyncio.run(foxglove_session(port, {'/op_cmd'}, count=60))
        finally:
            stop.set()
            publisher.join()
    finally:
        view.send_signal(2)
        assert view.wait(timeout=15) == 0
    assert proto in PROTOCOLS
    assert set(channels) == {'/op_cmd'}
    ch = channels['/op_cmd']
    assert (ch['encoding'], ch['schemaName'], ch['schemaEncoding']) == (
        'cdr', 'geometry_msgs/msg/Twist', 'ros2msg')
    assert 'Vector3 linear' in ch['schema']
    assert 'float64 x' in ch['schema']
    assert codec.read_twist(got['/op_cmd'][0]) == (0.25, 0.0, 0.0, 0.0, 0.0, -0.5)


def test_view_refuses_a_taken_port_in_one_line(ros_env):
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        port = s.getsockname()[1]
        p = subprocess.run([str(BIN / 'vib-smoother'), 'view', '--port', str(port)],
                           env=ros_env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert p.stderr.count('\n') == 1, p.stderr
    assert 'cannot serve' in p.stderr


@pytest.mark.ros
def test_demo_runs_with_the_view_and_the_layout_resolves_live_and_in_its_bag(ros_env, tmp_path):
    """``demo --view``: a client gets every series the layout plots, each path resolves in
    the live messages (joint names included), and the demo's MCAP holds every layout topic."""
    s = Scenario('short', 'bridge_crane', 'step', _profile(6.0, (0.5, 2.5, 0, 0.6)),
                 _constant_length(6.0, 5.0))
    bag = write_scenario(s, tmp_path / 'bags')
    with socket.socket() as sock:  # a free port for the demo's view
        sock.bind(('127.0.0.1', 0))
        port = sock.getsockname()[1]
    out = tmp_path / 'out'
    demo = subprocess.Popen([sys.executable, '-m', 'vib_smoother_ros.nodes.demo', '--bag', str(bag),
                             '--out', str(out), '--view', str(port)], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        end = time.monotonic() + 60
        while not (out / 'view.log').exists() or 'serving' not in (out / 'view.log').read_text():
            assert demo.poll() is None, demo.communicate()[0]
            assert time.monotonic() < end, 'the view never started'
            time.sleep(0.05)
        topics = {t for t, _ in layout_paths()}
        _, channels, got = asyncio.run(foxglove_session(port, topics, count=1, timeout=90))
        text, _ = demo.communicate(timeout=180)
    finally:
        if demo.poll() is None:
            demo.kill()
    assert demo.returncode == 0, text
    assert 'demo: view: serving ws://' in text
    for topic, field in layout_paths():
        type_name = channels[topic]['schemaName']
        msg = decode(type_name, got[topic][0])
        if field:
            resolve(type_name, field, msg)
    for topic in ('/shaped/joint_states', '/raw/joint_states'):
        names = decode('sensor_msgs/msg/JointState', got[topic][0])['name']
        assert (names[2], names[4]) == ('swing_x', 'cable')  # the layout's position[2], [4]
    selected = LAYOUT['configById']['DiagnosticStatusPanel!engine']['selectedName']
    statuses = {e[1] for m in iter_messages(out / 'demo.mcap', ['/diagnostics'])
                for e in codec.read_diagnostic_array(m.data)}
    assert selected in statuses
    assert topics <= set(bag_topics(out / 'demo.mcap'))


def decode(type_name, data):
    """A CDR message as nested dicts, by rosbags (independent of the package's codec)."""
    ts = get_typestore(Stores.ROS2_JAZZY)

    def as_dict(m):
        if hasattr(m, '__dataclass_fields__'):
            return {k: as_dict(getattr(m, k)) for k in m.__dataclass_fields__}
        return list(m) if hasattr(m, 'tolist') else m
    return as_dict(ts.deserialize_cdr(data, type_name))


def test_ctrl_c_while_view_starts_is_one_line(ros_env):
    """Review finding: a Ctrl-C while the view's node was being made (rclpy's own handler shut
    the context down under it) was an RCLError traceback, exit 1.  rclpy installs no handler
    now, so the Ctrl-C is a KeyboardInterrupt: one line, exit 130."""
    script = ('import sys\n'
              'from rclpy.signals import get_current_signal_handlers_options\n'
              'from vib_smoother_ros.nodes import view\n'
              'def interrupted(self, *a, **k):  # the Ctrl-C, while the node is made\n'
              '    print(get_current_signal_handlers_options(), file=sys.stderr)\n'
              '    raise KeyboardInterrupt\n'
              'view.ViewNode.__init__ = interrupted\n'
              'from vib_smoother_ros.cli.main import main\n'
              "sys.exit(main(['view', '--port', '0']))\n")
    proc = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                          timeout=60, env=ros_env)
    assert proc.returncode == 130, proc.stderr
    assert 'Traceback' not in proc.stderr
    first, last = proc.stderr.strip().splitlines()
    assert first == 'SignalHandlerOptions.NO'
    assert last.startswith('vib-smoother view: interrupted')
