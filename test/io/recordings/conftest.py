# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Builders of small recordings (ROS 1 / ROS 2 bags, CSV logs, pose folders) in tmp_path."""

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from snet_ros.io.recordings.ardrone import NAVDATA_MSG
from snet_ros.io.recordings.ardrone import NAVDATA_TYPE as NAVDATA


def frame(k, height=6, width=8):
    """Return a small uint8 test frame whose top-left pixel is ``10 * k``."""
    img = (np.arange(height * width, dtype=np.uint16).reshape(height, width) * 3 % 256)
    img = img.astype(np.uint8)
    img[0, 0] = (10 * k) % 256
    return img


class Msgs:
    """Message constructors over one typestore."""

    def __init__(self, typestore):
        self.ts = typestore
        self.t = typestore.types

    def header(self, t_ns, frame_id='cam'):
        stamp = self.t['builtin_interfaces/msg/Time'](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        header = self.t['std_msgs/msg/Header']
        if 'seq' in self.ts.fielddefs['std_msgs/msg/Header'][1][0]:  # ROS 1 Header
            return header(seq=0, stamp=stamp, frame_id=frame_id)
        return header(stamp=stamp, frame_id=frame_id)

    def image(self, t_ns, img, encoding='mono8'):
        height, width = img.shape[:2]
        data = np.ascontiguousarray(img).reshape(-1).view(np.uint8)
        return self.t['sensor_msgs/msg/Image'](
            header=self.header(t_ns), height=height, width=width, encoding=encoding,
            is_bigendian=0, step=data.size // height, data=data)

    def compressed(self, t_ns, img):
        ok, buf = cv2.imencode('.png', img)
        assert ok
        return self.t['sensor_msgs/msg/CompressedImage'](
            header=self.header(t_ns), format='png', data=buf.reshape(-1))

    def odometry(self, t_ns, x, y, z, yaw):
        t = self.t
        pose = t['geometry_msgs/msg/Pose'](
            position=t['geometry_msgs/msg/Point'](x=x, y=y, z=z),
            orientation=t['geometry_msgs/msg/Quaternion'](
                x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))
        cov = np.zeros(36)
        twist = t['geometry_msgs/msg/Twist'](
            linear=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
            angular=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0))
        return t['nav_msgs/msg/Odometry'](
            header=self.header(t_ns, 'odom'), child_frame_id='base_link',
            pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=cov),
            twist=t['geometry_msgs/msg/TwistWithCovariance'](twist=twist, covariance=cov))

    def navdata(self, t_ns, rot_z_deg, altd_mm, vx_mms, vy_mms):
        empty_u = np.zeros(0, dtype=np.uint32)
        empty_f = np.zeros(0, dtype=np.float32)
        return self.t[NAVDATA](
            header=self.header(t_ns, 'ardrone_base_link'), batteryPercent=80.0, state=3,
            magX=0, magY=0, magZ=0, pressure=0, temp=0, wind_speed=0.0, wind_angle=0.0,
            wind_comp_angle=0.0, rotX=0.0, rotY=0.0, rotZ=rot_z_deg, altd=altd_mm, vx=vx_mms,
            vy=vy_mms, vz=0.0, ax=0.0, ay=0.0, az=1.0, motor1=0, motor2=0, motor3=0, motor4=0,
            tags_count=0, tags_type=empty_u, tags_xc=empty_u, tags_yc=empty_u,
            tags_width=empty_u, tags_height=empty_u, tags_orientation=empty_f,
            tags_distance=empty_f, tm=0.0)


def write_ros2_bag(path, storage, items):
    """Write ``items`` = [(topic, msgtype, t_bag_ns, msg)] to a ROS 2 bag (version 9)."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    plugin = {'sqlite3': StoragePlugin.SQLITE3, 'mcap': StoragePlugin.MCAP}[storage]
    with Writer2(path, version=9, storage_plugin=plugin) as writer:
        conns = {}
        for topic, msgtype, t_bag, msg in items:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            writer.write(conns[topic], t_bag, ts.serialize_cdr(msg, msgtype))
    return path


def write_ros1_bag(path, items, typestore):
    """Write ``items`` = [(topic, msgtype, t_bag_ns, msg)] to a ROS 1 bag."""
    with Writer1(path) as writer:
        conns = {}
        for topic, msgtype, t_bag, msg in items:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=typestore)
            writer.write(conns[topic], t_bag, typestore.serialize_ros1(msg, msgtype))
    return path


@pytest.fixture
def ros2_msgs():
    return Msgs(get_typestore(Stores.ROS2_JAZZY))


@pytest.fixture
def ros1_msgs():
    """ROS 1 Noetic messages plus ardrone_autonomy/msg/Navdata registered from its .msg."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg(NAVDATA_MSG, NAVDATA))
    return Msgs(ts)


def camera_and_odometry(msgs, n_images=4, n_odom=7, t0=1_700_000_000_000_000_000,
                        image_topic='/cam/image_raw', compressed=False):
    """Items for a bag: images every 100 ms and odometry every 50 ms (stamped = bag time)."""
    items = []
    for k in range(n_images):
        t = t0 + k * 100_000_000
        if compressed:
            items.append((image_topic, 'sensor_msgs/msg/CompressedImage', t,
                          msgs.compressed(t, frame(k))))
        else:
            items.append((image_topic, 'sensor_msgs/msg/Image', t, msgs.image(t, frame(k))))
    for k in range(n_odom):
        t = t0 + k * 50_000_000 + 1
        items.append(('/odom', 'nav_msgs/msg/Odometry', t,
                      msgs.odometry(t, 0.1 * k, -0.2 * k, 1.0, 0.05 * k)))
    items.sort(key=lambda item: item[2])
    return items


@pytest.fixture
def kit():
    """Return the builders above, for tests (conftest is not importable in importlib mode)."""
    return SimpleNamespace(frame=frame, write_ros1_bag=write_ros1_bag,
                           write_ros2_bag=write_ros2_bag,
                           camera_and_odometry=camera_and_odometry, NAVDATA=NAVDATA)
