"""The one set of converters: the messages this package sends and reads, to and from CDR bytes.

ROS 2 serialises messages as little-endian CDR behind a 4-byte encapsulation header; rclpy
publishes and receives those bytes (``publish(bytes)``, ``raw=True`` subscriptions) and rosbag2
stores them, so one ROS-free codec serves smoother_node, plant_node, the player, offline replay,
the reports and the live view alike, and a test checks it byte for byte against rosbags' and
rclpy's own serialisers.  Primitives are aligned to their size (at most 8) from the start of the
payload; strings are a uint32 length including the terminating NUL, then the bytes and the NUL.

Supported: geometry_msgs/Twist, TwistStamped, PoseStamped; std_msgs/Float64, Bool;
sensor_msgs/JointState; diagnostic_msgs/DiagnosticArray; rosgraph_msgs/Clock; and reading
the angular velocity of sensor_msgs/Imu.
"""

from __future__ import annotations

import struct
from functools import lru_cache
from typing import TYPE_CHECKING, Final

from vib_smoother_ros.types import NS_PER_S

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Sequence

    from vib_smoother_ros.engine.diagnostics import Entry

TWIST: Final = 'geometry_msgs/msg/Twist'
TWIST_STAMPED: Final = 'geometry_msgs/msg/TwistStamped'
POSE_STAMPED: Final = 'geometry_msgs/msg/PoseStamped'
FLOAT64: Final = 'std_msgs/msg/Float64'
BOOL: Final = 'std_msgs/msg/Bool'
JOINT_STATE: Final = 'sensor_msgs/msg/JointState'
DIAGNOSTICS: Final = 'diagnostic_msgs/msg/DiagnosticArray'
CLOCK: Final = 'rosgraph_msgs/msg/Clock'
IMU: Final = 'sensor_msgs/msg/Imu'

_HEADER: Final = b'\x00\x01\x00\x00'  # CDR little endian
_TWIST = struct.Struct('<4x6d')
_FLOAT64 = struct.Struct('<4xd')
_SIX = struct.Struct('<6d')
_POSE = struct.Struct('<7d')
_ONE = struct.Struct('<d')
_STAMP = struct.Struct('<iI')


class DecodeError(ValueError):
    """Bytes that are not a valid message of the expected type."""


class _Out:
    """A CDR payload under construction."""

    __slots__ = ('buf',)

    def __init__(self) -> None:
        self.buf = bytearray(_HEADER)

    def align(self, n: int) -> None:
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += b'\x00' * pad

    def u8(self, v: int) -> None:
        self.buf.append(v)

    def u32(self, v: int) -> None:
        self.align(4)
        self.buf += struct.pack('<I', v)

    def i32(self, v: int) -> None:
        self.align(4)
        self.buf += struct.pack('<i', v)

    def f64s(self, values: Iterable[float]) -> None:
        vals = list(values)
        if vals:
            self.align(8)
            self.buf += struct.pack(f'<{len(vals)}d', *vals)

    def string(self, s: str) -> None:
        data = s.encode()
        self.u32(len(data) + 1)
        self.buf += data + b'\x00'

    def header(self, stamp_ns: int, frame_id: str) -> None:
        sec, nsec = divmod(int(stamp_ns), NS_PER_S)
        self.i32(sec)
        self.u32(nsec)
        self.string(frame_id)

    def seq_f64(self, values: Sequence[float]) -> None:
        self.u32(len(values))
        self.f64s(values)


class _In:
    """Reading a CDR payload."""

    __slots__ = ('data', 'pos')

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[1] != 1:
            raise DecodeError('not little-endian CDR')
        self.data = data
        self.pos = 4

    def _take(self, fmt: str, size: int, align: int) -> tuple[object, ...]:
        self.pos += -(self.pos - 4) % align
        end = self.pos + size
        if end > len(self.data):
            raise DecodeError('truncated message')
        out = struct.unpack_from(fmt, self.data, self.pos)
        self.pos = end
        return out

    def u8(self) -> int:
        return int(self._take('<B', 1, 1)[0])  # type: ignore[call-overload]

    def u32(self) -> int:
        return int(self._take('<I', 4, 4)[0])  # type: ignore[call-overload]

    def i32(self) -> int:
        return int(self._take('<i', 4, 4)[0])  # type: ignore[call-overload]

    def f64s(self, n: int) -> tuple[float, ...]:
        if n == 0:
            return ()
        return self._take(f'<{n}d', 8 * n, 8)  # type: ignore[return-value]

    def string(self) -> str:
        n = self.u32()
        if n == 0 or self.pos + n > len(self.data):
            raise DecodeError('bad string')
        s = self.data[self.pos:self.pos + n - 1].decode(errors='replace')
        self.pos += n
        return s

    def header(self) -> tuple[int, str]:
        sec = self.i32()
        nsec = self.u32()
        return sec * NS_PER_S + nsec, self.string()

    def seq_f64(self) -> tuple[float, ...]:
        n = self.u32()
        if n > len(self.data):
            raise DecodeError('bad sequence length')
        return self.f64s(n)


