"""Live bag playback and recording over real DDS, with every message counted.

Messages are published as the bag's raw CDR bytes (rosbags and rclpy serialise identically),
paced at bag timing divided by ``rate``.  Nothing is lost silently:

* every played topic is also subscribed by the player itself (reliable, keep-all), so the count
  published is checked against the count that came back through DDS;
* recorded topics use reliable keep-all subscriptions with a ``message_lost`` event handler;
* the recorder's write count is checked against its receive count.

A run that lost anything says so (``PlayResult.lossless`` is False; the CLI exits 2).
"""

from __future__ import annotations

import importlib
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from vib_smoother_ros.bags.io import BagError, open_writer, read_messages

KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
DISCOVERY_TIMEOUT_S = 10.0
DRAIN_S = 1.0


def _absolute(topic: str) -> str:
    """Topic names as the bag stores them: absolute."""
    return topic if topic.startswith('/') else '/' + topic


def ros_type(name: str) -> Any:
    """The rclpy message class for ``pkg/msg/Type``."""
    pkg, _, cls = name.split('/')
    try:
        return getattr(importlib.import_module(f'{pkg}.msg'), cls)
    except (ImportError, AttributeError):
        raise BagError(f'unknown message type {name}') from None


@dataclass(slots=True)
class PlayResult:
    """Counts of a playback run."""

    published: dict[str, int] = field(default_factory=dict)
    echoed: dict[str, int] = field(default_factory=dict)
    recorded: dict[str, int] = field(default_factory=dict)
    lost: int = 0
    written: int = 0
    seconds: float = 0.0

    @property
    def lossless(self) -> bool:
        """Every published message came back, nothing was reported lost, all were written."""
        return (all(self.echoed.get(t, 0) == n for t, n in self.published.items())
                and self.lost == 0 and self.written == sum(self.recorded.values()))

    def describe(self) -> str:
        """One line of counts."""
        pub = ', '.join(f'{t} {n}/{self.echoed.get(t, 0)}' for t, n in self.published.items())
        rec = ', '.join(f'{t} {n}' for t, n in self.recorded.items()) or 'nothing'
        return (f'played (published/echoed) {pub}; recorded {rec}; lost {self.lost}; written '
                f'{self.written}; {self.seconds:.1f} s; '
                f'{"lossless" if self.lossless else "LOSS DETECTED"}')


class _Player(Node):
    def __init__(self, context: Any, result: PlayResult) -> None:
        super().__init__('vib_smoother_player', context=context)
        self.result = result
        self.buffer: list[tuple[str, str, int, bytes]] = []

    def echo(self, topic: str, cls: Any) -> None:
        def count(_raw: bytes, topic: str = topic) -> None:
            self.result.echoed[topic] = self.result.echoed.get(topic, 0) + 1
        self.create_subscription(cls, topic, count, KEEP_ALL, raw=True)

    def record(self, topic: str, type_name: str) -> None:
        def keep(raw: bytes, topic: str = topic) -> None:
            self.result.recorded[topic] = self.result.recorded.get(topic, 0) + 1
            self.buffer.append((topic, type_name, self.get_clock().now().nanoseconds, raw))

        def lost(info: Any) -> None:
            self.result.lost += int(info.total_count_change)
        self.create_subscription(ros_type(type_name), topic, keep, KEEP_ALL, raw=True,
                                 event_callbacks=SubscriptionEventCallbacks(message_lost=lost))


def _spin_until(executor: SingleThreadedExecutor, deadline: float) -> None:
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=max(0.0, min(0.005, deadline - time.monotonic())))


