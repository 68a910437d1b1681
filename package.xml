<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mctraj_planner</name>
  <version>0.1.0</version>
  <description>
    ROS 2 planning node that optimises dynamically feasible trajectories in
    maximal coordinates (every link's pose a decision variable, discrete
    Euler-Lagrange dynamics, joints as constraints) with Ipopt, and logs every
    solve to MCAP.
  </description>
  <maintainer email="mctraj@example.com">The mctraj_planner authors</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>mctraj_msgs</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <!-- Also imported, but without a rosdep key we rely on: cyipopt, mcap and
       mcap-ros2-support. On a ROS 2 install get them with pip (README.md). -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-lxml</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <!-- The strict log reader of the tests, rosbags (pip, pinned in requirements.txt),
       has no rosdep key either. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
