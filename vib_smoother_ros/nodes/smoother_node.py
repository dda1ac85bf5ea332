"""smoother_node: operator commands in, swing-free commands to the drive out (a lifecycle node).

A thin rclpy adapter around :class:`~vib_smoother_ros.engine.driver.Driver`: callbacks decode
(:mod:`vib_smoother_ros.codec`) and hand their input to the driver with the receive time; a timer
at ``rate_hz`` ticks it and publishes what it returns (:mod:`vib_smoother_ros.messages`).

Lifecycle (nav2's pattern): *configure* validates the parameters and builds the driver, the
publishers and subscriptions; *activate* starts ticking and publishing; *deactivate* halts the
engine -- a shaped stop to zero within the limits -- and stops publishing once it has drained;
*cleanup* and *shutdown* release everything but the declared parameters (a shutdown while the
output moves runs the shaped stop first, as a signal does).  With ``autostart``
(default) the node configures and activates itself, so ``ros2 run`` needs no lifecycle manager.

Shutdown (SIGINT, SIGTERM): the engine halts and the node keeps running the shaped stop for as long
as it needs and ``SHUTDOWN_MARGIN_S``, then publishes a final zero (acknowledged within
``FINAL_ACK_S``) and exits 0; a second signal ends it at once (the final zero is then a step if the
crane was still moving, and waits ``FINAL_ACK_HURRIED_S``).  A restarted node begins at zero output
while the drive may still hold the last command of the previous run: diagnostics report the start
(WARN ``restarted``) for ``EVENT_WARN_S``.
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING, Any, Final

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64

from vib_smoother_ros import codec, messages
from vib_smoother_ros.engine.config import SPECS, ConfigError, SmootherConfig, weakenings
from vib_smoother_ros.engine.diagnostics import ERROR
from vib_smoother_ros.engine.driver import Driver
from vib_smoother_ros.engine.settings import NODE_NAMES, NODE_SPECS, NodeSettings
from vib_smoother_ros.nodes.common import (
    COMMAND_QOS,
    SENSOR_QOS,
    AdaptiveSubscription,
    load_node_parameters,
    other_publishers,
    plain,
    spin,
    start,
)
from vib_smoother_ros.params import build
from vib_smoother_ros.types import AXES

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping

    from rclpy.parameter import Parameter

SHUTDOWN_MARGIN_S: Final = 2.0  # an exit waits this much longer than the shaped stop needs
FINAL_ACK_S: Final = 3.5
"""The final zero waits this long for its acknowledgements [s]: a reliable reader acknowledges on
the writer's next heartbeat, every 3 s by Fast DDS's default (config/fastdds_loopback.xml makes it
0.1 s); 1 s warned of a zero the reader had received."""
FINAL_ACK_HURRIED_S: Final = 0.2  # the wait after a second signal, which asks to end at once
_ACK_SLICE_S: Final = 0.05  # the wait is sliced, so that a second signal during it is seen
_ENGINE: Final = frozenset(s.name for s in SPECS)


class SmootherNode(LifecycleNode):
    """The smoother in front of the drive (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The command line whose ``--ros-args`` (``--params-file``, ``-p``) configure the node
        (default ``sys.argv``).
    parameters : mapping, optional
        More ``-p`` overrides (for tests and embedding).
    """

    def __init__(self, argv: list[str] | None = None,
                 parameters: Mapping[str, object] | None = None, **node_kwargs: Any) -> None:
        super().__init__('smoother', allow_undeclared_parameters=True,
                         automatically_declare_parameters_from_overrides=False, **node_kwargs)
        args = list(sys.argv if argv is None else argv)
        for k, v in (parameters or {}).items():
            args += ['--ros-args', '-p', f'{k}:={list(v) if isinstance(v, tuple) else v}']
        self._values = load_node_parameters(self, (*SPECS, *NODE_SPECS), args)
        self._settings = build(NodeSettings, {k: v for k, v in self._values.items()
                                              if k in NODE_NAMES}, what=self.get_name())
        self._config = SmootherConfig.from_mapping(self._engine_values(self._values))
        self._started = self._config  # weakenings are weighed against it, across cycles
        self._fqn = f'{self.get_namespace().rstrip("/")}/{self.get_name()}'
        self._stamped = self._settings.use_stamped
        self._msg = TwistStamped if self._stamped else Twist
        self._driver: Driver | None = None
        self._publishing = False
        self._stopping = False
        self._frame_id = ''
        self._estop = False
        self._latched = False  # the e-stop latch, kept across cleanup and configure
        self._extra: list[Any] = []  # publishers, subscriptions, timers of a configured node
        self._others: list[str] = []
        self._counts = (0, 0, 0, 0)
        self._stop_deadline: float | None = None
        self.add_on_set_parameters_callback(self._validate_params)
        self.add_post_set_parameters_callback(self._apply_params)
        self._guard_transitions()
        # for the node's whole life: an e-stop while unconfigured latches the next configure
        self._estop_sub = AdaptiveSubscription(self, Bool, messages.ESTOP, self._on_estop,
                                               changes_only=True)
        if self._settings.autostart:
            self.trigger_configure()
            self.trigger_activate()

    @staticmethod
    def _engine_values(values: Mapping[str, object]) -> dict[str, object]:
        return {k: v for k, v in values.items() if k in _ENGINE}

    def _guard_transitions(self) -> None:
        """An invalid transition requested by id must be refused, not bring the node down."""
        service = getattr(self, '_service_change_state', None)
        if service is None:
            return
        inner = service.callback

        def guarded(request: Any, response: Any) -> Any:
            try:
                return inner(request, response)
            except Exception as err:  # rclpy's RCLError for an unregistered transition
                self.get_logger().warning(f'refused lifecycle transition: {err}')
                response.success = False
                return response
        service.callback = guarded

    # -------------------------------------------------------------- lifecycle
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Validate the parameters, build the driver, the publishers and subscriptions."""
        try:
            self._config = SmootherConfig.from_mapping(self._engine_values(self._values))
        except ConfigError as err:
            self.get_logger().error(f'configure failed: {err}')
            return TransitionCallbackReturn.FAILURE
        s = self._settings
        self._driver = Driver(self._config, name=self._fqn, feedback=s.feedback(),
                              hardware_id=s.hardware_id, configured=self._started)
        if self._latched:  # a cleanup does not release the e-stop: the new driver starts latched
            now = self._now_ns()
            self._driver.estop(now, True)
            if not self._estop:
                self._driver.estop(now, False)  # released already: an all-zero command re-arms
        self._pub = self.create_publisher(self._msg, messages.OUTPUT, COMMAND_QOS)
        self._stop_pub = self.create_publisher(JointState, messages.STOP_DISTANCE, 10)
        self._stop_pos_pub = (self.create_publisher(JointState, messages.STOP_POSITION, 10)
                              if s.feedback() else None)
        self._diag_pub = self.create_publisher(DiagnosticArray, messages.DIAGNOSTICS, 10)
        self._extra = [
            self._pub, self._stop_pub, self._diag_pub,
            self.create_subscription(self._msg, messages.COMMAND, self._on_cmd_vel, COMMAND_QOS,
                                     raw=True),
            self.create_subscription(Float64, messages.CABLE_LENGTH,
                                     lambda d: self._on_length(d, 0), SENSOR_QOS, raw=True),
            self.create_subscription(Float64, messages.CABLE_LENGTH_2,
                                     lambda d: self._on_length(d, 1), SENSOR_QOS, raw=True),
            self.create_subscription(JointState, messages.MOVE_BY,
                                     lambda d: self._on_move(d, absolute=False), COMMAND_QOS,
                                     raw=True),
            self.create_subscription(JointState, messages.MOVE_TO,
                                     lambda d: self._on_move(d, absolute=True), COMMAND_QOS,
                                     raw=True)]
        if self._stop_pos_pub is not None:
            self._extra.append(self._stop_pos_pub)
        self._joints_sub = None
        if s.feedback() or self._config.tuning == 'measured':
            self._subscribe_joints()
        if self._config.mode == 'bypass':  # (weaker than shaping: a warning, as a change to it is)
            self.get_logger().warning(f'configured in bypass: no shaping, the limits only, at '
                                      f'{self._config.rate_hz:g} Hz')
        else:
            self.get_logger().info(f'configured: shaping {list(self._config.axes)} with '
                                   f'{self._config.shaper} at {self._config.rate_hz:g} Hz')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Start ticking and publishing."""
        if self._driver is None:
            return TransitionCallbackReturn.FAILURE
        self._driver.halt(False)
        self._stopping = False
        if not self._publishing:  # (re-activated during the shaped stop: it goes on from there)
            self._driver.restart_clock()  # silent since the stop drained: nothing to catch up
            self._driver.note(self._now_ns(), 'restarted: the output began at zero; the drive '
                              'may still hold the previous command')
        self._publishing = True
        self._stop_timers()  # a deactivate's timers still run while its shaped stop drains
        self._tick_timer = self.create_timer(1.0 / self._config.rate_hz, self._on_tick)
        self._watch_timer = self.create_timer(1.0, self._on_watch)
        self.get_logger().info('active')
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """A shaped stop to zero within the limits; publishing ends once it has drained."""
        if self._driver is not None:
            self._driver.halt(True)
            self._stopping = True
        self.get_logger().info('deactivating: shaped stop, then silent')
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Release the driver, publishers, subscriptions and timers (parameters stay); a shaped
        stop still draining ends in the final zero (:meth:`publish_final_zero`)."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """As cleanup; while the output still moves, the shaped stop runs first, as on a signal
        (:meth:`on_signal`), and the process ends once it has drained, with the final zero."""
        driver = self._driver
        if driver is not None and self._publishing and not driver.engine.idle:
            driver.halt(True)
            self._stopping = True
            return TransitionCallbackReturn.SUCCESS
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def _release(self) -> None:
        self._stop_timers()
        self.publish_final_zero()  # the drive must not keep the last command it was sent
        if self._driver is not None:
            self._latched = self._driver.engine.status().latched
        for entity in self._extra:
            if hasattr(entity, 'topic_name') and hasattr(entity, 'publish'):
                self.destroy_publisher(entity)
            else:
                self.destroy_subscription(entity)
        self._extra = []
        self._driver = None
        self._publishing = False

    def _subscribe_joints(self) -> None:
        """Subscribe to joint_states (position feedback, the measured swing), once."""
        if self._joints_sub is None:
            self._joints_sub = self.create_subscription(JointState, messages.JOINT_STATES,
                                                        self._on_joints, SENSOR_QOS, raw=True)
            self._extra.append(self._joints_sub)

    def _stop_timers(self) -> None:
        for name in ('_tick_timer', '_watch_timer'):
            timer = getattr(self, name, None)
            if timer is not None:
                self.destroy_timer(timer)
                setattr(self, name, None)

    # -------------------------------------------------------------- parameters
    def _validate_params(self, params: list[Parameter]) -> SetParametersResult:
        changes = {}
        for p in params:
            if p.name == 'use_sim_time':
                return SetParametersResult(successful=False, reason='use_sim_time cannot change '
                                           'at run time (the tick clock is structural): restart '
                                           'the node')
            if p.name not in _ENGINE and p.name not in NODE_NAMES:
                return SetParametersResult(successful=False, reason=f'unknown parameter '
                                           f'{p.name!r} (not declared by the smoother)')
            lock = self._settings.lock_on(p.name)
            if lock is not None:
                behind = '' if lock == p.name else f', with {lock}'
                return SetParametersResult(successful=False, reason=f'{p.name} is locked '
                                           f'(locked_parameters{behind}) on this site')
            changes[p.name] = plain(p.value)
        try:
            SmootherConfig.from_mapping(self._engine_values({**self._values, **changes}))
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply_params(self, params: list[Parameter]) -> None:
        self._values = {**self._values, **{p.name: plain(p.value) for p in params}}
        new = SmootherConfig.from_mapping(self._engine_values(self._values))
        for line in weakenings(self._config, new):
            self.get_logger().warning(f'parameter change weakens the command path: {line}')
        if (self._driver is not None and new.cable_length_m != self._config.cable_length_m
                and self._driver.engine.length_live):
            self.get_logger().warning(
                f'cable_length_m = {new.cable_length_m:g} has no effect while the cable_length '
                'stream is live (the measured length is used, and once the stream goes stale '
                'the robust fallback at max_length_m; the parameter stands in only before the '
                'first measurement)')
        self._config = new
        if self._driver is not None:
            self._driver.reconfigure(self._now_ns(), new)
            if new.tuning == 'measured':  # switched on live: the swing comes from joint_states
                self._subscribe_joints()

    # -------------------------------------------------------------- inputs
    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_cmd_vel(self, data: bytes) -> None:
        if self._driver is None:
            return
        try:
            vec, frame, _ = messages.decode_command(data, stamped=self._stamped)
        except codec.DecodeError:
            return
        self._frame_id = frame or self._frame_id
        self._driver.command(self._now_ns(), vec)

    def _on_length(self, data: bytes, index: int) -> None:
        if self._driver is not None:
            try:
                self._driver.length(self._now_ns(), codec.read_float64(data), index)
            except codec.DecodeError:
                return

    def _on_joints(self, data: bytes) -> None:
        if self._driver is None:
            return
        swing = self._settings.swing_joint if self._config.tuning == 'measured' else None
        try:
            for stamp, kind, payload in messages.joint_events(
                    self._now_ns(), data, feedback=self._settings.feedback(), swing_joint=swing):
                if kind == 'position':
                    self._driver.position(stamp, *payload)  # type: ignore[misc]
                else:
                    self._driver.swing(stamp, payload)  # type: ignore[arg-type]
        except codec.DecodeError:
            return

    def _on_move(self, data: bytes, *, absolute: bool) -> None:
        if self._driver is None:
            return
        topic = messages.MOVE_TO if absolute else messages.MOVE_BY
        try:
            moves = list(messages.move_events(self._now_ns(), data, absolute=absolute,
                                              feedback=self._settings.feedback()))
        except codec.DecodeError as err:  # refused whole: counted, logged and diagnosed
            self._driver.refuse_move(self._now_ns(), f'{topic}: {err}')
            return
        for stamp, _, (axis, value, absolute_) in moves:
            self._driver.move(stamp, axis, value, absolute=absolute_)
            self.get_logger().info(f'{topic} {AXES[axis]} {value:g}')

    def _on_estop(self, data: bytes) -> None:
        try:
            engaged = codec.read_bool(data)
        except codec.DecodeError as err:  # fail safe: an e-stop message we cannot read engages
            self.get_logger().error(f'unreadable e-stop message ({err}): taken as engaged',
                                    throttle_duration_sec=2.0)
            engaged = True
        if self._driver is not None:
            zero = self._driver.estop(self._now_ns(), engaged)
            if engaged and self._publishing:
                self._publish_command(zero)  # at once, not at the next tick
        elif engaged:  # unconfigured: the next configure starts latched
            self._latched = True
        if engaged != self._estop:  # log once per change of state, whoever repeats it
            self._estop = engaged
            if engaged:
                self.get_logger().error('e-stop: output zeroed and latched')
            else:
                self.get_logger().warning('e-stop released: a command of all zeros re-arms the '
                                          'output')

    # -------------------------------------------------------------- output
    def _publish_command(self, vec: Any) -> None:
        now = self._now_ns()
        self._pub.publish(messages.encode_command(now, vec, stamped=self._stamped,
                                                  frame_id=self._frame_id))

    def _on_tick(self) -> None:
        driver = self._driver
        if driver is None:
            return
        tick = driver.tick(self._now_ns())
        if tick.diagnostics is not None:
            tick.diagnostics = driver.diagnostics(tick.stamp_ns, self._conditions())
        if self._publishing:
            stops = None
            if self._stop_pos_pub is not None:
                at = driver.engine.stop_positions()
                stops = {joint: float(at[a]) for a, joint in self._settings.feedback().items()}
            pubs = {messages.OUTPUT: self._pub, messages.STOP_DISTANCE: self._stop_pub,
                    messages.STOP_POSITION: self._stop_pos_pub,
                    messages.DIAGNOSTICS: self._diag_pub}
            for topic, _, _, data in messages.tick_messages(
                    tick, stamped=self._stamped, shaped=self._config.shaped,
                    frame_id=self._frame_id, stop_positions=stops):
                pub = pubs.get(topic)
                if pub is not None:
                    pub.publish(data)
        self._log_changes()
        if self._stopping and driver.engine.idle:
            self._stopping = False
            self._publishing = False
            self._stop_timers()
            self.get_logger().info('inactive: the shaped stop has drained')

    def _conditions(self) -> list[tuple[int, str]]:
        if self._others:
            return [(ERROR, f'other publisher(s) on {self._pub.topic_name}: '
                     f'{", ".join(self._others)}')]
        return []

    def _on_watch(self) -> None:
        """Once a second: who else publishes on the output topic."""
        others = other_publishers(self, self._pub.topic_name)
        if others != self._others:
            if others:
                self.get_logger().error(f'another publisher on {self._pub.topic_name}: '
                                        f'{", ".join(others)}; the drive sees both')
            elif self._others:
                self.get_logger().info(f'the other publisher on {self._pub.topic_name} is gone')
            self._others = others

    def _log_changes(self) -> None:
        """Refusals and faults, logged when their counts move (throttled)."""
        driver = self._driver
        if driver is None:
            return
        counts = (*driver.engine.refusals, driver.stats.faults)
        if counts == self._counts:
            return
        old, self._counts = self._counts, counts
        log = self.get_logger()
        if counts[0] > old[0]:
            log.warning('refused a command (a non-finite component)', throttle_duration_sec=2.0)
        if counts[1] > old[1]:
            log.warning('refused a cable length (non-finite, outside '
                        f'[{self._config.min_length_m:g}, {self._config.max_length_m:g}] m, or '
                        'stamped before the last)', throttle_duration_sec=2.0)
        if counts[2] > old[2]:
            log.warning(f'refused a move: {driver.engine.last_refusal}')
        if counts[3] > old[3]:
            log.error(f'engine error, ramping the command to zero: {driver.last_fault}',
                      throttle_duration_sec=5.0)

    # -------------------------------------------------------------- shutdown
    def on_signal(self) -> bool:
        """First signal, or a shutdown while moving: halt and keep spinning while the shaped
        stop runs (True), for as long as it needs (:meth:`_stop_time_s`) and
        ``SHUTDOWN_MARGIN_S``."""
        driver = self._driver
        if driver is None or not self._publishing or driver.engine.idle:
            return False
        if self._stop_deadline is None:
            driver.halt(True)
            need = self._stop_time_s(driver)
            self._stop_deadline = time.monotonic() + need + SHUTDOWN_MARGIN_S
            self.get_logger().info(f'shaped stop before exiting (about {need:.3g} s)')
        return time.monotonic() < self._stop_deadline

    @staticmethod
    def _stop_time_s(driver: Driver) -> float:
        """The longest the shaped stop takes from now [s]: each axis ramps its command to zero
        at its acceleration limit, then its kernel settles."""
        limits = driver.config.max_acceleration
        return max(abs(v) / a + axis.duration_s for v, a, axis in zip(
            driver.engine.output, limits, driver.engine.status().axes, strict=True))

    def publish_final_zero(self, hurried: Callable[[], bool] = lambda: False) -> None:
        """Send one zero command when the command path ends while publishing (exit, cleanup,
        shutdown; a step if the shaped stop could not finish), and wait up to ``FINAL_ACK_S``
        (``FINAL_ACK_HURRIED_S`` once ``hurried()``: a second signal) for every subscriber to
        acknowledge it: destroyed at once, the publisher could take it with it (a loaded machine
        lost it)."""
        driver = self._driver
        if driver is None or not self._publishing:
            return
        if not driver.engine.idle:
            self.get_logger().warning('the command path ends before the shaped stop finished: '
                                      'the final zero is a step for the drive')
        self._publish_command([0.0] * 6)
        start = time.monotonic()
        while not self._pub.wait_for_all_acked(Duration(seconds=_ACK_SLICE_S)):
            waited = time.monotonic() - start
            if waited >= (FINAL_ACK_HURRIED_S if hurried() else FINAL_ACK_S):
                self.get_logger().warning(f'the final zero was not acknowledged within '
                                          f'{waited:.2g} s')
                return


def main(argv: list[str] | None = None) -> int:
    """Console script ``smoother_node``."""
    args = sys.argv if argv is None else argv
    node = start('smoother_node', SmootherNode, args)
    if isinstance(node, int):
        return node
    return spin(node, on_signal=node.on_signal, on_exit=node.publish_final_zero)


if __name__ == '__main__':
    sys.exit(main())
