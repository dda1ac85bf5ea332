"""Smoother in front of a simulated plant: the replay and test rig of vib_smoother_ros.

    ros2 launch vib_smoother_ros smoother_with_plant.launch.py config:=tower_crane
"""

from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from launch import LaunchDescription


def generate_launch_description():
    params = PathJoinSubstitution([FindPackageShare('vib_smoother_ros'), 'config',
                                   PythonExpression(["'", LaunchConfiguration('config'),
                                                     "' + '.yaml'"])])
    common = {'namespace': LaunchConfiguration('namespace'),
              'arguments': ['--ros-args', '--log-level', LaunchConfiguration('log_level')]}
    # with use_sim_time the plant is the clock: it steps on wall time and publishes /clock
    sim_time = {'use_sim_time': LaunchConfiguration('use_sim_time')}
    clock_source = {'publish_clock': LaunchConfiguration('use_sim_time')}
    return LaunchDescription([
        DeclareLaunchArgument('config', default_value='bridge_crane',
                              description='config/<name>.yaml to load into both nodes'),
        DeclareLaunchArgument('namespace', default_value='', description='nodes namespace'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='the smoother ticks on the /clock the plant publishes '
                              '(a structural choice: set at start)'),
        DeclareLaunchArgument('log_level', default_value='info', description='ROS log level'),
        Node(package='vib_smoother_ros', executable='plant_node', name='plant',
             parameters=[params, clock_source], **common),
        Node(package='vib_smoother_ros', executable='smoother_node', name='smoother',
             parameters=[params, sim_time], **common),
    ])
