"""What the nodes publish and read, as ROS-free (topic, type, stamp, CDR bytes) tuples.

smoother_node and plant_node publish exactly these messages, and offline replay writes exactly
these into its output bag, so a replayed bag and a live recording carry the same topics.  Topic
names are relative (a node's namespace applies); a bag stores them under ``/``.

smoother_node:

* ``cmd_vel_smoothed`` (geometry_msgs/Twist or TwistStamped): the command for the drive;
* ``stop_distance`` (sensor_msgs/JointState): per shaped axis (the joint names are the axis names,
  ``linear.x`` ...), ``position`` is the distance [m or rad] the drive still travels if the
  command went to zero now; with position feedback, ``stop_position`` (same type) carries the
  predicted absolute stop position under the feedback joint names;
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray).

plant_node: ``joint_states`` (sensor_msgs/JointState: joint positions in ``position``, their rates
in ``velocity``), ``cable_length`` (std_msgs/Float64) for plants with a cable and
``payload_pose`` (geometry_msgs/PoseStamped, frame ``world``) for plants with a load.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Final

from vib_smoother_ros import codec
from vib_smoother_ros.types import AXES

if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator, Mapping

    from vib_smoother_ros.bags.io import RawMessage
    from vib_smoother_ros.engine.driver import Tick
    from vib_smoother_ros.plants.base import Plant
    from vib_smoother_ros.types import FloatArray

Message = tuple[str, str, int, bytes]  # topic, type, stamp [ns], CDR bytes

OUTPUT: Final = 'cmd_vel_smoothed'
STOP_DISTANCE: Final = 'stop_distance'
STOP_POSITION: Final = 'stop_position'
DIAGNOSTICS: Final = '/diagnostics'
JOINT_STATES: Final = 'joint_states'
CABLE_LENGTH: Final = 'cable_length'
PLANT_CABLE_LENGTH: Final = '/plant/cable_length'  # an offline replay's plant (beside the input)
CABLE_LENGTH_2: Final = 'cable_length_2'
COMMAND: Final = 'cmd_vel'
ESTOP: Final = 'estop'
MOVE_BY: Final = 'move_by'
MOVE_TO: Final = 'move_to'
PAYLOAD_POSE: Final = 'payload_pose'
CLOCK_TOPIC: Final = '/clock'
INPUTS: Final = {COMMAND: 'command', CABLE_LENGTH: 'length', CABLE_LENGTH_2: 'length',
                 ESTOP: 'estop', JOINT_STATES: 'joints', MOVE_BY: 'move', MOVE_TO: 'move'}
"""smoother_node's input topics and the driver input each becomes."""
INPUT_TYPES: Final = {'length': codec.FLOAT64, 'estop': codec.BOOL, 'joints': codec.JOINT_STATE,
                      'move': codec.JOINT_STATE}
"""The message type of each input but the command (:func:`command_type`)."""


def command_type(stamped: bool) -> str:
    """The command message type (geometry_msgs/Twist, or TwistStamped with use_stamped)."""
    return codec.TWIST_STAMPED if stamped else codec.TWIST


def encode_command(stamp_ns: int, vector: FloatArray, *, stamped: bool, frame_id: str = ''
                   ) -> bytes:
    """A command for the drive (Twist, or TwistStamped stamped now)."""
    if stamped:
        return codec.twist_stamped(stamp_ns, frame_id, vector)
    return codec.twist(vector)


def decode_command(data: bytes, *, stamped: bool
                   ) -> tuple[tuple[float, ...], str, int | None]:
    """The 6-vector, frame id and stamp [ns] (None for a Twist) of a command message."""
    if stamped:
        stamp, frame, vec = codec.read_twist_stamped(data)
        return vec, frame, stamp
    return codec.read_twist(data), '', None


def tick_messages(tick: Tick, *, stamped: bool, shaped: tuple[int, ...], frame_id: str = '',
                  stop_positions: Mapping[str, float] | None = None) -> list[Message]:
    """The smoother's messages for one tick: the command, the stop distances, diagnostics.

    Stamped, the command goes out once per tick the call ran, each stamped with its slot
    (:meth:`~vib_smoother_ros.engine.driver.Tick.timed_commands`): a consumer that plays commands
    at their stamps (plant_node's ``playout_delay_s``) then gets every one at its time, however
    late the caller was.  A Twist has no time to carry, so only the latest goes out.
    """
    ns = tick.stamp_ns
    commands = tick.timed_commands() if stamped else ((ns, tick.command),)
    out = [(OUTPUT, command_type(stamped), ns,
            encode_command(slot, command, stamped=stamped, frame_id=frame_id))
           for slot, command in commands]
    out.append((STOP_DISTANCE, codec.JOINT_STATE, ns,
                codec.joint_state(ns, [AXES[i] for i in shaped],
                                  [float(tick.stop_distance[i]) for i in shaped])))
    if stop_positions:
        out.append((STOP_POSITION, codec.JOINT_STATE, ns,
                    codec.joint_state(ns, list(stop_positions), list(stop_positions.values()))))
    if tick.diagnostics:
        out.append((DIAGNOSTICS, codec.DIAGNOSTICS, ns,
                    codec.diagnostic_array(ns, tick.diagnostics)))
    return out


