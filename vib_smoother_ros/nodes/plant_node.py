"""plant_node: a simulated crane, slung load or flexible link in place of the hardware.

Steps the chosen plant (parameter ``model``) at ``rate_hz`` holding the latest
``cmd_vel_smoothed`` (remappable; TwistStamped with ``use_stamped``), and publishes

* ``joint_states`` (sensor_msgs/JointState): every plant output as a named joint position
  (trolley, bridge, slew, radius, swing angles, cable length, ...), swing rates as velocities;
* ``cable_length`` (std_msgs/Float64 [m], sensor-data QoS) for plants with a cable, so the
  smoother retunes from the simulated hoist as from a real encoder;
* ``payload_pose`` (geometry_msgs/PoseStamped, frame ``world``);
* ``/clock`` (rosgraph_msgs/Clock) with the simulated time when ``publish_clock`` is true.

Plant parameters are declared from the plant registry, read-only (a different plant is a restart).
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from vib_smoother_ros.nodes.conversions import twist_to_vector
from vib_smoother_ros.nodes.smoother_node import COMMAND_QOS, spin_until_signal
from vib_smoother_ros.plants.registry import PLANTS, make_plant, plant_defaults
from vib_smoother_ros.plants.simulate import step

_NS = 1_000_000_000


class PlantNode(Node):
    """A plant from the registry, stepped on a wall timer (module docstring)."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('plant', **node_kwargs)
        ro = ParameterDescriptor(read_only=True)
        model = str(self.declare_parameter('model', 'bridge_crane', ParameterDescriptor(
            read_only=True, description='plant: ' + ', '.join(PLANTS))).value)
        self._rate = float(self.declare_parameter('rate_hz', 100.0, ParameterDescriptor(
            read_only=True, description='simulation step rate [Hz]')).value)
        self._sim_clock = bool(self.declare_parameter('publish_clock', False, ro).value)
        stamped = bool(self.declare_parameter('use_stamped', False, ro).value)
        self._timeout_ns = round(1e9 * float(self.declare_parameter(
            'command_timeout_s', 1.0, ParameterDescriptor(
                read_only=True, description='no command for this long: the drives are commanded '
                'to stop (their own deceleration applies) [s]')).value))
        self._last_cmd_ns: int | None = None
        overrides = {name: self.declare_parameter(name, default, ParameterDescriptor(
            read_only=True, description=f'{model} parameter')).value
            for name, default in plant_defaults(model).items()}
        self._plant = make_plant(model, overrides)
        self._x = self._plant.initial_state()
        self._cmd = np.zeros(6)
        self._t = 0.0
        self._stamped = stamped
        self.create_subscription(TwistStamped if stamped else Twist, 'cmd_vel_smoothed',
                                 self._on_command, COMMAND_QOS)
        self._joints = self.create_publisher(JointState, 'joint_states', 10)
        self._length = self.create_publisher(Float64, 'cable_length', qos_profile_sensor_data)
        self._pose = self.create_publisher(PoseStamped, 'payload_pose', 10)
        self._clock_pub = self.create_publisher(Clock, '/clock', 10) if self._sim_clock else None
        self.create_timer(1.0 / self._rate, self._on_tick)
        self.get_logger().info(f'simulating {model} at {self._rate} Hz')

    def _on_command(self, msg: Twist | TwistStamped) -> None:
        vec = np.asarray(twist_to_vector(msg.twist if self._stamped else msg))
        if np.all(np.isfinite(vec)):
            self._cmd = vec
            self._last_cmd_ns = self.get_clock().now().nanoseconds

    def _on_tick(self) -> None:
        dt = 1.0 / self._rate
        now = self.get_clock().now().nanoseconds
        if self._last_cmd_ns is not None and now - self._last_cmd_ns > self._timeout_ns:
            self._cmd = np.zeros(6)  # the smoother went silent: a real drive would stop
        self._x = step(self._plant, self._t, self._x, self._cmd, dt)
        self._t += dt
        stamp = self.get_clock().now().to_msg()
        out = self._plant.outputs(self._x)
        js = JointState(name=list(out), position=[float(v) for v in out.values()])
        js.header.stamp = stamp
        self._joints.publish(js)
        if 'cable_length' in out:
            self._length.publish(Float64(data=float(out['cable_length'])))
        if 'payload_x' in out:
            pose = PoseStamped()
            pose.header.stamp = stamp
            pose.header.frame_id = 'world'
            pose.pose.position.x = float(out['payload_x'])
            pose.pose.position.y = float(out.get('payload_y', 0.0))
            pose.pose.position.z = float(out.get('payload_z', 0.0))
            pose.pose.orientation.w = 1.0
            self._pose.publish(pose)
        if self._clock_pub is not None:
            ns = round(self._t * _NS)
            clk = Clock()
            clk.clock.sec, clk.clock.nanosec = divmod(ns, _NS)
            self._clock_pub.publish(clk)


def main(argv: list[str] | None = None) -> int:
    """Console script ``plant_node``."""
    rclpy.init(args=argv if argv is not None else sys.argv,
               signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = PlantNode()
    except ValueError as err:
        print(f'plant_node: invalid parameters: {err}'.splitlines()[0], file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    return spin_until_signal(node)


if __name__ == '__main__':
    sys.exit(main())
