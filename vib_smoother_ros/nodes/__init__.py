"""rclpy adapters: the only package that imports ROS.  Thin: ROS in, core object, ROS out."""
