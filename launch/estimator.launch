<!-- The StateEstimator nodelet (docs/estimator.md), in the nodelet manager `manager` (started here when
     start_manager is true), under `ns`. It needs the driver's ardrone/navdata, cmd_vel and ardrone/link_status in
     the same namespace (launch/driver.launch); it publishes estimator/predicted for the autopilot.
       roslaunch ardrone_nav estimator.launch start_manager:=false manager:=ardrone_manager
     required: the whole launch ends when this nodelet's loader exits (it fails to load, or it is unloaded).
     false lets the estimator be unloaded and loaded again while the rest flies (the autopilot falls back to
     firmware hover meanwhile); test/ros/mission_sim.test does that to make the state stale. -->
<launch>
  <arg name="ns" default="/"/>
  <arg name="manager" default="ardrone_manager"/>
  <arg name="start_manager" default="true"/>
  <arg name="required" default="true"/>
  <group ns="$(arg ns)">
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
    <node pkg="nodelet" type="nodelet" name="state_estimator" args="load ardrone_nav/StateEstimator $(arg manager)"
          output="screen" required="$(arg required)"/>
  </group>
</launch>
