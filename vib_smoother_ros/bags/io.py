"""rosbag2 directories with MCAP storage, through rosbags (pure Python, no ROS install).

Writers go to ``<out>.partial`` and are renamed at the end, so an interrupted run never leaves a
bag that looks complete.  Reading errors (missing, truncated or corrupt bags, missing topics,
unknown message types) become :class:`BagError` with one line naming the file and the problem.
"""

from __future__ import annotations

import shutil
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator, Sequence

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

TWIST = 'geometry_msgs/msg/Twist'
FLOAT64 = 'std_msgs/msg/Float64'
BOOL = 'std_msgs/msg/Bool'
JOINT_STATE = 'sensor_msgs/msg/JointState'
POSE_STAMPED = 'geometry_msgs/msg/PoseStamped'
DIAGNOSTICS = 'diagnostic_msgs/msg/DiagnosticArray'


class BagError(Exception):
    """A bag cannot be read or written as asked (one line, names the file)."""


@dataclass(frozen=True, slots=True)
class RawMessage:
    """One message as stored: topic, type name, log time [ns] and CDR bytes."""

    topic: str
    msgtype: str
    stamp_ns: int
    data: bytes


def read_messages(path: str | Path, topics: Iterable[str] | None = None) -> list[RawMessage]:
    """All messages of a bag (optionally only ``topics``), in log-time order.

    Raises
    ------
    BagError
        Missing, truncated or corrupt bag, or a requested topic that is not in it.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    try:
        with Reader(path) as reader:
            conns = list(reader.connections)
            present = {c.topic for c in conns}
            wanted = set(topics) if topics is not None else present
            missing = sorted(wanted - present)
            if missing:
                raise BagError(f'{path}: missing topic(s) {", ".join(missing)} '
                               f'(has: {", ".join(sorted(present)) or "none"})')
            sel = [c for c in conns if c.topic in wanted]
            return [RawMessage(c.topic, c.msgtype, t, bytes(raw))
                    for c, t, raw in reader.messages(connections=sel)]
    except BagError:
        raise
    except Exception as err:  # rosbags raises many kinds for damaged files
        raise BagError(f'{path}: cannot read bag ({type(err).__name__}: {err})'
                       .splitlines()[0]) from None


def decode(msg: RawMessage) -> Any:
    """Deserialise a message with the Jazzy typestore."""
    if msg.msgtype not in TYPESTORE.types:
        raise BagError(f'unknown message type {msg.msgtype} on {msg.topic}')
    try:
        return TYPESTORE.deserialize_cdr(msg.data, msg.msgtype)
    except Exception as err:  # rosbags raises several kinds for damaged payloads
        raise BagError(f'cannot decode a {msg.msgtype} on {msg.topic}: {err}') from None


def encode(obj: Any, msgtype: str) -> bytes:
    """Serialise a typestore message object to CDR bytes."""
    return bytes(TYPESTORE.serialize_cdr(obj, msgtype))


def msg_class(msgtype: str) -> Any:
    """The typestore class for a type name (``geometry_msgs/msg/Twist``)."""
    return TYPESTORE.types[msgtype]


def twist_msg(vec: Sequence[float]) -> object:
    """A typestore Twist from a 6-vector."""
    v3 = msg_class('geometry_msgs/msg/Vector3')
    return msg_class(TWIST)(linear=v3(x=float(vec[0]), y=float(vec[1]), z=float(vec[2])),
                            angular=v3(x=float(vec[3]), y=float(vec[4]), z=float(vec[5])))


def float64_msg(x: float) -> object:
    """A typestore Float64."""
    return msg_class(FLOAT64)(data=float(x))


class BagWriter:
    """Write messages by topic; connections are added on first use."""

    def __init__(self, writer: Writer) -> None:
        self._writer = writer
        self._conns: dict[str, Any] = {}
        self.count = 0

    def set_metadata(self, key: str, value: str) -> None:
        """Store a custom metadata entry (rosbag2 ``custom_data``)."""
        self._writer.set_custom_data(key, value)

    def write_raw(self, topic: str, msgtype: str, stamp_ns: int, data: bytes) -> None:
        """Write already-serialised bytes."""
        conn = self._conns.get(topic)
        if conn is None:
            conn = self._writer.add_connection(topic, msgtype, typestore=TYPESTORE)
            self._conns[topic] = conn
        self._writer.write(conn, stamp_ns, data)
        self.count += 1

    def write(self, topic: str, msgtype: str, stamp_ns: int, obj: Any) -> None:
        """Serialise and write a typestore message object."""
        self.write_raw(topic, msgtype, stamp_ns, encode(obj, msgtype))


@contextmanager
def open_writer(path: str | Path) -> Iterator[BagWriter]:
    """A bag writer that becomes ``path`` only when the block completes without error."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise BagError(f'{path}: exists and is not a bag directory')
    staging = path.with_name(f'.{path.name}.partial')  # the bag is built at staging/<name>
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    try:
        with Writer(staging / path.name, version=9, storage_plugin=StoragePlugin.MCAP) as w:
            yield BagWriter(w)
        shutil.rmtree(path, ignore_errors=True)
        (staging / path.name).rename(path)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
