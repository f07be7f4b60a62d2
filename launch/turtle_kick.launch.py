"""
Start kick_planner and kicker_sim with the shipped parameter files, in one namespace.

    ros2 launch turtle_kick turtle_kick.launch.py [namespace:=robot2] [opponents:=true]

``opponents:=true`` adds opponents_sim: a keeper and defenders that play the shots at a goal
(``kick/goal``; doc/shooting.md). On a real robot start kick_planner alone (the robot's kicker
driver and vision take kicker_sim's place); the topics are in doc/ros.md.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'turtle_kick'
#: executable (and node name) -> its parameter file in the package's config directory
NODES = {'kick_planner': 'kick_planner.yaml', 'kicker_sim': 'kicker_sim.yaml'}
#: the same, started with opponents:=true
OPPONENTS = {'opponents_sim': 'opponents_sim.yaml'}


def generate_launch_description():
    """Return the launch description: the arguments, the two nodes and the opponents'."""
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    namespace = LaunchConfiguration('namespace')
    opponents = IfCondition(LaunchConfiguration('opponents'))
    nodes = [Node(package=PACKAGE, executable=executable, name=executable, namespace=namespace,
                  parameters=[os.path.join(config, params_file)], output='screen',
                  condition=condition)
             for started, condition in ((NODES, None), (OPPONENTS, opponents))
             for executable, params_file in started.items()]
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description="the robot's namespace (empty: none)"),
        DeclareLaunchArgument('opponents', default_value='false',
                              description='also start opponents_sim (a keeper and defenders)'),
        *nodes,
    ])
