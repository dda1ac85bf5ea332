"""What the nodes, the player and the view share: QoS, parameter declaration from the tables,
start-up errors, spinning and shutdown."""

from __future__ import annotations

import importlib
import signal
import sys
from typing import TYPE_CHECKING, Any, Final, TypeVar

import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from rclpy.signals import SignalHandlerOptions

from vib_smoother_ros.engine.config import ConfigError
from vib_smoother_ros.params import ParamError
from vib_smoother_ros.params_file import ParamsFileError, load, read, ros_args

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from rclpy.node import Node
    from rclpy.subscription import Subscription

    from vib_smoother_ros.params import ParamSpec, Value

N = TypeVar('N', bound='Node')
COMMAND_QOS: Final = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
SENSOR_QOS: Final = qos_profile_sensor_data
ANY_QOS: Final = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                            durability=DurabilityPolicy.VOLATILE)
"""Matches publishers of any reliability and durability (no latched sample, no warning)."""


def _type_of(value: Value) -> int:
    if isinstance(value, bool):
        return ParameterType.PARAMETER_BOOL
    if isinstance(value, int):
        return ParameterType.PARAMETER_INTEGER
    if isinstance(value, float):
        return ParameterType.PARAMETER_DOUBLE
    if isinstance(value, str):
        return ParameterType.PARAMETER_STRING
    return (ParameterType.PARAMETER_DOUBLE_ARRAY if value and isinstance(value[0], float)
            else ParameterType.PARAMETER_STRING_ARRAY)


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """A descriptor with description, unit, type, range (scalars) and read-only flag."""
    text = spec.description + (f' (one of: {spec.choice_list})' if spec.choices else '')
    d = ParameterDescriptor(description=text, read_only=spec.read_only,
                            type=_type_of(spec.default))
    if spec.lo is not None and isinstance(spec.default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi), step=0.0)]
    elif spec.lo is not None and isinstance(spec.default, int) and not isinstance(
            spec.default, bool):
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    return d


def to_ros(spec: ParamSpec, value: Value) -> Parameter:
    """A typed rclpy Parameter for a value of the table (tuples as lists, empty arrays typed)."""
    kind = Parameter.Type(_type_of(spec.default))
    return Parameter(spec.name, kind, list(value) if isinstance(value, tuple) else value)


def plain(value: object) -> Value:
    """A parameter value as the tables hold it (arrays as tuples)."""
    if isinstance(value, list | tuple) or hasattr(value, 'tolist'):
        return tuple(value)  # type: ignore[arg-type]
    return value  # type: ignore[return-value]


def load_node_parameters(node: Node, specs: Iterable[ParamSpec], argv: list[str], *,
                         extra_known: Iterable[str] = ()) -> dict[str, Value]:
    """Declare every spec with the values of the node's own params files and ``-p`` overrides,
    read by the package's one loader (:mod:`vib_smoother_ros.params_file`), and return them.

    rclpy reads the same files itself; its overrides are ignored here, so an integer given for a
    float is accepted and an unknown name in the node's section is refused (ParamsFileError).
    """
    specs = tuple(specs)
    files, overrides = ros_args(argv)
    loaded = load(files, specs, node=node.get_name(), namespace=node.get_namespace(),
                  overrides=overrides, extra_known=extra_known)
    for w in loaded.warnings:
        node.get_logger().warning(w)
    sim = loaded.values.get('use_sim_time')  # rcl matches sections by rules of its own (a bare
    if sim is not None:  # name only in the root namespace): this loader's rules decide for all
        if not isinstance(sim, bool):
            raise ParamsFileError(f'use_sim_time must be true or false, got {sim!r}')
        if sim != node.get_parameter('use_sim_time').value:
            node.set_parameters([Parameter('use_sim_time', value=sim)])
    values: dict[str, Value] = {}
    for spec in specs:
        value = loaded.values.get(spec.name, spec.default)
        p = to_ros(spec, value)
        d = descriptor(spec)
        if p.value == []:  # an empty array has no type to infer: declare typed, then set
            writable = descriptor(spec)
            writable.read_only = False
            node.declare_parameter(spec.name, p.type_, writable, ignore_override=True)
            node.set_parameters([p])
            node.set_descriptor(spec.name, d)
        else:
            node.declare_parameter(spec.name, p.value, d, ignore_override=True)
        values[spec.name] = plain(value)
    return values


def message_class(type_name: str) -> Any:
    """The rclpy message class of ``pkg/msg/Name``.

    Raises
    ------
    LookupError
        For a name of another form or a type not installed here.
    """
    parts = type_name.split('/')
    try:
        if len(parts) != 3 or parts[1] != 'msg' or not parts[0] or not parts[2]:
            raise ImportError(type_name)
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError):
        raise LookupError(f'unknown message type {type_name}') from None


def absolute_topic(topic: str) -> str:
    """A topic name as bags store it and the graph lists it: absolute."""
    return topic if topic.startswith('/') else '/' + topic


def other_publishers(node: Node, topic: str) -> list[str]:
    """Fully qualified names of the other nodes publishing on ``topic`` (resolved name)."""
    mine = (node.get_name(), node.get_namespace())
    out = []
    for info in node.get_publishers_info_by_topic(topic):
        if (info.node_name, info.node_namespace) != mine:
            ns = info.node_namespace.rstrip('/')
            out.append(f'{ns}/{info.node_name}')
    return sorted(out)


