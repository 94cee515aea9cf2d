"""ros2 launch biped_ros walk.launch.py [duration_s:=300.0] [timing_mode:=lockstep]
                                         [bag_path:=bags/walk]

The four nodes of the stack (simulator bridge, state estimator, controller, planner), the
recorder and robot_tf (/tf for RViz and Foxglove) with config/biped.yaml (installed to
share/biped_core/config), as `biped walk --mode dds` starts them. Needs a full ROS 2
install (launch, launch_ros).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, RegisterEventHandler,
                            SetEnvironmentVariable)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    config = os.path.join(get_package_share_directory('biped_core'), 'config')
    params = os.path.join(config, 'biped.yaml')
    # the stack's Fast DDS profile (docs/ros.md, "Transport"), unless one is set
    profile = [] if any(os.environ.get(v) for v in ('FASTRTPS_DEFAULT_PROFILES_FILE',
                                                    'FASTDDS_DEFAULT_PROFILES_FILE')) else \
        [SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE',
                                os.path.join(config, 'fastdds.xml'))]
    timing = LaunchConfiguration('timing_mode')
    common = {'timing_mode': timing}
    bridge = Node(package='biped_ros', executable='sim_bridge', name='sim_bridge',
                  output='screen',
                  parameters=[params, common,
                              {'scenario.duration_s': LaunchConfiguration('duration_s'),
                               'start_after': ['state_estimator', 'wbos_controller',
                                               'foot_placement_planner', 'recorder']}])
    return LaunchDescription([
        *profile,
        DeclareLaunchArgument('duration_s', default_value='300.0'),
        DeclareLaunchArgument('timing_mode', default_value='lockstep'),
        DeclareLaunchArgument('bag_path', default_value=''),
        Node(package='biped_ros', executable='recorder', name='recorder', output='screen',
             parameters=[params, {'bag_path': LaunchConfiguration('bag_path'),
                                  'use_sim_time': True}]),
        Node(package='biped_ros', executable='robot_tf', name='robot_tf', output='screen',
             parameters=[params, common]),
        Node(package='biped_ros', executable='state_estimator', name='state_estimator',
             output='screen', parameters=[params, common]),
        Node(package='biped_ros', executable='wbos_controller', name='wbos_controller',
             output='screen', parameters=[params, common]),
        Node(package='biped_ros', executable='foot_placement_planner',
             name='foot_placement_planner', output='screen', parameters=[params, common]),
        bridge,
        # the scenario ends when the bridge exits: stop the others too
        RegisterEventHandler(OnProcessExit(target_action=bridge,
                                           on_exit=[EmitEvent(event=Shutdown())])),
    ])
