<!-- The ground stack in one nodelet manager: Driver, Tracker, StateEstimator and Autopilot (zero-copy between
     them), and rviz as an option. tracker:=false flies on navdata alone (the driver then need not stream video). Included by sim.launch (the simulated drone) and ardrone.launch (a real one), which set
     /use_sim_time; use those. Each part is its own launch file: driver.launch, estimator.launch, autopilot.launch. -->
<launch>
  <arg name="manager" default="ardrone_manager"/>
  <!-- the drone -->
  <arg name="drone_ip" default="192.168.1.1"/>
  <arg name="at_port" default="5556"/>
  <arg name="navdata_port" default="5554"/>
  <arg name="video_port" default="5555"/>
  <arg name="enable_video" default="true"/>
  <arg name="outdoor" default="false"/>
  <!-- the visual tracker -->
  <arg name="tracker" default="true"/>
  <arg name="tracker_init_mode" default="explicit"/>
  <arg name="tracker_prior" default="true"/>
  <!-- the autopilot -->
  <arg name="plan_directory" default="$(find ardrone_nav)/flightplans"/>
  <arg name="plan" default=""/>
  <arg name="estimator_required" default="true"/>
  <!-- visualisation -->
  <arg name="rviz" default="false"/>
  <arg name="rviz_config" default="$(find ardrone_nav)/rviz/ardrone_nav.rviz"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen" required="true"/>
  <include file="$(find ardrone_nav)/launch/driver.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="drone_ip" value="$(arg drone_ip)"/>
    <arg name="at_port" value="$(arg at_port)"/>
    <arg name="navdata_port" value="$(arg navdata_port)"/>
    <arg name="video_port" value="$(arg video_port)"/>
    <arg name="enable_video" value="$(arg enable_video)"/>
    <arg name="outdoor" value="$(arg outdoor)"/>
  </include>
  <include file="$(find ardrone_nav)/launch/estimator.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="required" value="$(arg estimator_required)"/>
  </include>
  <include if="$(arg tracker)" file="$(find ardrone_nav)/launch/tracker.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="init_mode" value="$(arg tracker_init_mode)"/>
    <arg name="use_prior" value="$(arg tracker_prior)"/>
  </include>
  <include file="$(find ardrone_nav)/launch/autopilot.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="plan_directory" value="$(arg plan_directory)"/>
    <arg name="plan" value="$(arg plan)"/>
  </include>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
</launch>
