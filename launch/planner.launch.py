# Copyright 2026 The mctraj_planner authors.
# SPDX-License-Identifier: Apache-2.0
"""
Launch the mctraj_planner node.

Arguments: ``namespace`` (default none), ``params_file`` (default the installed
``config/planner.yaml``, keyed ``/**`` so it applies in any namespace),
``robots`` (a YAML list, default ``[acrobot, arm]``) and ``use_sim_time``
(default false). For example::

    ros2 launch mctraj_planner planner.launch.py namespace:=robot1 robots:='[arm]'

is the command line ``planner_node --ros-args -r __node:=mctraj_planner
-r __ns:=/robot1 --params-file <params_file> -p robots:=[arm]
-p use_sim_time:=false``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Return the launch description: four arguments and the planner node."""
    default_params = os.path.join(get_package_share_directory('mctraj_planner'), 'config',
                                  'planner.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='Namespace of the planner node.'),
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='Parameter file of the node (keyed /**).'),
        DeclareLaunchArgument('robots', default_value='[acrobot, arm]',
                              description='Robots to plan for, a YAML list.'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='Use the /clock topic as time source.'),
        Node(
            package='mctraj_planner', executable='planner_node', name='mctraj_planner',
            namespace=LaunchConfiguration('namespace'), output='screen',
            parameters=[LaunchConfiguration('params_file'), {
                'robots': LaunchConfiguration('robots'),
                'use_sim_time': LaunchConfiguration('use_sim_time'),
            }]),
    ])