def play(bag: str | Path, *, rate: float = 1.0, clock: bool = False,
         record: str | Path | None = None, record_topics: list[str] | None = None,
         play_topics: list[str] | None = None, remap: dict[str, str] | None = None,
         domain_id: int | None = None) -> PlayResult:
    """Publish ``bag`` live; record ``record_topics`` to ``record`` (a new bag).

    Raises
    ------
    BagError
        Unreadable bag, unknown message type, or a recorded topic that never appears.
    """
    play_topics = [_absolute(t) for t in play_topics] if play_topics is not None else None
    record_topics = [_absolute(t) for t in record_topics or []]
    msgs = read_messages(bag, play_topics)
    if not msgs:
        raise BagError(f'{bag}: nothing to play')
    remap = {_absolute(k): _absolute(v) for k, v in (remap or {}).items()}
    result = PlayResult()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = _Player(ctx, result)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    try:
        pubs: dict[str, Any] = {}
        for m in msgs:
            out = remap.get(m.topic, m.topic)
            if out not in pubs:
                cls = ros_type(m.msgtype)
                pubs[out] = node.create_publisher(cls, out, KEEP_ALL)
                node.echo(out, cls)
                result.published[out] = 0
        clock_pub = node.create_publisher(Clock, '/clock', 10) if clock else None
        _wait_for_graph(node, executor, pubs, record_topics)
        t0 = msgs[0].stamp_ns
        start = time.monotonic()
        for m in msgs:
            _spin_until(executor, start + (m.stamp_ns - t0) / 1e9 / rate)
            out = remap.get(m.topic, m.topic)
            pubs[out].publish(m.data)
            result.published[out] += 1
            if clock_pub is not None:
                c = Clock()
                c.clock.sec, c.clock.nanosec = divmod(m.stamp_ns, 1_000_000_000)
                clock_pub.publish(c)
        _drain(executor, result)
        result.seconds = time.monotonic() - start
        if record is not None:
            with open_writer(record) as w:
                w.set_metadata('vib_smoother.recorded_from', str(bag))
                for topic, type_name, stamp, raw in node.buffer:
                    w.write_raw(topic, type_name, stamp, bytes(raw))
                result.written = w.count
            _copy_mcap(Path(record))
    finally:
        executor.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
    return result


def _wait_for_graph(node: _Player, executor: SingleThreadedExecutor, pubs: dict[str, Any],
                    record_topics: list[str]) -> None:
    """Wait (with a timeout) until recorded topics exist and played ones have a subscriber."""
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    pending = set(record_topics)
    while time.monotonic() < deadline:
        types = dict(node.get_topic_names_and_types())
        for t in list(pending):
            if t in types and (t in pubs or node.count_publishers(t) > 0):
                node.record(t, types[t][0])
                pending.discard(t)
        others = all(p.get_subscription_count() > 1 for p in pubs.values())
        if not pending and others:
            break
        executor.spin_once(timeout_sec=0.05)
    if pending:
        raise BagError(f'topic(s) never appeared: {", ".join(sorted(pending))}')
    lonely = [t for t, p in pubs.items() if p.get_subscription_count() <= 1]
    if lonely:
        print(f'play: warning: nothing but the player listens to {", ".join(lonely)}',
              file=sys.stderr)
    # give the fresh recorder subscriptions time to match their publishers
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    subs = [s for s in node.subscriptions if s.topic_name in set(record_topics)]
    while time.monotonic() < deadline and not all(s.get_publisher_count() > 0 for s in subs):
        executor.spin_once(timeout_sec=0.05)


def _drain(executor: SingleThreadedExecutor, result: PlayResult) -> None:
    """Keep recording for ``DRAIN_S``, then wait (bounded) for the last echoes to come back."""
    _spin_until(executor, time.monotonic() + DRAIN_S)
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    while time.monotonic() < deadline and any(
            result.echoed.get(t, 0) < n for t, n in result.published.items()):
        executor.spin_once(timeout_sec=0.01)


def _copy_mcap(bag_dir: Path) -> None:
    """Also leave ``<bag_dir>.mcap``, a single MCAP file for Foxglove and mcap tools."""
    files = sorted(bag_dir.glob('*.mcap'))
    if files:
        shutil.copyfile(files[0], bag_dir.with_suffix('.mcap'))
