<!-- The AR.Drone 2.0 driver, in a nodelet manager of its own or in `manager` when given, under `ns`.
     A real drone:      roslaunch ardrone_nav driver.launch
     The simulator:     roslaunch ardrone_nav driver.launch drone_ip:=127.0.0.1 (with ardrone_sim running)
     Several drones:    roslaunch ardrone_nav driver.launch ns:=drone2 drone_ip:=192.168.1.12
     Every parameter: docs/driver.md. -->
<launch>
  <arg name="ns" default="/"/>
  <arg name="manager" default="ardrone_manager"/>
  <arg name="start_manager" default="true"/>
  <arg name="drone_ip" default="192.168.1.1"/>
  <arg name="at_port" default="5556"/>
  <arg name="navdata_port" default="5554"/>
  <arg name="video_port" default="5555"/>
  <arg name="image_encoding" default="mono8"/>
  <arg name="publish_tf" default="false"/>
  <arg name="outdoor" default="false"/>
  <arg name="enable_video" default="true"/>
  <group ns="$(arg ns)">
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
    <node pkg="nodelet" type="nodelet" name="ardrone_driver" args="load ardrone_nav/Driver $(arg manager)"
          output="screen" required="true">
      <param name="drone_ip" value="$(arg drone_ip)"/>
      <param name="at_port" value="$(arg at_port)"/>
      <param name="navdata_port" value="$(arg navdata_port)"/>
      <param name="video_port" value="$(arg video_port)"/>
      <param name="image_encoding" value="$(arg image_encoding)"/>
      <param name="publish_tf" value="$(arg publish_tf)"/>
      <param name="outdoor" value="$(arg outdoor)"/>
      <param name="enable_video" value="$(arg enable_video)"/>
    </node>
  </group>
</launch>
