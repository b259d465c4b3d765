# AR.Drone 2.0 front camera, 640x360 live stream (H.264 360p), plumb_bob model.
# The simulator's calibration and the default that docs/drone-figures.md section 3.2 derives: the four
# published plumb_bob fits of real drones agree on fx ~ fy ~ 564..573 px and k1 ~ -0.51..-0.54, disagree on cy
# (135 or 180 px); this file takes the rounded common values with the principal point at the image centre.
# Calibrate your own drone (camera_calibration) and pass its file as ~camera_info_url.
image_width: 640
image_height: 360
camera_name: ardrone_front
camera_matrix:
  rows: 3
  cols: 3
  data: [570.0, 0.0, 320.0, 0.0, 570.0, 180.0, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.52, 0.27, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [570.0, 0.0, 320.0, 0.0, 0.0, 570.0, 180.0, 0.0, 0.0, 0.0, 1.0, 0.0]
