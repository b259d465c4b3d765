# One navdata packet of the AR.Drone 2.0, as the Driver nodelet publishes it on ardrone/navdata.
#
# The first block is ardrone_autonomy/Navdata field for field: same names, types, units and sign conventions, so
# that tools written for ardrone_autonomy read it unchanged once the topic type is remapped (bags:
# scripts/convert_ardrone_autonomy_bag). ardrone_autonomy's convention is a ROS body frame (x forward, y left,
# z up): the drone's own frame (x forward, y right, z down) with y and z flipped. The second block holds what
# else the packet decoded, in the drone's units and frame unless a comment says otherwise (docs/navdata.md).
#
# header.stamp is the drone's clock mapped to ROS time (a robust offset filter: no arrival jitter; it still holds
# the smallest one-way navdata delay, see the round trip on ardrone/link_status); header.frame_id is ~base_frame.
Header header

# ---- ardrone_autonomy/Navdata -----------------------------------------------------------------------------------
# 0 means no battery, 100 means full battery
float32 batteryPercent

# 0: Unknown, 1: Init, 2: Landed, 3: Flying, 4: Hovering, 5: Test
# 6: Taking off, 7: Goto Fix Point, 8: Landing, 9: Looping
# Note: 3,7 seems to discriminate type of flying (isFly = 3 | 7)
uint32 state

# magnetometer, raw (LSB, the drone's frame, no sign flip: as ardrone_autonomy)
int32 magX
int32 magY
int32 magZ

# pressure sensor (Pa)
int32 pressure

# temperature (0.1 degC, the barometer's)
int32 temp

# wind sensing: speed (m/s), angle (rad), compensation angle (rad, the roll compensation)
float32 wind_speed
float32 wind_angle
float32 wind_comp_angle

# left/right tilt in degrees (rotation about the X axis)
float32 rotX

# forward/backward tilt in degrees (rotation about the Y axis)
float32 rotY

# orientation in degrees (rotation about the Z axis)
float32 rotZ

# estimated altitude (mm: ardrone_autonomy's comment says cm, the firmware sends mm)
int32 altd

# linear velocity (mm/sec)
float32 vx

# linear velocity (mm/sec)
float32 vy

# linear velocity (mm/sec)
float32 vz

#linear accelerations (unit: g)
float32 ax
float32 ay
float32 az

#motor commands (unit 0 to 255)
uint8 motor1
uint8 motor2
uint8 motor3
uint8 motor4

#Tags in Vision Detectoion
uint32 tags_count
uint32[] tags_type
uint32[] tags_xc
uint32[] tags_yc
uint32[] tags_width
uint32[] tags_height
float32[] tags_orientation
float32[] tags_distance

#time stamp (the drone's clock in microseconds, as ardrone_autonomy; float32 keeps ~7 digits: see drone_time)
float32 tm

# ---- ardrone_nav extras -------------------------------------------------------------------------------------------
# Packet
uint32 sequence               # navdata header sequence number (increases by one per packet)
uint32 ardrone_state          # header state bits: bit 0 flying ... bit 31 emergency (docs/driver.md)
uint32 vision_defined         # header word: 1 while the bottom camera's optical flow gives vx/vy (0: the firmware's fallback)
uint32 ctrl_state             # the whole word: major state << 16 | minor state
uint16 minor_state            # ctrl_state & 0xFFFF (e.g. 8 = hovering, lost communication)
uint32 options_present        # bit (1 << tag) for every option the packet carried
float64 drone_time            # s, the drone's clock, unwrapped past its 2048 s wrap (-1: no time option)
time arrival                  # ROS time at which the packet arrived
bool stamped_from_drone_clock # false: header.stamp is the arrival (no time option in the packet)

# raw_measures (tag 2)
uint16[3] raw_accs            # accelerometers x, y, z, LSB
int16[3] raw_gyros            # gyrometers x, y, z, LSB
int16[2] raw_gyros_110        # gyrometers x, y in the 110 deg/s range, LSB
uint32 vbat_raw               # battery voltage, mV
int32 alt_temp_raw            # ultrasound altitude, mm

# phys_measures (tag 3), the drone's frame (x forward, y right, z down)
float32 accs_temp             # accelerometer temperature
uint16 gyro_temp              # gyrometer temperature
float32[3] phys_accs          # mg
float32[3] phys_gyros         # deg/s

# gyros_offsets (tag 4)
float32[3] gyros_offsets

# euler_angles (tag 5): the attitude from the accelerometers alone
float32 theta_a               # millidegrees
float32 phi_a                 # millidegrees

# pwm (tag 9)
uint8[4] sat_motor
float32 gaz_feed_forward
float32 gaz_altitude
float32 altitude_integral
float32 vz_ref
int32 u_pitch
int32 u_roll
int32 u_yaw
uint16[4] current_motor

# altitude (tag 10)
int32 altitude_vision         # mm
float32 altitude_vz           # mm/s
int32 altitude_ref            # mm
int32 altitude_raw            # mm
float32 obs_acc_z
float32 obs_alt
uint32 obs_state
uint32 est_state

# vision_of (tag 12): optical flow
float32[5] of_dx
float32[5] of_dy

# vision (tag 13): the attitude when the bottom camera's picture was taken
uint32 vision_state
float32 theta_capture         # millidegrees
float32 phi_capture           # millidegrees
float32 psi_capture           # millidegrees
int32 altitude_capture        # mm
uint32 time_capture           # drone clock word (11 bits s, 21 bits us)
float32[3] body_v             # mm/s

# magneto (tag 22), the drone's frame
float32[3] magneto_raw        # mG
float32[3] magneto_rectified  # mG
float32[3] magneto_offset     # mG
float32 heading_unwrapped         # degrees
float32 heading_gyro_unwrapped    # degrees
float32 heading_fusion_unwrapped  # degrees
uint8 magneto_calibration_ok
uint32 magneto_state
float32 magneto_radius

# pressure_raw (tag 21) (temperature and pressure are `temp` and `pressure` above)
int32 pressure_up             # uncompensated pressure, LSB
int16 pressure_ut             # uncompensated temperature, LSB

# kalman_pressure (tag 24)
float32 est_z
float32 est_zdot
float32 offset_pressure

# wind_speed (tag 23)
float32 wind_compensation_theta
float32 wind_compensation_phi

# video_stream (tag 19): the drone's video encoder
uint8 video_quant
uint32 video_frame_size       # bytes
uint32 video_frame_number
uint32 video_out_bitrate
uint32 video_desired_bitrate
uint32 video_tcp_queue_level
uint32 video_fifo_queue_level

# watchdog (tag 17), wifi (tag 26), hdvideo_stream (tag 25)
int32 watchdog
uint32 wifi_link_quality
uint32 hdvideo_state

# gps (tag 27, firmware >= 2.4 with the Flight Recorder)
bool gps_plugged
uint32 gps_satellites
float64 gps_latitude          # degrees
float64 gps_longitude         # degrees
float64 gps_elevation         # m
