# What the simulated AR.Drone 2.0 is doing, and what it counted (malformed input is counted, never fatal).
Header header
float64 real_time_factor_requested
float64 real_time_factor_achieved   # over the last ~2 s of wall time
bool behind                         # the simulator cannot hold the requested real-time factor
uint16 ctrl_state_major             # 2 landed, 3 flying, 4 hovering, 6 taking off, 8 landing, 0 emergency
uint16 ctrl_state_minor
uint32 ardrone_state                # navdata state bits
uint8 navdata_mode                  # 0 off, 1 bootstrap, 2 demo, 3 full
int32 pcmd_flag                     # the last AT*PCMD the firmware accepted, as decoded (fractions in [-1, 1])
float32 pcmd_roll
float32 pcmd_pitch
float32 pcmd_gaz
float32 pcmd_yaw
float64 battery                     # 0..1
uint64 ticks
uint64 navdata_sent
uint64 navdata_link_dropped
uint64 at_datagrams
uint64 at_link_dropped
uint64 at_commands
uint64 at_malformed
uint64 at_unknown_commands
uint64 at_stale_sequence
uint64 at_not_owner
uint64 pcmd_hover                   # AT*PCMD with flag 0 received (the firmware's hover): counts a hover too short for this 2 Hz status
uint64 config_unknown_keys
uint64 config_bad_values
uint64 navdata_triggers
uint64 frames_captured
uint64 frames_sent
uint64 frames_link_dropped
uint64 frames_render_behind
uint64 video_connections
float64 render_encode_ms_mean       # wall time per captured frame
