"""The CDR codec against two independent serialisers: rosbags' and rclpy's (the C one)."""

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

from vib_smoother_ros import codec
from vib_smoother_ros.engine.diagnostics import Entry

TS = get_typestore(Stores.ROS2_JAZZY)
STAMP = 1_700_000_123_456_789_012


def _ros_time(ns):
    return TS.types['builtin_interfaces/msg/Time'](sec=ns // 10**9, nanosec=ns % 10**9)


def _header(ns, frame):
    return TS.types['std_msgs/msg/Header'](stamp=_ros_time(ns), frame_id=frame)


def _vec(x, y, z):
    return TS.types['geometry_msgs/msg/Vector3'](x=x, y=y, z=z)


def _twist(v):
    return TS.types['geometry_msgs/msg/Twist'](linear=_vec(*v[:3]), angular=_vec(*v[3:]))


V = [0.25, -1.5, 3.0e-7, 1e300, -0.0, 2.5]
CASES = {
    'twist': (codec.TWIST, codec.twist(V), _twist(V)),
    'twist_stamped': (codec.TWIST_STAMPED, codec.twist_stamped(STAMP, 'base_link', V),
                      TS.types[codec.TWIST_STAMPED](header=_header(STAMP, 'base_link'),
                                                    twist=_twist(V))),
    'float64': (codec.FLOAT64, codec.float64(8.125), TS.types[codec.FLOAT64](data=8.125)),
    'bool': (codec.BOOL, codec.boolean(True), TS.types[codec.BOOL](data=True)),
    'clock': (codec.CLOCK, codec.clock(STAMP), TS.types[codec.CLOCK](clock=_ros_time(STAMP))),
    'joint_state': (
        codec.JOINT_STATE,
        codec.joint_state(STAMP, ['trolley', 'swing_x', 'c'], [1.0, -0.1, 5.0], [0.5, 0.0, 0.0],
                          frame_id='w'),
        TS.types[codec.JOINT_STATE](header=_header(STAMP, 'w'), name=['trolley', 'swing_x', 'c'],
                                    position=np.array([1.0, -0.1, 5.0]),
                                    velocity=np.array([0.5, 0.0, 0.0]),
                                    effort=np.array([], dtype=np.float64))),
    'pose_stamped': (
        codec.POSE_STAMPED, codec.pose_stamped(STAMP, 'world', [1.0, 2.0, -3.0]),
        TS.types[codec.POSE_STAMPED](
            header=_header(STAMP, 'world'),
            pose=TS.types['geometry_msgs/msg/Pose'](
                position=TS.types['geometry_msgs/msg/Point'](x=1.0, y=2.0, z=-3.0),
                orientation=TS.types['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0,
                                                                      w=1.0)))),
    'diagnostics': (
        codec.DIAGNOSTICS,
        codec.diagnostic_array(STAMP, [Entry(1, '/a/smoother: engine', 'why', {'k': 'true',
                                                                                'n': '3'},
                                             'crane 7'),
                                       Entry(0, '/a/smoother: tick rate', '', {}, '')]),
        TS.types[codec.DIAGNOSTICS](header=_header(STAMP, ''), status=[
            TS.types['diagnostic_msgs/msg/DiagnosticStatus'](
                level=1, name='/a/smoother: engine', message='why', hardware_id='crane 7',
                values=[TS.types['diagnostic_msgs/msg/KeyValue'](key='k', value='true'),
                        TS.types['diagnostic_msgs/msg/KeyValue'](key='n', value='3')]),
            TS.types['diagnostic_msgs/msg/DiagnosticStatus'](
                level=0, name='/a/smoother: tick rate', message='', hardware_id='',
                values=[])])),
}


@pytest.mark.parametrize('name', CASES)
def test_encoders_are_byte_identical_to_rosbags(name):
    msgtype, ours, theirs = CASES[name]
    assert ours == bytes(TS.serialize_cdr(theirs, msgtype))


@pytest.mark.parametrize(('frame', 'names', 'n_pos', 'n_vel'), [
    ('', [], 0, 0), ('w', ['a'], 1, 0), ('world', ['swing_x', 'bc', ''], 3, 3),
    ('abcdefg', ['x' * 5, 'yy'], 0, 2), ('', ['trolley', 'swing_x', 'swing_y', 'cable'], 4, 4)])
def test_joint_states_of_every_layout_are_byte_identical_to_rosbags(frame, names, n_pos, n_vel):
    """The cached layout (codec._joint_layout) for names and frames that pad differently, with
    and without positions or velocities, twice (the second from the cache)."""
    for k in range(2):
        pos = [0.5 * i - k for i in range(n_pos)]
        vel = [1e-3 * i + k for i in range(n_vel)]
        theirs = TS.types[codec.JOINT_STATE](
            header=_header(STAMP + k, frame), name=names, position=np.array(pos, dtype=float),
            velocity=np.array(vel, dtype=float), effort=np.array([], dtype=np.float64))
        assert codec.joint_state(STAMP + k, names, pos, vel, frame_id=frame) == bytes(
            TS.serialize_cdr(theirs, codec.JOINT_STATE))


@pytest.mark.parametrize('frame', ['', 'w', 'ab', 'abc', 'abcd', 'abcde', 'abcdef', 'abcdefg',
                                   'abcdefgh', 'base_link'])
def test_stamped_messages_of_every_frame_padding_are_byte_identical_to_rosbags(frame):
    """The cached frame layout (codec._frame_part) for frames that pad the doubles after them
    differently, twice (the second from the cache), at stamps before and after 1970."""
    for stamp in (STAMP, -STAMP - 1):
        twist = TS.types[codec.TWIST_STAMPED](header=_header(stamp, frame), twist=_twist(V))
        assert codec.twist_stamped(stamp, frame, V) == bytes(
            TS.serialize_cdr(twist, codec.TWIST_STAMPED))
        pose = TS.types[codec.POSE_STAMPED](
            header=_header(stamp, frame), pose=TS.types['geometry_msgs/msg/Pose'](
                position=TS.types['geometry_msgs/msg/Point'](x=1.0, y=-2.0, z=0.5),
                orientation=TS.types['geometry_msgs/msg/Quaternion'](x=0.1, y=0.2, z=0.3,
                                                                      w=0.9)))
        assert codec.pose_stamped(stamp, frame, [1.0, -2.0, 0.5], (0.1, 0.2, 0.3, 0.9)) == bytes(
            TS.serialize_cdr(pose, codec.POSE_STAMPED))


def _plain(msg):
    """Nested plain values of an rclpy or a rosbags message (field names are shared)."""
    if hasattr(msg, 'get_fields_and_field_types'):  # rclpy
        return {k: _plain(getattr(msg, k)) for k in msg.get_fields_and_field_types()}
    if hasattr(msg, '__dataclass_fields__'):  # rosbags
        return {k: _plain(getattr(msg, k)) for k in msg.__dataclass_fields__
                if not k.isupper() and k != '__msgtype__'}  # constants are not fields
    if isinstance(msg, list | tuple) or hasattr(msg, 'tolist'):
        return [_plain(x) for x in (msg.tolist() if hasattr(msg, 'tolist') else msg)]
    if isinstance(msg, bytes):  # rclpy gives uint8/byte fields as bytes
        return int.from_bytes(msg, 'little')
    return msg


@pytest.mark.parametrize('name', CASES)
def test_rclpy_reads_our_bytes_as_the_message_meant(name):
    """rclpy's C deserialiser accepts our bytes and finds the fields of the reference message
    (rclpy's own bytes differ only in padding it leaves unset)."""
    msgtype, ours, theirs = CASES[name]
    package, _, cls = msgtype.replace('/msg/', '.msg.').rpartition('.')
    module = __import__(package, fromlist=[cls])
    msg = deserialize_message(ours, getattr(module, cls))
    assert _plain(msg) == _plain(theirs)
    assert deserialize_message(serialize_message(msg), getattr(module, cls)) == msg


def test_decoders_read_rosbags_bytes():
    """Each reader returns the fields rosbags wrote (an independent encoder)."""
    assert codec.read_twist(bytes(TS.serialize_cdr(_twist(V), codec.TWIST))) == tuple(V)
    stamp, frame, vec = codec.read_twist_stamped(CASES['twist_stamped'][1])
    assert (stamp, frame, vec) == (STAMP, 'base_link', tuple(V))
    assert codec.read_float64(CASES['float64'][1]) == 8.125
    assert codec.read_bool(CASES['bool'][1]) is True
    assert codec.read_clock(CASES['clock'][1]) == STAMP
    js = codec.read_joint_state(CASES['joint_state'][1])
    assert js == (STAMP, ['trolley', 'swing_x', 'c'], (1.0, -0.1, 5.0), (0.5, 0.0, 0.0))
    diag = codec.read_diagnostic_array(CASES['diagnostics'][1])
    assert diag == [(1, '/a/smoother: engine', 'why', {'k': 'true', 'n': '3'}),
                    (0, '/a/smoother: tick rate', '', {})]
    imu = TS.types[codec.IMU](
        header=_header(STAMP, 'hook'),
        orientation=TS.types['geometry_msgs/msg/Quaternion'](x=0.1, y=0.2, z=0.3, w=0.9),
        orientation_covariance=np.arange(9.0), angular_velocity=_vec(0.01, -0.2, 3.0),
        angular_velocity_covariance=np.zeros(9), linear_acceleration=_vec(0.0, 0.0, 9.81),
        linear_acceleration_covariance=np.zeros(9))
    assert codec.read_imu_angular_velocity(bytes(TS.serialize_cdr(imu, codec.IMU))) == (
        STAMP, (0.01, -0.2, 3.0))


@pytest.mark.parametrize('data', [b'', b'\x00\x00\x00\x00', b'\x00\x01\x00\x00\x01'])
def test_damaged_bytes_raise_decode_errors(data):
    for reader in (codec.read_twist, codec.read_float64, codec.read_joint_state,
                   codec.read_diagnostic_array, codec.read_imu_angular_velocity):
        with pytest.raises(codec.DecodeError):
            reader(data)


def test_a_malformed_move_is_refused_whole():
    """Review findings: names ['linear.x', 'linear.y'] with one position moved linear.x and
    dropped linear.y without a word; an unknown joint became a refused move logged as linear.x.
    Both are refused whole, naming what is wrong; a good one gives one move per joint."""
    from vib_smoother_ros.messages import move_events

    def moves(names, positions, feedback=None):
        data = codec.joint_state(0, names, positions)
        return list(move_events(5, data, absolute=False, feedback=feedback or {}))

    assert moves(['linear.x', 'angular.z'], [1.0, -0.5]) == [
        (5, 'move', (0, 1.0, False)), (5, 'move', (5, -0.5, False))]
    assert moves(['trolley'], [2.0], {0: 'trolley'}) == [(5, 'move', (0, 2.0, False))]
    with pytest.raises(codec.DecodeError, match=r'2 joint\(s\) and gives 1 position'):
        moves(['linear.x', 'linear.y'], [1.0])
    with pytest.raises(codec.DecodeError, match="'bogus', neither an axis"):
        moves(['linear.x', 'bogus'], [1.0, 2.0])
    # live review: one axis named eight times made eight long plans in one tick (a 2 s stall)
    with pytest.raises(codec.DecodeError, match=r'names linear\.x more than once'):
        moves(['linear.x', 'linear.y', 'trolley'], [1.0, 2.0, 3.0], {0: 'trolley'})


def test_a_malformed_move_in_a_bag_is_counted_not_fatal():
    """Review finding (of the fix above): raising for a malformed move aborted a whole replay,
    where the node refuses the one message.  Offline it is refused and counted as the node
    counts it, its reason in the engine's last refusal, and a good move after it still runs."""
    from vib_smoother_ros.bags.io import RawMessage
    from vib_smoother_ros.engine.config import SmootherConfig
    from vib_smoother_ros.engine.driver import Driver, run_offline
    from vib_smoother_ros.messages import input_events

    s = 1_000_000_000
    bags = [RawMessage('/move_by', codec.JOINT_STATE, s, codec.joint_state(s, ['bogus'], [1.0])),
            RawMessage('/move_by', codec.JOINT_STATE, 2 * s,
                       codec.joint_state(2 * s, ['linear.x'], [0.2]))]
    driver = Driver(SmootherConfig.from_mapping({'cable_length_m': 2.0}))
    seen = []
    run_offline(driver, input_events(bags, stamped=False), start_ns=0, end_ns=20 * s,
                on_tick=lambda tick: seen.append(float(tick.command[0])))
    status = driver.engine.status()
    assert status.refused_moves == 1
    assert "'bogus'" in status.last_refusal
    assert sum(seen) * 0.01 == pytest.approx(0.2, abs=1e-6)  # the good move travelled 0.2 m
