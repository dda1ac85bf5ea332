"""smoother_node: operator commands in, swing-free commands to the drive out.

Thin adapter around :class:`vib_smoother_ros.shaping.smoother.CommandSmoother`:

* ``cmd_vel`` (geometry_msgs/Twist, or TwistStamped with ``use_stamped``), reliable, depth 10;
* ``cable_length`` and ``cable_length_2`` (std_msgs/Float64 [m]), sensor-data QoS (best effort,
  so reliable and best-effort publishers both match);
* ``estop`` (std_msgs/Bool), reliable and transient-local: true zeroes the output at once and
  latches; release needs false and then a command at zero;
* publishes ``cmd_vel_smoothed`` (same type as the input) at ``rate_hz`` on every tick, zeros
  included, and ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) at 1 Hz and on every change of
  state.

Parameters are validated as a whole in the on-set callback (``SmootherConfig.from_mapping``) and
applied in the post-set callback through the engine's bumpless ``reconfigure``.
"""

from __future__ import annotations

import signal
import sys
from typing import TYPE_CHECKING, Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist, TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterException,
)
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Bool, Float64

from vib_smoother_ros.nodes.conversions import twist_to_vector, vector_to_twist
from vib_smoother_ros.nodes.ros_params import declare_all, merged
from vib_smoother_ros.params import SPECS
from vib_smoother_ros.shaping.config import ConfigError, SmootherConfig
from vib_smoother_ros.shaping.diagnostics import entries
from vib_smoother_ros.shaping.smoother import CommandSmoother, EngineStatus

if TYPE_CHECKING:
    from rclpy.parameter import Parameter

COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
ESTOP_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# A reliable transient-local subscription only matches reliable publishers; this one matches any
# publisher (best effort, volatile), so no e-stop source can be left unheard by a QoS mismatch.
ESTOP_ANY_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                           durability=DurabilityPolicy.VOLATILE)
MAX_CATCH_UP = 10  # late timer callbacks: run at most this many missed ticks at once
_OWN = frozenset(s.name for s in SPECS)


def diagnostics(status: EngineStatus, name: str, extra: dict[str, int] | None = None
                ) -> list[DiagnosticStatus]:
    """The engine's diagnostic entries as DiagnosticStatus messages."""
    return [DiagnosticStatus(level=bytes([e.level]), name=e.name, message=e.message,
                             hardware_id='vib_smoother',
                             values=[KeyValue(key=k, value=v) for k, v in e.values.items()])
            for e in entries(status, name, extra)]


