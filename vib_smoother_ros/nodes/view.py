"""``vib-smoother view``: the live ROS topics served over the Foxglove WebSocket protocol.

A plain rclpy node (a tool, not part of the command path) finds topics once a second, subscribes
to each *raw* -- the CDR bytes as they came off DDS, never deserialised -- and logs them on a
foxglove-sdk channel whose schema is the type's ``ros2msg`` text.  The Foxglove app connects to
``ws://localhost:PORT`` and the package's layout (``share/vib_smoother_ros/foxglove/layout.json``)
shows command in against out, swing, cable length, stop distance and diagnostics live.

Subscriptions are best effort and volatile, which matches a publisher of any QoS without an
incompatible-QoS warning on either side (a viewer may drop a sample; the command path never
depends on it).  Messages are forwarded only while a client is subscribed to their channel.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rosbags.typesys import Stores, get_typestore

from vib_smoother_ros.nodes.common import ANY_QOS, absolute_topic, message_class, spin

if TYPE_CHECKING:
    from collections.abc import Sequence

DISCOVERY_PERIOD_S = 1.0
SKIPPED = frozenset({'/rosout', '/parameter_events'})


def layout_path() -> Path:
    """The Foxglove layout: in the source tree, else installed under ``share/``."""
    here = Path(__file__).resolve().parents[2] / 'foxglove' / 'layout.json'
    return here if here.is_file() else (
        Path(sys.prefix) / 'share' / 'vib_smoother_ros' / 'foxglove' / 'layout.json')


def ros2msg_schema(type_name: str) -> bytes:
    """The ``ros2msg`` schema text of a message type (``geometry_msgs/msg/Twist``), with its
    dependencies, as Foxglove and MCAP expect it; KeyError if the type is unknown."""
    text, _ = get_typestore(Stores.ROS2_JAZZY).generate_msgdef(type_name, ros_version=2)
    return text.encode()


class ViewNode(Node):
    """Bridges the selected live topics onto foxglove-sdk channels."""

    def __init__(self, topics: Sequence[str] = ()) -> None:
        super().__init__('vib_smoother_view')
        self.wanted = {absolute_topic(t) for t in topics}  # the graph lists absolute names
        self.bridged: dict[str, tuple[Any, Any]] = {}  # topic -> (subscription, channel)
        self.refused: set[str] = set()
        self.create_timer(DISCOVERY_PERIOD_S, self.discover)
        self.discover()

    def discover(self) -> None:
        """Bridge every new topic that is wanted and whose type has a schema."""
        import foxglove

        for topic, types in self.get_topic_names_and_types():
            if topic in self.bridged or topic in self.refused or topic in SKIPPED:
                continue
            if self.wanted and topic not in self.wanted:
                continue
            type_name = types[0]
            try:
                schema = foxglove.Schema(name=type_name, encoding='ros2msg',
                                         data=ros2msg_schema(type_name))
                cls = message_class(type_name)
            except LookupError:  # (a KeyError from the schema's typestore too)
                self.refused.add(topic)
                self.get_logger().warning(f'{topic}: type {type_name} is unknown here; '
                                          'not served')
                continue
            channel = foxglove.Channel(topic, message_encoding='cdr', schema=schema)
            sub = self.create_subscription(cls, topic, self._forward(channel), ANY_QOS, raw=True)
            self.bridged[topic] = (sub, channel)
            self.get_logger().info(f'serving {topic} ({type_name})')

    @staticmethod
    def _forward(channel: Any) -> Any:
        def forward(data: bytes) -> None:
            if channel.has_sinks():
                channel.log(data, log_time=time.time_ns())
        return forward


class ViewError(RuntimeError):
    """The view cannot serve (one line: why)."""


def serve(*, port: int, host: str, topics: Sequence[str] = ()) -> None:
    """Serve until Ctrl-C.

    Raises
    ------
    ViewError
        foxglove-sdk is missing, or the server cannot start (e.g. the port is taken).
    """
    try:
        import foxglove
    except ImportError:
        raise ViewError('needs foxglove-sdk (pip install "vib_smoother_ros[view]")') from None
    try:
        server = foxglove.start_server(name='vib_smoother_ros', host=host, port=port)
    except RuntimeError as err:  # FoxgloveError: e.g. the port is taken
        raise ViewError(f'cannot serve on {host}:{port}: {err}') from None
    print(f'view: serving ws://{host}:{server.port} (in Foxglove: open connection, Foxglove '
          f'WebSocket; layout {layout_path()})', flush=True)
    try:  # a Ctrl-C before spin takes the signals is the command line's (exit 130, one line)
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
        node = ViewNode(topics)
    except BaseException:
        server.stop()
        rclpy.try_shutdown()
        raise
    spin(node, on_exit=lambda _hurried: server.stop())
