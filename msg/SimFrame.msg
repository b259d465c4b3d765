# One frame captured by the simulated drone's camera, with its true pose: ground truth for the tracker.
Header header                   # stamp: capture time (simulated time); frame_id: the world frame (map)
uint32 frame_number             # the frame_number of its PaVE header in the video stream
uint8 channel                   # 0 front camera, 1 bottom camera
bool sent                       # false when the simulated link dropped it (outage)
geometry_msgs/Pose camera_pose  # world <- camera optical frame (z forward, x right, y down)
