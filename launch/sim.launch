<!-- The simulated AR.Drone 2.0 (ardrone_sim, docs/simulator.md) and the ground stack in one nodelet manager
     (Driver, StateEstimator, Autopilot: launch/stack.launch), on simulated time: the simulator publishes /clock.
       roslaunch ardrone_nav sim.launch                                   # headless, then rosservice call ...
       roslaunch ardrone_nav sim.launch rviz:=true                        # with rviz (and the camera image)
       roslaunch ardrone_nav sim.launch plan:=square.plan navdata_delay:=0.1 real_time_factor:=0.5
     then: rosservice call /autopilot/start (a plan given here is loaded, not started). scripts/run flies a whole
     mission with it and writes a report. The Tracker runs by default (tracker:=false: navdata only), and video is
     rendered and streamed whenever it runs or rviz does (video:=true forces it). The front camera renders what the
     real one does (docs/drone-figures.md): rolling shutter and motion blur are on unless turned off here. -->
<launch>
  <!-- the simulator -->
  <arg name="world" default="$(find ardrone_nav)/worlds/room.yaml"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="seed" default="1"/>
  <arg name="battery" default="1.0"/>
  <arg name="start_x" default="0.0"/>
  <arg name="start_y" default="0.0"/>
  <arg name="start_yaw" default="0.0"/>
  <arg name="trajectory_file" default=""/>  <!-- "": the simulator's default, $ROS_HOME/ardrone_sim_<date>.tum -->
  <!-- the link (cfg/SimLink.cfg; changeable while running: rosrun dynamic_reconfigure dynparam set /ardrone_sim ...) -->
  <arg name="navdata_delay" default="0.015"/>
  <arg name="navdata_jitter" default="0.005"/>
  <arg name="command_delay" default="0.015"/>
  <arg name="command_jitter" default="0.005"/>
  <arg name="video_delay" default="0.090"/>
  <arg name="video_jitter" default="0.020"/>
  <arg name="navdata_loss" default="0.0"/>
  <arg name="command_loss" default="0.0"/>
  <arg name="outages" default=""/>
  <arg name="video_stalls" default=""/>
  <!-- wind (world frame, m/s; gusts Gauss-Markov with tau 2 s, vertical 0.3 of this; docs/simulator.md) -->
  <arg name="wind_x" default="0.0"/>
  <arg name="wind_y" default="0.0"/>
  <arg name="wind_gust_sigma" default="0.0"/>
  <!-- the x/y position gains (below: why these; scripts/experiments flies the wind hold with stiffer ones too) -->
  <arg name="rp_kp" default="0.5"/>
  <arg name="rp_kd" default="0.6"/>
  <!-- the drone's ports on 127.0.0.1 (several simulations side by side: other ports) -->
  <arg name="at_port" default="5556"/>
  <arg name="navdata_port" default="5554"/>
  <arg name="video_port" default="5555"/>
  <!-- the stack -->
  <arg name="manager" default="ardrone_manager"/>
  <arg name="plan_directory" default="$(find ardrone_nav)/flightplans"/>
  <arg name="plan" default=""/>
  <arg name="estimator_required" default="true"/>
  <arg name="rviz" default="false"/>
  <arg name="rviz_config" default="$(find ardrone_nav)/rviz/ardrone_nav.rviz"/>
  <arg name="tracker" default="true"/>
  <arg name="tracker_init_mode" default="explicit"/>
  <arg name="tracker_prior" default="true"/>
  <!-- the estimator's prediction model c1..c8: "" its defaults (tum_ardrone's), or a YAML of calibrate_model, e.g.
       $(find ardrone_nav)/config/sim_model.yaml (fitted on this simulator, docs/calibration.md) -->
  <arg name="model" default=""/>
  <!-- false: the estimator fuses at arrival and predicts nothing ahead (a comparison, docs/experiments.md) -->
  <arg name="delay_compensation" default="true"/>
  <arg name="video" default="$(eval arg('rviz') or arg('tracker'))"/>
  <!-- the front camera's effects (cfg of the simulator: docs/simulator.md) -->
  <arg name="rolling_shutter" default="true"/>
  <arg name="motion_blur" default="true"/>

  <param name="use_sim_time" value="true"/>
  <!-- Tuned on this simulator for the visual loop (docs/autopilot.md, "The visual closed loop"); the stack's own
       defaults are tum_ardrone's, tuned on real drones. With tum's x/y damping 0.35 the simulated drone overshoots
       2 m legs by 0.13-0.31 m at 100 ms of round trip; 0.6 settles within the stay time. The tracker's poses are
       good to 1-2 cm here (ATE 12-18 mm in flight), so visual positions get sigma 0.02 m, not 0.05.
       In a hold the bottom camera's velocity bias (Gauss-Markov, 0.03 m/s, tau 30 s) entered the damping term through
       the estimate's velocity, and the attitude sensor's trim bias (0.5 deg) tilts the drone under a zero command:
       with tum's x/y Ki 0 and the navdata velocity trusted half as much while vision is fused, the drone wandered
       3-5 cm around the target with the estimate within 1 cm of the truth (60 s holds, seeds 1-3: 3.7/5.2/4.4 cm
       RMSE). Trusting navdata velocity an eighth as much (tum_ardrone uses sqrt(50) ~ 7) and an x/y integral of
       0.3 per m s took seed 2 to 1.6 cm (docs/experiments.md). That integral, growing all along a 2 m leg, carried the
       drone 5-13 cm past each corner of the visual square; kept from growing while the drone closes on the target
       faster than 0.1 m/s, it leaves the legs alone (docs/autopilot.md, "The visual closed loop"), and its
       cap can be 0.3 (3.6 deg) instead of tum's 0.1: 1 m/s of wind needs ~3 deg of steady tilt. -->
  <param name="ardrone_autopilot/rp_kp" value="$(arg rp_kp)"/>
  <param name="ardrone_autopilot/rp_kd" value="$(arg rp_kd)"/>
  <param name="ardrone_autopilot/rp_ki" value="0.3"/>
  <param name="ardrone_autopilot/rp_integral_speed_gate" value="0.1"/>
  <param name="ardrone_autopilot/rp_integral_limit" value="0.3"/>
  <param name="state_estimator/visual_xy" value="0.02"/>
  <param name="state_estimator/visual_z" value="0.02"/>
  <param name="state_estimator/navdata_velocity_vision_factor" value="8.0"/>
  <rosparam if="$(eval model != '')" command="load" file="$(arg model)" ns="state_estimator"/>
  <param name="state_estimator/delay_compensation" value="$(arg delay_compensation)"/>
  <node pkg="ardrone_nav" type="ardrone_sim" name="ardrone_sim" output="screen" required="true">
    <param name="at_port" value="$(arg at_port)"/>
    <param name="navdata_port" value="$(arg navdata_port)"/>
    <param name="video_port" value="$(arg video_port)"/>
    <param name="world" value="$(arg world)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="battery" value="$(arg battery)"/>
    <param name="start_x" value="$(arg start_x)"/>
    <param name="start_y" value="$(arg start_y)"/>
    <param name="start_yaw" value="$(arg start_yaw)"/>
    <param name="video" value="$(arg video)"/>
    <param name="rolling_shutter" value="$(arg rolling_shutter)"/>
    <param name="motion_blur" value="$(arg motion_blur)"/>
    <param name="navdata_delay" value="$(arg navdata_delay)"/>
    <param name="navdata_jitter" value="$(arg navdata_jitter)"/>
    <param name="command_delay" value="$(arg command_delay)"/>
    <param name="command_jitter" value="$(arg command_jitter)"/>
    <param name="video_delay" value="$(arg video_delay)"/>
    <param name="video_jitter" value="$(arg video_jitter)"/>
    <param name="navdata_loss" value="$(arg navdata_loss)"/>
    <param name="command_loss" value="$(arg command_loss)"/>
    <param name="outages" value="$(arg outages)"/>
    <param name="video_stalls" value="$(arg video_stalls)"/>
    <param name="wind_x" value="$(arg wind_x)"/>
    <param name="wind_y" value="$(arg wind_y)"/>
    <param name="wind_gust_sigma" value="$(arg wind_gust_sigma)"/>
    <param if="$(eval trajectory_file != '')" name="trajectory_file" value="$(arg trajectory_file)"/>
  </node>
  <include file="$(find ardrone_nav)/launch/stack.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="drone_ip" value="127.0.0.1"/>
    <arg name="at_port" value="$(arg at_port)"/>
    <arg name="navdata_port" value="$(arg navdata_port)"/>
    <arg name="video_port" value="$(arg video_port)"/>
    <arg name="enable_video" value="$(arg video)"/>
    <arg name="plan_directory" value="$(arg plan_directory)"/>
    <arg name="plan" value="$(arg plan)"/>
    <arg name="estimator_required" value="$(arg estimator_required)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="rviz_config" value="$(arg rviz_config)"/>
    <arg name="tracker" value="$(arg tracker)"/>
    <arg name="tracker_init_mode" value="$(arg tracker_init_mode)"/>
    <arg name="tracker_prior" value="$(arg tracker_prior)"/>
  </include>
</launch>