# ------------------------------------------------------------------------- encoders
def twist(vector: Sequence[float]) -> bytes:
    """geometry_msgs/Twist from a 6-vector (linear x y z, angular x y z)."""
    return _HEADER + _SIX.pack(*map(float, vector))


def twist_stamped(stamp_ns: int, frame_id: str, vector: Sequence[float]) -> bytes:
    """geometry_msgs/TwistStamped."""
    return _stamped(stamp_ns, frame_id) + _SIX.pack(*map(float, vector))


def _stamped(stamp_ns: int, frame_id: str) -> bytes:
    """The CDR header, std_msgs/Header and padding of a message whose header is followed by
    doubles only (TwistStamped, PoseStamped): the stamp and the frame's constant bytes
    (:func:`_frame_part`)."""
    sec, nsec = divmod(int(stamp_ns), NS_PER_S)
    return _HEADER + _STAMP.pack(sec, nsec) + _frame_part(frame_id)


@lru_cache(maxsize=16)
def _frame_part(frame_id: str) -> bytes:
    """A header's frame id laid out by :class:`_Out`'s rules, padded for the doubles after it."""
    out = _Out()
    out.header(0, frame_id)
    out.align(8)
    return bytes(out.buf[len(_HEADER) + _STAMP.size:])


def float64(value: float) -> bytes:
    """std_msgs/Float64."""
    return _HEADER + _ONE.pack(float(value))


def boolean(value: bool) -> bytes:
    """std_msgs/Bool."""
    return _HEADER + (b'\x01' if value else b'\x00')


def clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    sec, nsec = divmod(int(stamp_ns), NS_PER_S)
    return _HEADER + struct.pack('<iI', sec, nsec)


def joint_state(stamp_ns: int, names: Sequence[str], positions: Sequence[float],
                velocities: Sequence[float] = (), frame_id: str = '') -> bytes:
    """sensor_msgs/JointState (no efforts).  A plant publishes the same names every tick, so
    the constant bytes are laid out once per (frame, names, lengths): a message is then its
    stamp and two packs of doubles between them."""
    sec, nsec = divmod(int(stamp_ns), NS_PER_S)
    names_part, pos, vel_count, vel, tail = _joint_layout(frame_id, tuple(names),
                                                          len(positions), len(velocities))
    return b''.join((_HEADER, _STAMP.pack(sec, nsec), names_part, pos.pack(*positions),
                     vel_count, vel.pack(*velocities), tail))


@lru_cache(maxsize=64)
def _joint_layout(frame_id: str, names: tuple[str, ...], n_pos: int, n_vel: int
                  ) -> tuple[bytes, struct.Struct, bytes, struct.Struct, bytes]:
    """A JointState's constant bytes, laid out by :class:`_Out`'s alignment rules: after the
    stamp, the frame, names and position count (padded); between the arrays, the velocity count
    (padded); after them, the empty efforts."""
    out = _Out()
    out.header(0, frame_id)
    out.u32(len(names))
    for n in names:
        out.string(n)
    parts: list[bytes] = []
    mark = len(_HEADER) + _STAMP.size
    for count in (n_pos, n_vel):
        out.seq_f64([0.0] * count)
        parts.append(bytes(out.buf[mark:len(out.buf) - 8 * count]))
        mark = len(out.buf)
    out.u32(0)
    return (parts[0], struct.Struct(f'<{n_pos}d'), parts[1], struct.Struct(f'<{n_vel}d'),
            bytes(out.buf[mark:]))


