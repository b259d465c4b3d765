<!-- The Autopilot nodelet (docs/autopilot.md), in the nodelet manager `manager` (started here when
     start_manager is true), under `ns`. It needs estimator/predicted from the StateEstimator and the driver's
     ardrone/navdata and ardrone/link_status in the same namespace; launch/driver.launch starts the driver.
       roslaunch ardrone_nav autopilot.launch start_manager:=false manager:=ardrone_manager
       roslaunch ardrone_nav autopilot.launch plan:=$(rospack find ardrone_nav)/flightplans/square.plan
     then: rosservice call /autopilot/start -->
<launch>
  <arg name="ns" default="/"/>
  <arg name="manager" default="ardrone_manager"/>
  <arg name="start_manager" default="true"/>
  <arg name="plan_directory" default="$(find ardrone_nav)/flightplans"/>
  <arg name="plan" default=""/>
  <arg name="state_timeout" default="0.110"/>
  <group ns="$(arg ns)">
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
    <node pkg="nodelet" type="nodelet" name="ardrone_autopilot" args="load ardrone_nav/Autopilot $(arg manager)"
          output="screen" required="true">
      <param name="plan_directory" value="$(arg plan_directory)"/>
      <param name="plan" value="$(arg plan)"/>
      <param name="state_timeout" value="$(arg state_timeout)"/>
    </node>
  </group>
</launch>
