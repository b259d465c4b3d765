"""ardrone_autonomy's Navdata message class, built from its definition, for the tests that write ardrone_autonomy
bags without the package installed (test_convert_bag.py, test_calibrate_model.py)."""

import genpy.dynamic

# ardrone_autonomy/msg/Navdata.msg (AutonomyLab/ardrone_autonomy; the first block of ardrone_nav/Navdata), with its
# Header dependency.
AUTONOMY_NAVDATA = """Header header
float32 batteryPercent
uint32 state
int32 magX
int32 magY
int32 magZ
int32 pressure
int32 temp
float32 wind_speed
float32 wind_angle
float32 wind_comp_angle
float32 rotX
float32 rotY
float32 rotZ
int32 altd
float32 vx
float32 vy
float32 vz
float32 ax
float32 ay
float32 az
uint8 motor1
uint8 motor2
uint8 motor3
uint8 motor4
uint32 tags_count
uint32[] tags_type
uint32[] tags_xc
uint32[] tags_yc
uint32[] tags_width
uint32[] tags_height
float32[] tags_orientation
float32[] tags_distance
float32 tm
================================================================================
MSG: std_msgs/Header
uint32 seq
time stamp
string frame_id
"""


def autonomy_navdata_class():
    """The generated ardrone_autonomy/Navdata class."""
    return genpy.dynamic.generate_dynamic('ardrone_autonomy/Navdata', AUTONOMY_NAVDATA)['ardrone_autonomy/Navdata']
