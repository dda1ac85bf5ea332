"""Baseline for the node benchmark: a plain rclpy relay that republishes the latest Twist on a
timer at the same rate as the smoother (what one would write without this package)."""

import sys

import rclpy
from geometry_msgs.msg import Twist
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy


def main() -> int:
    """Relay cmd_vel -> cmd_vel_smoothed at rate_hz (first argument)."""
    rate = float(sys.argv[1])
    rclpy.init()
    node = Node('relay')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    latest = [Twist()]
    pub = node.create_publisher(Twist, 'relay_out', qos)
    node.create_subscription(Twist, 'relay_in', lambda m: latest.__setitem__(0, m), qos)
    node.create_timer(1.0 / rate, lambda: pub.publish(latest[0]))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
