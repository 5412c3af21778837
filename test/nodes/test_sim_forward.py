# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The sim node's forward camera mode: frames as the ROS-free renderer makes them, camera info."""

from nav_msgs.msg import Odometry
import numpy as np
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image

from snet_ros.io.images import image_msg_to_gray
from snet_ros.sim.forward_camera import ForwardCamera
from snet_ros.sim.world import CameraFlight

PARAMS = {'camera_mode': 'forward', 'forward_pitch_deg': 12.0, 'forward_hfov_deg': 70.0,
          'camera_width': 40, 'camera_height': 24, 'env_size': 128, 'seed': 2,
          'metres_per_pixel': 0.1, 'altitude_ref': 3.0, 'z_min': 2.4, 'z_max': 3.6,
          'max_dz': 0.125, 'max_step_px': 10.0, 'camera_rate_hz': 10.0, 'time_scale': 2.0}


def _stamp_ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_forward_mode_publishes_the_rendered_view_and_its_camera_info(node_procs, listener):
    listener.record(Image, 'camera/image_raw', qos_profile_sensor_data)
    listener.record(CameraInfo, 'camera/camera_info', QoSProfile(depth=100))
    listener.record(Odometry, 'odom', QoSProfile(depth=100))
    node_procs.start('sim', 'sim_node', PARAMS)
    listener.wait_for(lambda: len(listener.got('camera/camera_info')) >= 5, 60,
                      '5 camera infos', node_procs)
    node_procs.stop_all()
    images = listener.got('camera/image_raw')
    info = listener.got('camera/camera_info')[0]
    assert (info.width, info.height) == (40, 24)
    fx = 20 / np.tan(np.radians(35.0))
    assert np.allclose(np.reshape(info.k, (3, 3)),
                       [[fx, 0, 19.5], [0, fx, 11.5], [0, 0, 1]])
    assert any(_stamp_ns(m) == _stamp_ns(info) for m in images)
    # The frames are the ROS-free renderer's at the published pose (mono8 rounding).
    flight = CameraFlight('texture', 128, (24, 40), random_state=2)  # the same environment
    camera = ForwardCamera(flight.env, (24, 40), 70.0, 12.0, metres_per_pixel=0.1,
                           random_state=2)
    poses = {_stamp_ns(m): m.pose.pose for m in listener.got('odom')}
    checked = 0
    for msg in images:
        pose = poses.get(_stamp_ns(msg))
        if pose is None:
            continue
        yaw = 2 * np.arctan2(pose.orientation.z, pose.orientation.w)
        expected = camera.render((pose.position.x, pose.position.y, pose.position.z, yaw))
        assert np.abs(image_msg_to_gray(msg) - expected).max() <= 1 / 255 + 1e-6
        checked += 1
    assert checked >= 3
