# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The AR.Drone 2.0 ``ardrone_autonomy/msg/Navdata`` message, for writing bags that carry it.

Reading needs none of this: ROS 1 bags embed their message definitions. Writing a Navdata bag
(the sample recordings, tests) registers this definition with a rosbags typestore first.
"""

__all__ = ['NAVDATA_MSG', 'NAVDATA_TYPE']

NAVDATA_TYPE = 'ardrone_autonomy/msg/Navdata'
# ardrone_autonomy/msg/Navdata as the AR.Drone 2.0 driver publishes it (legacy navdata).
NAVDATA_MSG = """
std_msgs/Header header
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
float64 tm
"""
