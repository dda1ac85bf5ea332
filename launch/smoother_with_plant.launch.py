"""Smoother in front of a simulated plant: the replay and test rig of vib_smoother_ros.

    ros2 launch vib_smoother_ros smoother_with_plant.launch.py config:=tower_crane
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
        DeclareLaunchArgument('config', default_value='bridge_crane',
                              description='config/<name>.yaml to load into both nodes'),
        Node(package='vib_smoother_ros', executable='plant_node', name='plant',
             parameters=[params]),
        Node(package='vib_smoother_ros', executable='smoother_node', name='smoother',
             parameters=[params]),
    ])
