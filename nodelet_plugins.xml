<library path="lib/libardrone_nav_nodelets">
  <class name="ardrone_nav/Driver" type="ardrone_nav::DriverNodelet" base_class_type="nodelet::Nodelet">
    <description>
      The AR.Drone 2.0 link (or the simulator's): AT commands from cmd_vel and ardrone/takeoff, land, reset;
      navdata, imu, mag, odometry, images and the link status with its round trip (docs/driver.md).
    </description>
  </class>
  <class name="ardrone_nav/StateEstimator" type="ardrone_nav::StateEstimatorNodelet" base_class_type="nodelet::Nodelet">
    <description>
      The delay-compensating 10-state EKF of navdata, commands and visual poses, with the metric scale of the
      visual map: estimator/state, odometry, predicted (now + control delay), paths, tf map -> odom -> base_link;
      services estimator/reset and estimator/lock_scale_fixpoint (docs/estimator.md).
    </description>
  </class>
  <class name="ardrone_nav/Autopilot" type="ardrone_nav::AutopilotNodelet" base_class_type="nodelet::Nodelet">
    <description>
      The flight language (tum_ardrone's command set, validated whole, with extensions) and the position PIDs on
      estimator/predicted: cmd_vel at 100 Hz while active, takeoff/land, status, target marker, services
      autopilot/command, load_plan, goto, start, stop, clear, takeoff, land, hover; stale-state, link-loss,
      geofence and low-battery fallbacks (docs/autopilot.md).
    </description>
  </class>
  <class name="ardrone_nav/Tracker" type="ardrone_nav::TrackerNodelet" base_class_type="nodelet::Nodelet">
    <description>
      The visual tracker: PTAM-style monocular keyframe SLAM on the front camera, on its own thread, with the
      estimator's odometry as the pose prior and the navdata attitude for gravity: tracker/pose, tracker/state,
      the map points and keyframes in the metric map frame, the debug image; services tracker/reset, start_init,
      finish_init, save_map, load_map (docs/tracker.md).
    </description>
  </class>
</library>