def plant_messages(plant: Plant, x: FloatArray, command: FloatArray, stamp_ns: int
                   ) -> list[Message]:
    """The plant's messages: joint states, cable length and payload pose (module docstring)."""
    joints = plant.joints(x, command)
    out = [(JOINT_STATES, codec.JOINT_STATE, stamp_ns,
            codec.joint_state(stamp_ns, list(joints), [p for p, _ in joints.values()],
                              [v for _, v in joints.values()]))]
    length = plant.cable_length(x)
    if length is not None:
        out.append((CABLE_LENGTH, codec.FLOAT64, stamp_ns, codec.float64(length)))
    payload = plant.payload_position(x)
    if payload is not None:
        out.append((PAYLOAD_POSE, codec.POSE_STAMPED, stamp_ns,
                    codec.pose_stamped(stamp_ns, 'world', payload)))
    return out


def joint_events(stamp_ns: int, data: bytes, *, feedback: Mapping[int, str],
                 swing_joint: str | None) -> Iterator[tuple[int, str, object]]:
    """Driver inputs from a JointState: position feedback per axis and the swing angle."""
    _, names, positions, _ = codec.read_joint_state(data)
    index = {n: i for i, n in enumerate(names)}
    for axis, joint in feedback.items():
        i = index.get(joint)
        if i is not None and i < len(positions):
            yield stamp_ns, 'position', (axis, positions[i])
    if swing_joint is not None:
        i = index.get(swing_joint)
        if i is not None and i < len(positions):
            yield stamp_ns, 'swing', positions[i]


def move_events(stamp_ns: int, data: bytes, *, absolute: bool, feedback: Mapping[int, str]
                ) -> Iterator[tuple[int, str, object]]:
    """Target moves from a ``move_by``/``move_to`` JointState: joint names are axis names
    (``linear.x``) or, for ``move_to``, the position-feedback joint names; positions are the
    displacements or targets.

    Raises
    ------
    codec.DecodeError
        For a message that is not such a JointState, whose names and positions differ in number,
        that names a joint that is neither, or one axis twice: none of its moves is made (a part
        of one would be);
        the callers refuse it whole (:meth:`~vib_smoother_ros.engine.driver.Driver.refuse_move`).
    """
    _, names, positions, _ = codec.read_joint_state(data)
    if len(names) != len(positions):
        raise codec.DecodeError(f'a move names {len(names)} joint(s) and gives {len(positions)} '
                                'position(s)')
    by_joint = {joint: axis for axis, joint in feedback.items()}
    axes = [AXES.index(n) if n in AXES else by_joint.get(n) for n in names]
    if None in axes:
        bad = names[axes.index(None)]
        raise codec.DecodeError(f'a move names {bad!r}, neither an axis ({", ".join(AXES)}) nor a '
                                'position-feedback joint')
    twice = sorted({AXES[a] for a in axes if axes.count(a) > 1})  # type: ignore[index]
    if twice:  # each would replace the last, and each is planned inside one tick
        raise codec.DecodeError(f'a move names {", ".join(twice)} more than once')
    for axis, value in zip(axes, positions, strict=True):
        yield stamp_ns, 'move', (axis, value, absolute)


def input_events(messages: Iterable[RawMessage], *, stamped: bool,
                 feedback: Mapping[int, str] | None = None, swing_joint: str | None = None,
                 measurements: bool = True) -> Iterator[tuple[int, str, object]]:
    """Driver inputs from recorded messages of smoother_node's input topics (the bag's
    ``/cmd_vel``, ``/cable_length`` ...), in their order; other topics are skipped, and so are the
    measurements (lengths, joint states) when ``measurements`` is false (a plant provides them).

    Raises
    ------
    codec.DecodeError
        For a message that does not decode or is not of its topic's type (the caller names
        the bag).
    """
    feedback = dict(feedback or {})
    types = {**INPUT_TYPES, 'command': command_type(stamped)}
    for m in messages:
        topic = m.topic.lstrip('/')
        kind = INPUTS.get(topic)
        if kind is not None and m.msgtype != types[kind]:
            raise codec.DecodeError(f'{m.topic} has type {m.msgtype}, not {types[kind]}')
        if kind == 'command':
            yield m.stamp_ns, kind, decode_command(m.data, stamped=stamped)[0]
        elif kind == 'length' and measurements:
            yield m.stamp_ns, kind, (codec.read_float64(m.data), int(topic.endswith('_2')))
        elif kind == 'estop':
            yield m.stamp_ns, kind, codec.read_bool(m.data)
        elif kind == 'joints' and measurements and (feedback or swing_joint):
            yield from joint_events(m.stamp_ns, m.data, feedback=feedback,
                                    swing_joint=swing_joint)
        elif kind == 'move':
            try:  # decoded whole first: a malformed move is refused, as the node refuses it
                yield from list(move_events(m.stamp_ns, m.data, absolute=topic == 'move_to',
                                            feedback=feedback))
            except codec.DecodeError as err:
                yield m.stamp_ns, 'refused_move', f'{topic}: {err}'
