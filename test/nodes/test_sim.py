# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The sim node publishes the frames, poses and object that CameraFlight renders offline.

Checked for every encoding, the compressed output, the rz flight and the object schedule.
Frame ``k`` is stamped ``since_ns + k * period`` (``since_ns`` from ``sim/environment``), so
each received message is matched to its frame and compared with the offline rendering of the
same flight (same parameters and seed).
"""

import json
import math

import cv2
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import String

from snet_ros.sim.world import CameraFlight

pytestmark = pytest.mark.slow

RATE_HZ, TIME_SCALE = 20.0, 5.0
PERIOD_NS = int(round(1e9 * TIME_SCALE / RATE_HZ))     # 0.25 s of flight per frame
N_FRAMES = 24
BASE = {'camera_width': 20, 'camera_height': 16, 'camera_rate_hz': RATE_HZ,
        'time_scale': TIME_SCALE, 'env_size': 128, 'seed': 3}


def _flight(params):
    p = {**BASE, **params}
    return CameraFlight(
        'texture', p['env_size'], (p['camera_height'], p['camera_width']),
        p.get('flight', 'random'), max_step_px=p.get('max_step_px', 8.0),
        max_dyaw=p.get('max_dyaw', 0.3), max_dz=p.get('max_dz', 0.5),
        n_levels=p.get('n_levels', 4), object_enabled=p.get('object_enabled', False),
        object_start_s=p.get('object_start_s', 0.0), object_on_s=p.get('object_on_s', 3.0),
        object_off_s=p.get('object_off_s', 3.0), object_size_px=p.get('object_size_px', 16),
        random_state=p['seed'])


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _run_sim(node_procs, listener, params):
    """Start the sim with ``params``; return ``(frames by index, flight offline)``."""
    best_effort = QoSProfile(depth=200, reliability=ReliabilityPolicy.BEST_EFFORT)
    listener.record(Image, 'camera/image_raw', best_effort)
    listener.record(CompressedImage, 'camera/image_raw/compressed', best_effort)
    listener.record(Odometry, 'odom', QoSProfile(depth=200))
    listener.record(PointStamped, 'sim/object', QoSProfile(depth=200))
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    listener.record(String, 'sim/environment', latched)
    node_procs.start('sim', 'sim_node', {**BASE, **params})
    listener.wait_for(lambda: len(listener.got('odom')) >= N_FRAMES, 60, f'{N_FRAMES} frames',
                      node_procs)
    assert node_procs.alive('sim'), node_procs.log('sim')
    node_procs.stop('sim')
    env = json.loads(listener.got('sim/environment')[-1].data)
    assert env['environment'] == 'texture' and env['frame'] == 0
    since = env['since_ns']

    def index(msg):
        k, rest = divmod(_stamp_ns(msg) - since, PERIOD_NS)
        assert rest == 0, 'stamps are exact multiples of the frame period'
        return k

    frames = {}
    for topic in ('camera/image_raw', 'camera/image_raw/compressed', 'odom', 'sim/object'):
        for msg in listener.got(topic):
            frames.setdefault(index(msg), {})[topic] = msg
    return frames, _flight(params)


def _pixels(msg):
    """Return the raw pixel array of an Image, as its encoding stores it."""
    dtype = {'mono8': np.uint8, 'rgb8': np.uint8, 'bgr8': np.uint8, 'mono16': '<u2',
             '32FC1': '<f4'}[msg.encoding]
    arr = np.frombuffer(bytes(msg.data), dtype=dtype)
    channels = 3 if msg.encoding in ('rgb8', 'bgr8') else 1
    assert msg.step == msg.width * channels * arr.itemsize
    return arr.reshape(msg.height, msg.width, channels).squeeze(-1) if channels == 1 else \
        arr.reshape(msg.height, msg.width, channels)


@pytest.mark.parametrize('encoding', ['mono8', 'bgr8', 'mono16', '32FC1'])
def test_every_encoding_carries_the_rendered_frame(node_procs, listener, encoding):
    frames, flight = _run_sim(node_procs, listener, {'encoding': encoding, 'flight': 'xy'})
    seen = [k for k, f in frames.items() if 'camera/image_raw' in f]
    assert len(seen) >= N_FRAMES // 2
    for k in seen:
        msg = frames[k]['camera/image_raw']
        assert msg.encoding == encoding and (msg.height, msg.width) == (16, 20)
        assert msg.header.frame_id == 'camera'
        img, _ = flight.frame(k * PERIOD_NS * 1e-9)
        pix = _pixels(msg)
        if encoding == '32FC1':
            np.testing.assert_allclose(pix, img.astype(np.float32), rtol=0, atol=0)
        elif encoding == 'mono16':
            np.testing.assert_array_equal(pix, np.rint(img * 65535).astype(np.uint16))
        else:
            expected = np.rint(img * 255).astype(np.uint8)
            if encoding == 'bgr8':
                for c in range(3):          # a gray camera: the same value in every channel
                    np.testing.assert_array_equal(pix[..., c], expected)
            else:
                np.testing.assert_array_equal(pix, expected)
    assert not any('camera/image_raw/compressed' in f for f in frames.values())


def test_rz_flight_with_compressed_output_and_the_object_schedule(node_procs, listener):
    params = {'flight': 'rz', 'encoding': 'rgb8', 'publish_compressed': True, 'n_levels': 3,
              'max_dyaw': 0.3, 'max_dz': 0.5, 'object_enabled': True, 'object_start_s': 1.0,
              'object_on_s': 1.0, 'object_off_s': 1.0, 'object_size_px': 5}
    frames, flight = _run_sim(node_procs, listener, params)
    states = {}
    for k, f in sorted(frames.items()):
        img, st = flight.frame(k * PERIOD_NS * 1e-9)
        states[k] = st
        expected = np.rint(img * 255).astype(np.uint8)
        if 'camera/image_raw' in f:
            rgb = _pixels(f['camera/image_raw'])
            for c in range(3):
                np.testing.assert_array_equal(rgb[..., c], expected)
        if 'camera/image_raw/compressed' in f:
            cmsg = f['camera/image_raw/compressed']
            assert 'png' in cmsg.format
            png = cv2.imdecode(np.frombuffer(bytes(cmsg.data), np.uint8), cv2.IMREAD_UNCHANGED)
            np.testing.assert_array_equal(png, expected)     # lossless: the same gray values
        if 'odom' in f:
            pose = f['odom'].pose.pose
            x, y, z, yaw = st.enu
            assert (pose.position.x, pose.position.y, pose.position.z) == pytest.approx(
                (x, y, z), abs=1e-12)
            assert 2 * math.atan2(pose.orientation.z, pose.orientation.w) == pytest.approx(
                yaw, abs=1e-9)
            assert f['odom'].header.frame_id == 'odom' and f['odom'].child_frame_id == \
                'base_link'
        if 'sim/object' in f:
            obj = f['sim/object'].point
            assert obj.z == (1.0 if st.object_visible else 0.0), k
            if st.object_visible:
                assert (obj.x, obj.y) == pytest.approx(st.object_xy, abs=1e-9)
    assert sum('camera/image_raw/compressed' in f for f in frames.values()) >= N_FRAMES // 2
    # rz: yaw and altitude change, the position does not.
    odom = [frames[k]['odom'].pose.pose for k in sorted(frames) if 'odom' in frames[k]]
    assert len({(round(p.position.x, 9), round(p.position.y, 9)) for p in odom}) == 1
    assert len({round(p.position.z, 6) for p in odom}) >= 2
    assert len({round(p.orientation.z, 6) for p in odom}) >= 2
    # The object schedule: hidden for the first second, then 1 s on, 1 s off.
    visible = {k: frames[k]['sim/object'].point.z > 0.5 for k in frames if 'sim/object' in
               frames[k]}
    for k, vis in visible.items():
        t = k * PERIOD_NS * 1e-9
        assert vis == (t >= 1.0 and (t - 1.0) % 2.0 < 1.0), (k, t)
    assert any(visible.values()) and not all(visible.values())
