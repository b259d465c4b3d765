<?xml version="1.0"?>
<package format="3">
  <name>ardrone_nav</name>
  <version>0.1.0</version>
  <description>
    Autonomous camera-based navigation of a Parrot AR.Drone 2.0 from a ground laptop: the AR.Drone 2.0 wire
    protocol (AT commands, navdata, PaVE/H.264 video) in a ROS-free core, with tools to inspect a drone's link.
    Monocular SLAM, a delay-compensating EKF, PID control, a flight language and a simulated drone follow.
  </description>
  <maintainer email="ardrone-nav@example.org">ardrone_nav developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <!-- the ROS layer: nodelets, the simulator node, messages -->
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>image_transport</depend>
  <depend>camera_info_manager</depend>
  <depend>cv_bridge</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>rosbag</depend>

  <!-- the ROS-free core -->
  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>ffmpeg</depend>
  <depend>libpcap</depend>
  <depend>yaml-cpp</depend>

  <!-- launch/sim.launch and ardrone.launch with rviz:=true -->
  <exec_depend>rviz</exec_depend>

  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>
  <test_depend>rostest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
