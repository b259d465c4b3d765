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

  <!-- the ROS-free core -->
  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>ffmpeg</depend>
  <depend>libpcap</depend>

  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>
</package>
