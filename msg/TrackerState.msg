# The visual tracker's state for one frame (tracker/state), published with every processed image.
# The StateEstimator fuses tracker/pose only while the state is GOOD or DODGY; INITIALIZING after tracking means a
# new map (its frame and scale are forgotten); LOST means navdata only.
Header header                   # stamp: the image's capture time

uint8 INITIALIZING=0            # building the map (between the two initialisation keyframes), or no map
uint8 GOOD=1
uint8 DODGY=2                   # tracked with few inliers (a pose is published), or a frame not tracked before LOST
uint8 LOST=3
uint8 state

uint32 inliers                  # map points matched in this frame
uint32 keyframes                # in the map
uint32 map_points               # in the map
float32 mean_depth              # SLAM units, median depth of the inliers (the map is scaled so that it starts at 1)
uint32 searched                 # map points searched for in this frame (inliers / searched gives GOOD / DODGY)

# The map's origin: its first keyframe's image stamp and camera pose in the SLAM frame (zero stamp: no map). The
# estimator anchors the SLAM frame in map with its own state at that time (docs/estimator.md, "Anchoring").
time map_origin_stamp
geometry_msgs/Pose map_origin

# While INITIALIZING: why there is no map yet (init_reason: the core's InitReason name, e.g. "too_little_parallax",
# "not_started", "none"), and the message that explains it
string init_reason
string init_message

# Counters since the tracker started (or since tracker/reset)
uint32 frames_dropped           # images that arrived while the tracking thread was busy (queue 1: newest kept)
uint32 relocalisations          # recoveries from LOST
uint32 init_retries             # first keyframes taken again

# Timing (ms of wall time for this frame)
float32 track_ms
float32 total_ms                # from the image's arrival to the pose's publication
float32 mapping_queue           # keyframes waiting for the mapping thread
