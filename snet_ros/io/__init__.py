# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Sensor streams to sensorimotor triplets, without ROS.

The functions read duck-typed messages (rclpy or rosbags ``sensor_msgs/Image``,
``CompressedImage``, ``nav_msgs/Odometry``) and work one sample at a time:

- :mod:`.images`: message -> gray float image -> retina vector.
- :mod:`.image_decode`: image files decoded under a pixel budget, decoder errors kept.
- :mod:`.motion`: 4-DoF poses (REP 103), motion deltas, an interpolating :class:`PoseTrack`.
- :mod:`.pairing`: subsampling a frame stream to pairs ``dt`` apart.
- :mod:`.quantiser`: per-axis 1-D k-means and action ids for bin combinations.
- :mod:`.triplet_builder`: all of the above, online (:class:`TripletBuilder`) or offline
  (:func:`build_triplets`).
- :mod:`.recordings`: bags, CSV and pose folders (imported on its own).
"""

from .errors import ImageFormatError, MotionError, StreamError, TimeOrderError, UnknownActionError
from .images import compressed_msg_to_gray, image_fields, image_msg_to_gray, to_gray, to_retina
from .motion import (
                     Pose,
                     PoseTrack,
                     motion_delta,
                     ned_to_enu,
                     pose_from_ned,
                     pose_from_odometry,
                     stamp_to_ns,
                     wrap_angle,
                     yaw_from_quaternion,
)
from .pairing import FramePairer, PairerStats
from .quantiser import ActionCoder, KMeans1DResult, MotionQuantiser, kmeans_1d
from .triplet_builder import BuilderStats, TripletBuilder, TripletRecord, build_triplets

__all__ = [
    'StreamError', 'ImageFormatError', 'MotionError', 'TimeOrderError', 'UnknownActionError',
    'image_msg_to_gray', 'compressed_msg_to_gray', 'to_gray', 'to_retina',
    'image_fields',
    'Pose', 'PoseTrack', 'motion_delta', 'ned_to_enu', 'pose_from_ned', 'pose_from_odometry',
    'stamp_to_ns', 'wrap_angle', 'yaw_from_quaternion',
    'FramePairer', 'PairerStats',
    'ActionCoder', 'KMeans1DResult', 'MotionQuantiser', 'kmeans_1d',
    'BuilderStats', 'TripletBuilder', 'TripletRecord', 'build_triplets',
]
