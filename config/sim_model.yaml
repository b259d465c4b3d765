# The StateEstimator's prediction model c1..c8 fitted on ardrone_sim by calibrate_model (docs/calibration.md,
# "Measured on the simulator": 150 s of step excitation through the driver, seed 5, validated on a second flight
# of 90 s, seed 6). Prediction score over 0.75 s open-loop horizons on the validation flight: 0.714 fitted against
# 0.931 with the defaults (ratio 0.767; lower is better): the altitude error 0.010 m against 0.041 m (c7) and the
# yaw error 0.41 deg against 0.87 deg (c5) account for it. tum_ardrone's defaults were fitted on a real drone.
# Load it with: roslaunch ardrone_nav sim.launch model:=$(rospack find ardrone_nav)/config/sim_model.yaml
c1: 0.5004  # 1/s, horizontal drag rate (default 0.58)
c2: 19.44  # m/s, steady speed per unit of thrust tilt (default 17.5)
c3: 6.103  # 1/s, roll/pitch rate (default 7)
c4: 12.62  # deg, tilt per unit command (default 12: the drone's euler_angle_max)
c5: 14.07  # 1/s, yaw-rate rate (default 25)
c6: 101.0  # deg/s, yaw rate per unit command (default 100: control_yaw)
c7: 6.774  # 1/s, climb-rate rate (default 0.8)
c8: 0.7005  # m/s, steady climb rate per unit gaz (default 0.7: control_vz_max)
tilt_command_clamp: 1  # as used by the fit
descent_factor: 1  # as used by the fit
# The control delay that fitted best: 0.026 s from cmd_vel publication to the navdata stamps.
