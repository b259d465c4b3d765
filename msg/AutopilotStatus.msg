# The autopilot's state, published on autopilot/status at ~status_rate (docs/autopilot.md).
Header header

string mode                 # stopped | running | holding | link_lost
string current_command      # "line:column: command" (or "FILE:line:column: command"), macros replaced; "" when idle
string[] queue              # the queued commands, next first (at most 50)
uint32 queue_length         # all of them

# The target the position controller flies to (map, REP 103)
bool has_target
geometry_msgs/Point target  # m
float64 target_yaw          # rad, counter-clockwise
float64 distance_to_target  # m, from the latest predicted state
float64 yaw_error           # rad, target - estimate, wrapped to (-pi, pi]
bool reached                # the current goto is within reach and counting its stay time
bool holding                # holding a position with nothing left to do (end of plan, hover, after a link loss)

string[] fallbacks          # in force now: "stale_state: ...", "link_lost: ...", "holding_after_link_loss: ...", ...
string[] events             # the latest events, oldest first ("info: ...", "warning: ...", "error: ...")

float64 state_age           # s since the latest estimator/predicted (-1: none yet)
string flight_state         # from ardrone/navdata: unknown | landed | taking_off | flying | landing | emergency
string tracker_state        # from tracker/state: unknown (none for ~tracker_state_timeout) | initializing | good | dodgy | lost
float32 battery_percent     # -1: unknown
geometry_msgs/Twist last_command  # the latest cmd_vel sent

# The plan's settings (setMaxControl, setInitialReachDist, setStayWithinDist, setStayTime, setReference)
float64 max_control
float64 initial_reach_dist  # m
float64 stay_within_dist    # m
float64 stay_time           # s
float64[4] reference        # plan frame (tum_ardrone): x right, y forward, z up (m), yaw clockwise (deg)
