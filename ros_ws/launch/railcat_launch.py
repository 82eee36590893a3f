"""Launch the railcat node graph on a full ROS 2 Jazzy install.

    ros2 launch ros_ws/launch/railcat_launch.py [params_file:=PATH] [scenario:=NAME_OR_PATH]

Starts the catenary, vehicle_track and coupler nodes with the parameters of
``ros_ws/params/railcat.yaml`` (or ``params_file``); the run ends when the coupler has written
its outputs, and the launch with it. Without a full ROS 2 install (the pip wheels have no
``launch``), ``railcat run SCENARIO --graph`` starts the same three nodes.
"""

from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PARAMS = str(Path(__file__).resolve().parent.parent / "params" / "railcat.yaml")


def generate_launch_description():
    params = LaunchConfiguration("params_file")
    scenario = LaunchConfiguration("scenario")

    def node(package, executable, name):
        return Node(package=package, executable=executable, name=name, output="screen",
                    parameters=[params, {"scenario": scenario}])

    coupler = node("contact_coupler", "coupler_node", "coupler")
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=PARAMS,
                              description="ros__parameters file of the three nodes"),
        DeclareLaunchArgument("scenario", default_value="seed-300",
                              description="built-in scenario name or scenario YAML path"),
        node("catenary_sim", "catenary_node", "catenary"),
        node("vehicle_track_sim", "vehicle_track_node", "vehicle_track"),
        coupler,
        # the coupler's exit ends the run; the partners also stop on its goodbye
        RegisterEventHandler(OnProcessExit(target_action=coupler,
                                           on_exit=[EmitEvent(event=Shutdown())])),
    ])
