# The Driver's link to the drone, published on ardrone/link_status at ~status_rate (10 Hz).
#
# round_trip is what the state estimator needs (docs/method.md section 6): navdata stamps map the drone's
# clock to ROS time, which removes the arrival jitter but cannot remove the constant one-way navdata delay; the
# round trip (AT*CONFIG sent -> navdata with the ACK bit arrived, less half a navdata period) bounds it.
Header header

uint8 CONNECTING=0      # no navdata yet
uint8 CONNECTED=1       # navdata at the expected rate without gaps, video flowing
uint8 DEGRADED=2        # navdata late or thin, or video silent
uint8 LOST=3            # no navdata for ~link_lost_timeout: the drone hovers, then lands on its own
uint8 state
string state_name

# Configuration handshake
bool configured                 # the last connect-time configuration finished (see config)
bool configuring                # a key is in its handshake
ConfigKeyResult[] config        # per key of the last configuration (and later camera switches)

# Round trip (CONFIG -> ACK), s
bool round_trip_valid
float64 round_trip              # median over the last handshakes (corrected for the navdata period)
float64 round_trip_min
float64 round_trip_max
float64 round_trip_last
float64 round_trip_last_raw     # the latest, as measured (not corrected)
time round_trip_stamp           # when the latest was measured
uint64 round_trip_samples

# Rates and timing
float64 navdata_rate            # Hz, accepted packets over the last second
float64 video_rate              # Hz, decoded frames over the last second
float64 navdata_gap             # s since the latest navdata (-1: none yet)
float64 video_latency           # s, median arrival - stamp of recent frames
float64 clock_offset            # s, ROS time - drone time (includes the smallest navdata delay)
float64 clock_drift_ppm         # drone clock drift estimate
uint64 clock_resets             # drone clock jumps or reboots seen
float32 battery_percent

# Navdata counters
uint64 navdata_datagrams        # everything that reached the navdata socket
uint64 navdata_accepted         # published
uint64 navdata_spoofed          # from another address or port than the drone's: dropped
uint64 navdata_malformed        # not decodable: dropped (navdata_last_error says why)
uint64 navdata_truncated
uint64 navdata_out_of_order     # sequence not increasing: dropped
uint64 navdata_lost             # sequence numbers skipped
uint64 navdata_sequence_restarts
uint64 navdata_without_time     # stamped at arrival
string navdata_last_error

# Video counters
bool video_connected
uint64 video_connections
uint64 video_connect_failures
uint64 video_reconnects         # asked by the supervision (silent stream while navdata flows)
uint64 video_bytes
uint64 video_frames             # PaVE frames reassembled
uint64 video_decoded
uint64 video_published
uint64 video_waiting_for_idr    # frames dropped until an IDR
uint64 video_decode_errors
uint64 video_garbage_bytes
uint64 video_gaps               # frame_number gaps
uint64 video_stamps_drone_clock # frames stamped through the navdata clock mapping (PaVE = navdata clock)
uint64 video_stamps_video_clock # through the PaVE clock's own mapping, less ~video_latency (another clock)
uint64 video_stamps_arrival     # at arrival less ~video_latency (no timestamp)
uint8 camera_channel            # 0 front, 1 bottom (as the drone acknowledged)

# Commands
uint64 at_datagrams
uint64 at_send_errors
uint64 sender_overruns          # 10 ms ticks that started more than a period late
uint64 navdata_triggers
uint64 link_losses
uint64 reconfigurations         # configurations started (connect, and after each loss)
uint64 config_sends
uint64 round_trip_probes
uint64 round_trip_probe_failures
uint64 cmd_vel_received
uint64 cmd_vel_rejected         # non-finite: sent as hover
uint64 cmd_vel_stale_ticks      # ticks that sent hover because cmd_vel was older than ~cmd_vel_timeout

# Endpoints
string drone_address
uint16 navdata_local_port       # where the drone sends navdata (the driver's socket)
uint16 video_local_port
bool replay                     # replaying a recorded session (~replay_file)
bool replay_finished