class AdaptiveSubscription:
    """A second subscription whose QoS follows the publishers on the topic, as rosbag2 does:
    reliable only if they all are, transient-local only if they all are (so a latched state is
    received), none when nobody publishes -- never an incompatible-QoS warning on either side.

    It sits beside a best-effort volatile subscription that matches everything; that one's
    ``matched`` events trigger :meth:`update`.  So a sample may arrive twice, once on each, and
    the two deliveries interleave; for a topic that carries a state (``changes_only``) each
    subscription passes on only the samples that differ from its own last one, so a late copy of
    a repeated state cannot undo a newer one heard on the other (an e-stop republished as engaged
    and then released was re-engaged by the copy, 3-6 times in 10, a live review).
    """

    def __init__(self, node: Node, msg_type: Any, topic: str,
                 callback: Callable[[bytes], None], *, changes_only: bool = False) -> None:
        self.node = node
        self.msg_type = msg_type
        self.topic = topic
        self.callback = callback
        self.changes_only = changes_only
        self.sub: Subscription | None = None
        self.qos: tuple[object, object] | None = None
        self.last: dict[str, bytes] = {}  # per subscription, the last sample passed on
        self.base = node.create_subscription(
            msg_type, topic, self._deliver('base'), ANY_QOS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(matched=lambda _info: self.update()))

    def _deliver(self, via: str) -> Callable[[bytes], None]:
        def deliver(data: bytes) -> None:
            if self.changes_only:
                if self.last.get(via) == data:
                    return
                self.last[via] = data
            self.callback(data)
        return deliver

    def update(self) -> None:
        """Re-read the publishers' QoS and recreate the subscription if it should change."""
        infos = self.node.get_publishers_info_by_topic(self.base.topic_name)
        if not infos:
            wanted = None
        else:
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
            latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                          for i in infos)
            wanted = (ReliabilityPolicy.RELIABLE if reliable else None,
                      DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
            if wanted[0] is None:
                wanted = None  # best effort only: the base subscription hears them
        if wanted == self.qos:
            return
        if self.sub is not None:
            self.node.destroy_subscription(self.sub)
            self.sub = None
        self.last.pop('adaptive', None)  # a new subscription: its first sample is news
        self.qos = wanted
        if wanted is not None:
            qos = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                             reliability=wanted[0], durability=wanted[1])
            # no event handlers: a QoS event still queued for this subscription when a later
            # update destroys it made the EventsExecutor take it from a destroyed handle and
            # end the node (InvalidHandle, seen in CI when a best-effort e-stop publisher came)
            self.sub = self.node.create_subscription(
                self.msg_type, self.topic, self._deliver('adaptive'), qos, raw=True,
                event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))


def spin(node: Node, *, on_signal: Callable[[], bool] | None = None,
         on_exit: Callable[[Callable[[], bool]], None] | None = None) -> int:
    """Spin with the EventsExecutor until SIGINT/SIGTERM or a lifecycle ``shutdown`` transition
    (state finalized), then shut down cleanly and return 0.

    ``on_signal`` is called on the first signal, or once the node is finalized; if it returns
    True the node keeps spinning (a shaped stop in progress) until it returns True no more -- it
    is called again every spin -- or a second signal arrives.  ``on_exit(hurried)`` runs last,
    before the node is destroyed, also when a callback raised (the smoother's final zero: the
    drive must not keep the last command); ``hurried()`` is True once a second signal came, even
    while ``on_exit`` runs: it asks for the end at once.
    """
    signals: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda s, _f: signals.append(s))
    executor = EventsExecutor(context=node.context)
    executor.add_node(node)
    try:
        try:
            while rclpy.ok(context=node.context):
                ending = bool(signals) or _finalized(node)
                if ending and (len(signals) > 1 or on_signal is None or not on_signal()):
                    break
                executor.spin_once(timeout_sec=0.05)
        finally:
            if on_exit is not None:
                on_exit(lambda: len(signals) > 1)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=node.context)
    return 0


def _finalized(node: Node) -> bool:
    machine = getattr(node, '_state_machine', None)
    return machine is not None and machine.current_state[1] == 'finalized'


START_ERRORS: Final = (ConfigError, ParamError, ParamsFileError, ParameterException)
"""What a node's configuration raises at start-up: :func:`start` reports it."""


def start(program: str, make: Callable[[list[str]], N], args: list[str]) -> N | int:
    """``rclpy.init`` with the node's command line, then ``make(args)``: the node, or 2 after one
    line when a params file, rcl or the node refuses the configuration (rcl parses a
    ``--params-file`` before the package's loader: a missing or malformed file was an RCLError
    traceback)."""
    files = ros_args(args)[0]
    try:
        for path in files:
            read(path)  # the package's one line naming the file, before rcl logs its own
    except ParamsFileError as err:
        return _start_error(program, err)
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as err:  # rclpy's RCLError
        where = ', '.join(map(str, files)) or 'the command line'
        print(f'{program}: invalid arguments ({where}): {err}'.splitlines()[0], file=sys.stderr)
        return 2
    try:
        return make(args)
    except START_ERRORS as err:
        return _start_error(program, err)


def _start_error(program: str, err: BaseException) -> int:
    """Print one line for an unusable configuration at start-up and return 2."""
    print(f'{program}: invalid parameters: {err}'.splitlines()[0], file=sys.stderr)
    rclpy.try_shutdown()
    return 2


__all__ = [
    'ANY_QOS',
    'COMMAND_QOS',
    'SENSOR_QOS',
    'AdaptiveSubscription',
    'ParamsFileError',
    'absolute_topic',
    'descriptor',
    'load_node_parameters',
    'message_class',
    'other_publishers',
    'plain',
    'spin',
    'start',
    'to_ros',
]
