"""Live bag playback and recording over real DDS, with every message counted.

Messages are published as the bag's raw CDR bytes (rosbags and rclpy serialise identically),
read from the bag as a stream and paced at bag timing divided by ``rate``.  Nothing is lost
silently:

* every played topic is also subscribed by the player itself (reliable, keep-all), so the count
  published is checked against the count that came back through DDS;
* recorded topics use reliable keep-all subscriptions with a ``message_lost`` event handler, and
  each message is written as it arrives;
* the recorder's write count is checked against its receive count.

SIGINT or SIGTERM stops the playback and closes the recording as a valid bag of everything
received so far (``PlayResult.interrupted``); a second signal ends the run at once
(KeyboardInterrupt: exit 130; a recording not yet closed is discarded with its staging folder).
A recorded topic whose publishers offer no QoS the recorder can match (a best-effort publisher)
is not recorded silently: the run is not lossless.
"""

from __future__ import annotations

import shutil
import signal
import sys
import time
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from vib_smoother_ros import codec, messages
from vib_smoother_ros.bags.io import (
    BagError,
    BagWriter,
    bag_topics,
    check_output,
    iter_messages,
    open_writer,
    staged,
)
from vib_smoother_ros.nodes.common import absolute_topic, message_class

KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
DISCOVERY_TIMEOUT_S = 10.0
DRAIN_S = 1.0


def ros_type(name: str) -> Any:
    """The rclpy message class for ``pkg/msg/Type`` (BagError naming an unknown one)."""
    try:
        return message_class(name)
    except LookupError as err:
        raise BagError(str(err)) from None


def mcap_copy(record: str | Path) -> Path:
    """The single-file copy of a recording: ``OUT_BAG.mcap`` beside the folder ``OUT_BAG``."""
    return Path(f'{record}.mcap')


@dataclass(slots=True)
class PlayResult:
    """Counts of a playback run."""

    published: dict[str, int] = field(default_factory=dict)
    echoed: dict[str, int] = field(default_factory=dict)
    recorded: dict[str, int] = field(default_factory=dict)
    unmatched: set[str] = field(default_factory=set)  # recorded topics no publisher could serve
    lost: int = 0
    written: int = 0
    seconds: float = 0.0
    interrupted: bool = False

    @property
    def lossless(self) -> bool:
        """Every published message came back, nothing was reported lost, all were written."""
        return (all(self.echoed.get(t, 0) == n for t, n in self.published.items())
                and self.lost == 0 and self.written == sum(self.recorded.values())
                and not self.unmatched)

    def describe(self) -> str:
        """One line of counts."""
        pub = ', '.join(f'{t} {n}/{self.echoed.get(t, 0)}' for t, n in self.published.items())
        rec = ', '.join(f'{t} {n}' for t, n in self.recorded.items()) or 'nothing'
        verdict = ('interrupted' if self.interrupted else
                   'lossless' if self.lossless else 'LOSS DETECTED')
        unmatched = ('; a publisher with incompatible QoS, its messages not recorded, on '
                     f'{", ".join(sorted(self.unmatched))}' if self.unmatched else '')
        return (f'played (published/echoed) {pub}; recorded {rec}; lost {self.lost}; written '
                f'{self.written}{unmatched}; {self.seconds:.1f} s; {verdict}')


class _Player(Node):
    def __init__(self, context: Any, result: PlayResult, writer: BagWriter | None) -> None:
        super().__init__('vib_smoother_player', context=context)
        self.result = result
        self.writer = writer

    def echo(self, topic: str, cls: Any) -> None:
        def count(_raw: bytes, topic: str = topic) -> None:
            self.result.echoed[topic] = self.result.echoed.get(topic, 0) + 1
        self.create_subscription(cls, topic, count, KEEP_ALL, raw=True)

    def record(self, topic: str, type_name: str) -> None:
        def keep(raw: bytes, topic: str = topic) -> None:
            self.result.recorded[topic] = self.result.recorded.get(topic, 0) + 1
            if self.writer is not None:
                self.writer.write(topic, type_name, self.get_clock().now().nanoseconds,
                                  bytes(raw))
                self.result.written = self.writer.count

        def lost(info: Any) -> None:
            self.result.lost += int(info.total_count_change)

        def unmatched(_info: Any) -> None:
            self.result.unmatched.add(topic)
        self.create_subscription(ros_type(type_name), topic, keep, KEEP_ALL, raw=True,
                                 event_callbacks=SubscriptionEventCallbacks(
                                     message_lost=lost, incompatible_qos=unmatched))


def _spin_until(executor: SingleThreadedExecutor, deadline: float, stop: list[int]) -> None:
    while time.monotonic() < deadline and not stop:
        executor.spin_once(timeout_sec=max(0.0, min(0.005, deadline - time.monotonic())))