def pose_stamped(stamp_ns: int, frame_id: str, position: Sequence[float],
                 orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0)) -> bytes:
    """geometry_msgs/PoseStamped (orientation as x y z w)."""
    return _stamped(stamp_ns, frame_id) + _POSE.pack(*map(float, position),
                                                     *map(float, orientation))


def diagnostic_array(stamp_ns: int, entries: Iterable[Entry]) -> bytes:
    """diagnostic_msgs/DiagnosticArray from the engine's entries."""
    items = list(entries)
    out = _Out()
    out.header(stamp_ns, '')
    out.u32(len(items))
    for e in items:
        out.u8(e.level)
        out.string(e.name)
        out.string(e.message)
        out.string(e.hardware_id)
        out.u32(len(e.values))
        for k, v in e.values.items():
            out.string(k)
            out.string(v)
    return bytes(out.buf)


# ------------------------------------------------------------------------- decoders
def read_twist(data: bytes) -> tuple[float, ...]:
    """The 6-vector of a geometry_msgs/Twist."""
    if len(data) < _TWIST.size or data[1] != 1:
        raise DecodeError('not a geometry_msgs/Twist')
    return _TWIST.unpack_from(data)


def read_twist_stamped(data: bytes) -> tuple[int, str, tuple[float, ...]]:
    """Stamp [ns], frame id and 6-vector of a geometry_msgs/TwistStamped."""
    r = _In(data)
    stamp, frame = r.header()
    return stamp, frame, r.f64s(6)


def twist_reader(msgtype: str | None) -> Callable[[bytes], tuple[float, ...]]:
    """The reader of the 6-vector on a Twist or a TwistStamped topic, by the topic's type."""
    if msgtype == TWIST_STAMPED:
        return lambda data: read_twist_stamped(data)[2]
    return read_twist


def read_float64(data: bytes) -> float:
    """The value of a std_msgs/Float64."""
    if len(data) < _FLOAT64.size or data[1] != 1:
        raise DecodeError('not a std_msgs/Float64')
    return float(_FLOAT64.unpack_from(data)[0])


def read_bool(data: bytes) -> bool:
    """The value of a std_msgs/Bool."""
    if len(data) < 5 or data[1] != 1:
        raise DecodeError('not a std_msgs/Bool')
    return data[4] != 0


def read_joint_state(data: bytes) -> tuple[int, list[str], tuple[float, ...], tuple[float, ...]]:
    """Stamp [ns], names, positions and velocities of a sensor_msgs/JointState."""
    r = _In(data)
    stamp, _ = r.header()
    n = r.u32()
    if n > len(data):
        raise DecodeError('bad JointState name count')
    names = [r.string() for _ in range(n)]
    return stamp, names, r.seq_f64(), r.seq_f64()


def read_imu_angular_velocity(data: bytes) -> tuple[int, tuple[float, float, float]]:
    """Stamp [ns] and angular velocity (x, y, z) [rad/s] of a sensor_msgs/Imu."""
    r = _In(data)
    stamp, _ = r.header()
    r.f64s(4 + 9)  # orientation and its covariance
    wx, wy, wz = r.f64s(3)
    return stamp, (wx, wy, wz)


def joint_state_positions_offset(data: bytes) -> int:
    """Byte offset of the first position of a sensor_msgs/JointState (after its count and
    alignment), for readers that pick one joint from many messages of the same layout."""
    r = _In(data)
    r.header()
    for _ in range(r.u32()):
        r.string()
    r.u32()
    r.pos += -(r.pos - 4) % 8
    return r.pos


def read_clock(data: bytes) -> int:
    """The time of a rosgraph_msgs/Clock [ns]."""
    r = _In(data)
    return r.i32() * NS_PER_S + r.u32()


def read_diagnostic_array(data: bytes) -> list[tuple[int, str, str, dict[str, str]]]:
    """(level, name, message, values) of each status of a diagnostic_msgs/DiagnosticArray."""
    r = _In(data)
    r.header()
    out = []
    for _ in range(r.u32()):
        level = r.u8()
        name, message = r.string(), r.string()
        r.string()  # hardware_id
        values = {}
        for _ in range(r.u32()):
            k = r.string()
            values[k] = r.string()
        out.append((level, name, message, values))
    return out
