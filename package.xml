<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>snet_ros</name>
  <version>0.1.0</version>
  <description>
    Sensorimotor Network (SNet): learns to predict the next camera image from the current one
    and the robot's movement, as ROS 2 Jazzy nodes (sim, collector, learner) plus a replay tool.
  </description>
  <maintainer email="snet-ros@example.com">snet_ros team</maintainer>
  <license>Apache-2.0</license>

  <!-- One exec_depend per runtime import, each a key that rosdep resolves (README,
       Install): ROS packages by name, Python libraries by their keys in ros/rosdistro
       rosdep/python.yaml. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- rosbags and pymavlink have no rosdep key (python.yaml has neither a python3-* nor a
       *-pip key for them), so they are not listed here: a dependency rosdep cannot resolve
       stops rosdep install for everything. They come from pip instead: setup.py's
       install_requires, scripts/setup.sh, or pip install rosbags pymavlink. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