class SmootherNode(Node):
    """The smoother in front of the drive (module docstring)."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('smoother', **node_kwargs)
        self._values = declare_all(self, SPECS)
        self._smoother = CommandSmoother(SmootherConfig.from_mapping(self._values))
        self.add_on_set_parameters_callback(self._validate_params)
        self.add_post_set_parameters_callback(self._apply_params)
        self._stamped = bool(self._values['use_stamped'])
        msg_type = TwistStamped if self._stamped else Twist
        self._frame_id = ''
        self._pub = self.create_publisher(msg_type, 'cmd_vel_smoothed', COMMAND_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(msg_type, 'cmd_vel', self._on_cmd_vel, COMMAND_QOS)
        self.create_subscription(Float64, 'cable_length', self._on_cable_length,
                                 qos_profile_sensor_data)
        self.create_subscription(Float64, 'cable_length_2', self._on_cable_length_2,
                                 qos_profile_sensor_data)
        self.create_subscription(Bool, 'estop', self._on_estop, ESTOP_QOS)
        self.create_subscription(Bool, 'estop', self._on_estop, ESTOP_ANY_QOS)
        self._period_ns = round(1e9 / float(self._values['rate_hz']))
        self._next_due: int | None = None
        self._late_ticks = 0
        self._clock_jumps = 0
        self._last_out = [0.0] * 6
        self.create_timer(1.0 / float(self._values['rate_hz']), self._on_tick)
        self.create_timer(1.0, self._publish_diagnostics)
        self._last_state: tuple[object, ...] = ()
        self.get_logger().info(f'shaping {list(self._values["axes"])} with '
                               f'{self._values["shaper"]} at {self._values["rate_hz"]} Hz')

    # -------------------------------------------------------------- parameters
    def _validate_params(self, params: list[Parameter]) -> SetParametersResult:
        try:
            SmootherConfig.from_mapping(merged(self._values, params, _OWN))
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply_params(self, params: list[Parameter]) -> None:
        self._values = merged(self._values, params, _OWN)
        self._smoother.reconfigure(SmootherConfig.from_mapping(self._values))
        self._publish_diagnostics()

    # -------------------------------------------------------------- inputs
    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_cmd_vel(self, msg: Twist | TwistStamped) -> None:
        if self._stamped:
            self._frame_id = msg.header.frame_id
            msg = msg.twist
        if not self._smoother.set_command(self._now_ns(), twist_to_vector(msg)):
            self.get_logger().warn('refused a command (non-finite, stale or e-stop latched)',
                                   throttle_duration_sec=2.0)

    def _length(self, msg: Float64, index: int) -> None:
        if not self._smoother.set_length(self._now_ns(), msg.data, index=index):
            self.get_logger().warn(f'refused cable length {msg.data!r}',
                                   throttle_duration_sec=2.0)

    def _on_cable_length(self, msg: Float64) -> None:
        self._length(msg, 0)

    def _on_cable_length_2(self, msg: Float64) -> None:
        self._length(msg, 1)

    def _on_estop(self, msg: Bool) -> None:
        self._smoother.set_estop(bool(msg.data))
        if msg.data:
            self._publish([0.0] * 6)  # at once, not at the next tick
            self.get_logger().error('e-stop: output zeroed and latched')
        self._publish_diagnostics()

    # -------------------------------------------------------------- output
    def _publish(self, vec: Any) -> None:
        twist = vector_to_twist(vec)
        if self._stamped:
            out = TwistStamped(twist=twist)
            out.header.stamp = self.get_clock().now().to_msg()
            out.header.frame_id = self._frame_id
            self._pub.publish(out)
        else:
            self._pub.publish(twist)

    def _on_tick(self) -> None:
        """Run the ticks due since the last callback (rcl skips missed timer periods, and the
        kernel must stay in step with real time), then publish the last output."""
        now = self._now_ns()
        if self._next_due is None:
            self._next_due = now
        due = 1 + max(0, (now - self._next_due) // self._period_ns)
        if due > MAX_CATCH_UP:  # a clock jump (sim time, suspend): no catching up
            self._clock_jumps += 1
            due, self._next_due = 1, now
        self._late_ticks += due - 1
        try:
            for k in range(due):
                out = self._smoother.tick(now - (due - 1 - k) * self._period_ns)
        except Exception as err:  # the tick must never die: ramp to zero, never step or hold
            self.get_logger().error(f'engine error, ramping the command to zero: {err}',
                                    throttle_duration_sec=5.0)
            cfg = self._smoother.config
            out = [x - max(-a / cfg.rate_hz, min(a / cfg.rate_hz, x))
                   for x, a in zip(self._last_out, cfg.max_acceleration, strict=True)]
        self._next_due += due * self._period_ns
        self._last_out = list(out)
        self._publish(out)
        state = self._smoother.state_marker
        if state != self._last_state:
            self._last_state = state
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        arr = DiagnosticArray(status=diagnostics(
            self._smoother.status(), self.get_name(),
            {'late_ticks': self._late_ticks, 'clock_jumps': self._clock_jumps}))
        arr.header.stamp = self.get_clock().now().to_msg()
        self._diag_pub.publish(arr)

    def publish_final_zero(self) -> None:
        """Send one zero command (on shutdown)."""
        self._publish([0.0] * 6)


def spin_until_signal(node: Node, on_exit: Any = None) -> int:
    """Spin with the EventsExecutor until SIGINT/SIGTERM; then ``on_exit``, clean shutdown, 0."""
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    executor = EventsExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop and rclpy.ok(context=node.context):
            executor.spin_once(timeout_sec=0.1)
        if on_exit is not None:
            on_exit()
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=node.context)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Console script ``smoother_node``."""
    rclpy.init(args=argv if argv is not None else sys.argv,
               signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = SmootherNode()
    except (ConfigError, ValueError, ParameterException, InvalidParameterTypeException,
            InvalidParameterValueException) as err:
        print(f'smoother_node: invalid parameters: {err}'.splitlines()[0], file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    return spin_until_signal(node, node.publish_final_zero)


if __name__ == '__main__':
    sys.exit(main())

