"""The smoother alone, between a joystick/teleop and a real drive.

    ros2 launch vib_smoother_ros smoother.launch.py config:=bridge_crane drive_topic:=/drive/cmd_vel
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description():
    share = get_package_share_directory('vib_smoother_ros')
    params = PythonExpression(["'", os.path.join(share, 'config', ''), "' + '",
                               LaunchConfiguration('config'), "' + '.yaml'"])
    return LaunchDescription([
        DeclareLaunchArgument('config', default_value='bridge_crane'),
        DeclareLaunchArgument('input_topic', default_value='cmd_vel'),
        DeclareLaunchArgument('drive_topic', default_value='cmd_vel_smoothed'),
        DeclareLaunchArgument('length_topic', default_value='cable_length'),
        Node(package='vib_smoother_ros', executable='smoother_node', name='smoother',
             parameters=[params],
             remappings=[('cmd_vel', LaunchConfiguration('input_topic')),
                         ('cmd_vel_smoothed', LaunchConfiguration('drive_topic')),
                         ('cable_length', LaunchConfiguration('length_topic'))]),
    ])