def play(bag: str | Path, *, rate: float = 1.0, clock: bool = False,
         record: str | Path | None = None, record_topics: list[str] | None = None,
         play_topics: list[str] | None = None, remap: dict[str, str] | None = None,
         domain_id: int | None = None, overwrite: bool = False,
         discovery_timeout_s: float = DISCOVERY_TIMEOUT_S) -> PlayResult:
    """Publish ``bag`` live; record ``record_topics`` to ``record`` (a new bag), waiting up to
    ``discovery_timeout_s`` for them to appear.

    Raises
    ------
    BagError
        Unreadable bag, unknown message type, a recorded topic that never appears, or a
        recording that may not be written.
    """
    types = bag_topics(bag)
    wanted = ([absolute_topic(t) for t in play_topics] if play_topics is not None
              else list(types))
    missing = [t for t in wanted if t not in types]
    if missing or not wanted:
        raise BagError(f'{bag}: nothing to play' if not wanted else
                       f'{bag}: missing topic(s) {", ".join(missing)}')
    record_topics = [absolute_topic(t) for t in record_topics or []]
    if record is not None:  # refuse early: the bag and its single-file copy
        check_output(record, overwrite=overwrite, inputs=[bag])
        check_output(mcap_copy(record), overwrite=overwrite, inputs=[bag], kind='file')
    remap = {absolute_topic(k): absolute_topic(v) for k, v in (remap or {}).items()}
    outs = [remap.get(t, t) for t in wanted]
    doubled = sorted({t for t in outs if outs.count(t) > 1})
    if doubled:  # two streams on one name: neither could be counted (nor typed) apart
        raise BagError(f'--remap: {", ".join(doubled)} would carry two played topics; remap one '
                       'of them elsewhere, or leave it out with --play-topics')
    result = PlayResult()
    stop: list[int] = []

    def on_signal(sig: int, _frame: Any) -> None:
        stop.append(sig)
        if len(stop) > 1:  # unwinds through the writer: its staging folder goes
            raise KeyboardInterrupt
    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx, domain_id=domain_id)  # not sys.argv: --remap A:=B is ours
    try:
        with ExitStack() as stack:
            writer = (stack.enter_context(open_writer(record, overwrite=overwrite,
                                                      inputs=[bag]))
                      if record is not None else None)
            if writer is not None:
                writer.set_metadata('vib_smoother.recorded_from', str(bag))
            node = _Player(ctx, result, writer)
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(node)
            stack.callback(node.destroy_node)
            stack.callback(executor.shutdown)
            pubs: dict[str, Any] = {}
            for topic in wanted:
                out = remap.get(topic, topic)
                cls = ros_type(types[topic])
                pubs[topic] = node.create_publisher(cls, out, KEEP_ALL)
                node.echo(out, cls)
                result.published[out] = 0
            clock_pub = node.create_publisher(Clock, messages.CLOCK_TOPIC, 10) if clock else None
            _wait_for_graph(node, executor, pubs, record_topics, stop, discovery_timeout_s)
            start = time.monotonic()
            t0: int | None = None
            for m in iter_messages(bag, wanted):
                if stop:
                    break
                t0 = m.stamp_ns if t0 is None else t0
                _spin_until(executor, start + (m.stamp_ns - t0) / 1e9 / rate, stop)
                if stop:
                    break
                pubs[m.topic].publish(m.data)
                result.published[remap.get(m.topic, m.topic)] += 1
                if clock_pub is not None:
                    clock_pub.publish(codec.clock(m.stamp_ns))
            _drain(executor, result, stop)
            result.seconds = time.monotonic() - start
            result.interrupted = bool(stop)
        if record is not None:
            _copy_mcap(Path(record), overwrite=overwrite, inputs=[bag])
    finally:
        ctx.try_shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
    return result


def _wait_for_graph(node: _Player, executor: SingleThreadedExecutor, pubs: dict[str, Any],
                    record_topics: list[str], stop: list[int], timeout_s: float) -> None:
    """Wait (``timeout_s`` at most) until recorded topics exist and played ones have a
    subscriber."""
    deadline = time.monotonic() + timeout_s
    pending = set(record_topics)
    while time.monotonic() < deadline and not stop:
        types = dict(node.get_topic_names_and_types())
        for t in list(pending):
            if t in types and (t in pubs or node.count_publishers(t) > 0):
                node.record(t, types[t][0])
                pending.discard(t)
        others = all(p.get_subscription_count() > 1 for p in pubs.values())
        if not pending and others:
            break
        executor.spin_once(timeout_sec=0.05)
    if pending and not stop:
        raise BagError(f'topic(s) never appeared: {", ".join(sorted(pending))}')
    lonely = [t for t, p in pubs.items() if p.get_subscription_count() <= 1]
    if lonely:
        print(f'play: warning: nothing but the player listens to {", ".join(lonely)}',
              file=sys.stderr)
    # give the fresh recorder subscriptions time to match their publishers
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    subs = [s for s in node.subscriptions if s.topic_name in set(record_topics)]
    while time.monotonic() < deadline and not stop and not all(
            s.get_publisher_count() > 0 or s.topic_name in node.result.unmatched for s in subs):
        executor.spin_once(timeout_sec=0.05)


def _drain(executor: SingleThreadedExecutor, result: PlayResult, stop: list[int]) -> None:
    """Keep recording for ``DRAIN_S``, then wait (bounded) for the last echoes to come back."""
    _spin_until(executor, time.monotonic() + DRAIN_S, stop)
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    while time.monotonic() < deadline and not stop and any(
            result.echoed.get(t, 0) < n for t, n in result.published.items()):
        executor.spin_once(timeout_sec=0.01)


def _copy_mcap(bag_dir: Path, *, overwrite: bool, inputs: list[str | Path]) -> None:
    """Also leave ``<bag_dir>.mcap`` (:func:`mcap_copy`), one MCAP file for Foxglove and mcap
    tools."""
    files = sorted(bag_dir.glob('*.mcap'))
    if files:
        with staged(mcap_copy(bag_dir), overwrite=overwrite, inputs=inputs) as tmp:
            shutil.copyfile(files[0], tmp)
