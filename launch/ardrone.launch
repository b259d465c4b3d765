<!-- A real Parrot AR.Drone 2.0 (join its Wi-Fi first): the ground stack in one nodelet manager (Driver, Tracker,
     StateEstimator, Autopilot: launch/stack.launch) on wall time, rviz as an option.
       roslaunch ardrone_nav ardrone.launch                    # then rosservice call /autopilot/load_plan ..., start
       roslaunch ardrone_nav ardrone.launch rviz:=true plan:=visual_square.plan
       roslaunch ardrone_nav ardrone.launch tracker:=false plan:=square.plan   # navdata only
       roslaunch ardrone_nav ardrone.launch drone_ip:=192.168.1.12 outdoor:=true
     The tracker runs by default and needs the front camera's calibration (the driver's ~camera_info_url; the
     package's config/ardrone_front.yaml is the common fit of published ones); a plan with autoInit flies on
     vision, one with takeoff on navdata (drifting, docs/autopilot.md). The gains are tum_ardrone's, tuned on real
     drones. Keep a hand on rosservice call /autopilot/land (lands at once, whatever the autopilot is doing). -->
<launch>
  <arg name="drone_ip" default="192.168.1.1"/>
  <arg name="outdoor" default="false"/>
  <arg name="manager" default="ardrone_manager"/>
  <arg name="plan_directory" default="$(find ardrone_nav)/flightplans"/>
  <arg name="plan" default=""/>
  <arg name="rviz" default="false"/>
  <arg name="rviz_config" default="$(find ardrone_nav)/rviz/ardrone_nav.rviz"/>
  <arg name="tracker" default="true"/>

  <param name="use_sim_time" value="false"/>
  <include file="$(find ardrone_nav)/launch/stack.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="drone_ip" value="$(arg drone_ip)"/>
    <arg name="outdoor" value="$(arg outdoor)"/>
    <arg name="plan_directory" value="$(arg plan_directory)"/>
    <arg name="plan" value="$(arg plan)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="rviz_config" value="$(arg rviz_config)"/>
    <arg name="tracker" value="$(arg tracker)"/>
  </include>
</launch>
