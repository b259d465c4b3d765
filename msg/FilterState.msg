# The StateEstimator's filter (estimator/state): the joint 10-state EKF of docs/method.md §6 at the time of
# its newest fused measurement, its covariance, the metric scale of the visual map, and what became of its input.
# REP 103, SI units: world frame `map` (x forward at initialisation, y left, z up), roll > 0 right side down,
# pitch > 0 nose down, yaw counter-clockwise in (-pi, pi]. docs/estimator.md describes every field.
Header header                   # stamp: the estimate's time (measurement time, delays removed); frame_id: map

# The state
float64 x                       # m
float64 y                       # m
float64 z                       # m, above the take-off floor
float64 vx                      # m/s, world frame
float64 vy                      # m/s
float64 vz                      # m/s
float64 roll                    # rad
float64 pitch                   # rad
float64 yaw                     # rad
float64 yaw_rate                # rad/s
float64[100] covariance         # row-major 10 x 10, state order as above

# The visual map's scale and its transform to map (p_map = scale Rz(slam_yaw) p_slam + slam_translation)
bool scale_valid                # a scale was estimated from displacement pairs
float64 scale                   # m per SLAM unit (0 while invalid)
float64 scale_sigma             # m per SLAM unit, its accuracy (-1 while invalid)
uint32 scale_pairs              # pairs in the estimate
uint32 scale_pairs_gated        # pairs outside the median gate
bool scale_fixpoint_locked      # lockScaleFP: scale changes keep the locked map point fixed in map
bool slam_oriented              # the yaw offset is known
bool slam_placed                # scale and translation are known: visual positions are fused
float64 slam_scale              # m per SLAM unit in use: the climb's (sonar against the map) and the pairs' combined (0: none)
float64 slam_yaw                # rad
geometry_msgs/Vector3 slam_translation  # m
bool slam_anchored              # oriented and placed at the map's first keyframe (its time's filter state)
geometry_msgs/Vector3 map_origin_position  # m: the filter's body position at that keyframe's time (when anchored)

# The tracker
uint8 tracker_state             # TrackerState.state as last received (INITIALIZING 0, GOOD 1, DODGY 2, LOST 3)
bool vision_active              # a visual position was fused within the last ~active_timeout
bool navdata_stale              # no navdata for ~navdata_timeout: estimator/predicted is not published

# The delays in use (s): measurement time = stamp - delay; a command acts at its stamp + control delay
float64 navdata_delay
float64 video_delay
float64 control_delay
float64 round_trip              # s, the driver's measured round trip they were adapted from (-1: none)

# Buffers
uint32 buffered_events
uint32 buffered_commands

# Counters (since start; monotonic)
uint64 navdata_received
uint64 navdata_fused
uint64 navdata_invalid          # non-finite or out of range: rejected
uint64 navdata_too_old          # older than the buffer: rejected
uint64 time_jumps               # stamped too far ahead: rejected
uint64 clock_resets             # confirmed clock jumps: the filter restarted
uint64 commands_received
uint64 commands_invalid         # non-finite or |u| > 1.01
uint64 commands_too_old
time last_visual_capture        # the capture stamp of the newest visual pose fused (0: none yet)
time last_visual_fused          # the ROS time it was fused here: from there, the next estimator/predicted carries it
uint64 visual_received
uint64 visual_fused
uint64 visual_invalid
uint64 visual_too_old
uint64 visual_not_tracking      # arrived while the tracker was LOST or INITIALIZING
uint64 visual_not_initialized   # arrived before any navdata
uint64 visual_gated             # Mahalanobis (chi-square) gate
uint64 visual_attitude_rejected # roll/pitch inconsistent with the filter's
uint64 visual_warming_up
uint64 visual_resyncs
uint64 visual_reacquisitions    # positions fused after a tracking loss of more than ~reacquire_gap
uint64 map_resets
uint64 altitude_jumps           # sonar steps re-baselined (floor edges)
uint64 yaw_jumps
uint64 replays                  # late inputs that re-processed the buffer
uint64 replayed_events
uint64 scale_pairs_added
uint64 scale_pairs_rejected
uint64 scale_rejected           # scale estimates not finite or not positive: not applied
uint64 numerical_recoveries
uint64 predictions_clamped
