# The drone's flight state and alarms, published (latched) on ardrone/state whenever one of them changes.
Header header                   # stamp: of the navdata packet that changed it

# state: the major control state (ctrl_state >> 16), ardrone_autonomy's numbering
uint8 UNKNOWN=0
uint8 INITED=1
uint8 LANDED=2
uint8 FLYING=3
uint8 HOVERING=4
uint8 TEST=5
uint8 TAKING_OFF=6
uint8 GOTO_HOVER=7
uint8 LANDING=8
uint8 LOOPING=9
uint8 state
string state_name               # landed, flying, hovering, ...
uint16 minor_state              # ctrl_state & 0xFFFF

uint32 ardrone_state            # the navdata header state bits these flags come from
bool flying                     # bit 0
bool emergency                  # bit 31: motors cut; ardrone/reset toggles it
bool battery_low                # bit 15: take-off refused
bool communication_lost         # bit 13
bool communication_watchdog     # bit 30: no AT traffic for 50 ms
bool motor_problem              # bit 12
bool angles_out_of_range        # bit 19
bool cutout                     # bit 22
bool too_much_wind              # bit 20
bool ultrasound_deaf            # bit 21
bool magnetometer_needs_calibration  # bit 18
bool user_emergency_landing     # bit 16
bool navdata_demo               # bit 10: demo mode (15 Hz)
bool navdata_bootstrap          # bit 11: not configured yet
float32 battery_percent
