<!-- The Tracker nodelet (docs/tracker.md, "The Tracker nodelet"), in the nodelet manager `manager` (started here
     when start_manager is true), under `ns`. It needs the driver's ardrone/front/image_raw with its camera_info and
     ardrone/navdata, and the estimator's estimator/odometry and estimator/state, in the same namespace.
       roslaunch ardrone_nav tracker.launch start_manager:=false manager:=ardrone_manager
     init_mode explicit: the map is made between tracker/start_init and tracker/finish_init (the flight language's
     autoInit calls them); automatic: as soon as the parallax suffices. -->
<launch>
  <arg name="ns" default="/"/>
  <arg name="manager" default="ardrone_manager"/>
  <arg name="start_manager" default="true"/>
  <arg name="required" default="false"/>
  <arg name="init_mode" default="explicit"/>
  <arg name="use_prior" default="true"/>  <!-- the estimator's odometry as the pose prior (false: motion model) -->
  <group ns="$(arg ns)">
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
    <node pkg="nodelet" type="nodelet" name="tracker" args="load ardrone_nav/Tracker $(arg manager)"
          output="screen" required="$(arg required)">
      <param name="init_mode" value="$(arg init_mode)"/>
      <param name="use_prior" value="$(arg use_prior)"/>
    </node>
  </group>
</launch>
