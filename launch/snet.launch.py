# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Launch sim, collector and learner with the parameter files in share/snet_ros/config.

``ros2 launch snet_ros snet.launch.py [use_sim:=false]``; with ``use_sim:=false`` only the
collector and learner start (for a real camera and odometry: remap ``camera/image_raw`` and
``odom`` as needed). Needs a ROS install with ``launch_ros``; without one use ``snet-demo``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description():
    config = os.path.join(get_package_share_directory('snet_ros'), 'config')
    use_sim = LaunchConfiguration('use_sim')
    return LaunchDescription([
        DeclareLaunchArgument('use_sim', default_value='true',
                              description='start the sim node as the camera and odometry'),
        Node(package='snet_ros', executable='sim', name='sim', output='screen',
             parameters=[os.path.join(config, 'sim.yaml')], condition=IfCondition(use_sim)),
        Node(package='snet_ros', executable='collector', name='collector', output='screen',
             parameters=[os.path.join(config, 'collector.yaml')]),
        Node(package='snet_ros', executable='learner', name='learner', output='screen',
             parameters=[os.path.join(config, 'learner.yaml')]),
    ])
