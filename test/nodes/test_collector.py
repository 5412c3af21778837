# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The collector node in its own process: MAVLink vs odometry, bad input, encodings."""

import json
import math
import socket
import time

from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import String

from snet_ros.io.images import image_fields
from snet_ros.io.triplet_msg import decode
from snet_ros.sim.world import CameraFlight

T0_NS = 1000 * 1_000_000_000
FRAME_NS = 250_000_000  # 4 frames per second of stamps, dt = 0.5 s keeps every other one


def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


def _stamp(msg, t_ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    return msg


def _image_msg(img, t_ns, encoding='mono8'):
    msg = Image(**image_fields(img, encoding))
    msg.header.frame_id = 'camera'
    return _stamp(msg, t_ns)


def _odom_msg(enu, t_ns):
    x, y, z, yaw = enu
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
    msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = x, y, z
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return _stamp(msg, t_ns)


def _wait_matched(listener, pub, n, procs):
    listener.wait_for(lambda: pub.get_subscription_count() >= n, 30,
                      f'{n} subscribers of {pub.topic_name}', procs)


def test_mavlink_stream_gives_the_same_triplets_as_odometry(node_procs, listener):
    from pymavlink import mavutil

    port = _free_udp_port()
    common = {'retina_height': 8, 'retina_width': 8, 'warmup': 15, 'status_period_s': 0.5}
    node_procs.start('odom', 'collector_node', common, remaps=['snet/triplets:=odom/triplets',
                                                               '__node:=collector_odom'])
    node_procs.start('mav', 'collector_node', {
        **common, 'mavlink_url': f'udpin:127.0.0.1:{port}', 'mavlink_time_base': 'boot',
        'mavlink_time_offset_s': T0_NS / 1e9}, remaps=['snet/triplets:=mav/triplets',
                                                       '__node:=collector_mav'])
    for topic in ('odom/triplets', 'mav/triplets'):
        listener.record(Image, topic)
    image_pub = listener.node.create_publisher(Image, 'camera/image_raw', QoSProfile(depth=100))
    odom_pub = listener.node.create_publisher(Odometry, 'odom', QoSProfile(depth=100))
    _wait_matched(listener, image_pub, 2, node_procs)
    _wait_matched(listener, odom_pub, 1, node_procs)
    sender = mavutil.mavlink_connection(f'udpout:127.0.0.1:{port}', source_system=1)
    flight = CameraFlight(flight='random', env_size=128, camera_shape=(24, 24), max_dyaw=0.2,
                          random_state=3)
    n_frames = 2 * 60
    # UDP drops whatever is sent before the collector's socket reads: repeat the first pose
    # until the MAVLink collector has seen it, so that both collectors start from frame 0
    # (the repeats carry the same time stamp, and the pose track drops the duplicates).
    listener.record(String, 'snet/collector_status')
    x, y, z, yaw = flight.frame(0.0)[1].enu

    def mavlink_seen():
        for msg in reversed(listener.got('snet/collector_status')):
            counts = json.loads(msg.data).get('mavlink')
            if counts is not None and counts['LOCAL_POSITION_NED'] > 0 and counts['ATTITUDE'] > 0:
                return True
        sender.mav.attitude_send(0, 0.0, 0.0, math.pi / 2 - yaw, 0.0, 0.0, 0.0)
        sender.mav.local_position_ned_send(0, y, x, -z, 0.0, 0.0, 0.0)
        time.sleep(0.05)
        return False
    listener.wait_for(mavlink_seen, 20, 'the MAVLink collector reading UDP', node_procs)
    for k in range(n_frames):
        t = T0_NS + k * FRAME_NS
        img, st = flight.frame((t - T0_NS) / 1e9)
        x, y, z, yaw = st.enu
        boot_ms = (t - T0_NS) // 1_000_000
        # NED: north = y_enu, east = x_enu, down = -z_enu, yaw clockwise from north
        sender.mav.attitude_send(boot_ms, 0.0, 0.0, math.pi / 2 - yaw, 0.0, 0.0, 0.0)
        sender.mav.local_position_ned_send(boot_ms, y, x, -z, 0.0, 0.0, 0.0)
        odom_pub.publish(_odom_msg(st.enu, t))
        image_pub.publish(_image_msg(img, t))
        time.sleep(0.03)
    expected = n_frames // 2 - 2  # pairs of kept frames whose poses have both arrived
    # Under load a best-effort image or a UDP datagram can be lost, and then one collector
    # misses a triplet the other has: what must hold is that every frame both turned into a
    # triplet gave the same triplet, for most of the frames.
    enough = int(0.8 * expected)

    def counts():
        return [len(listener.got(t)) for t in ('odom/triplets', 'mav/triplets')]

    listener.wait_for(lambda: min(counts()) >= enough, 60,
                      f'{enough} of {expected} triplets from both collectors', node_procs)
    deadline = time.monotonic() + 5.0        # let the last ones arrive; not required
    while min(counts()) < expected and time.monotonic() < deadline:
        time.sleep(0.1)
    by_odom = {t.stamp_ns: t for t in map(decode, listener.got('odom/triplets'))}
    by_mav = {t.stamp_ns: t for t in map(decode, listener.got('mav/triplets'))}
    common = sorted(set(by_odom) & set(by_mav))
    assert len(common) >= enough, (len(by_odom), len(by_mav), len(common))
    assert len({by_odom[t].action for t in common}) > 4
    for t in common:
        a, b = by_odom[t], by_mav[t]
        assert a.action == b.action
        np.testing.assert_array_equal(a.i0, b.i0)
        np.testing.assert_array_equal(a.i1, b.i1)
        # MAVLink carries float32 positions and angles
        np.testing.assert_allclose(a.motion, b.motion, atol=1e-4)
    assert node_procs.alive('odom') and node_procs.alive('mav')


def _start_fed_collector(node_procs, listener, warmup):
    """Start a 6x6 collector, record its outputs; return the image and odom publishers."""
    node_procs.start('collector', 'collector_node', {
        'retina_height': 6, 'retina_width': 6, 'warmup': warmup, 'status_period_s': 0.3})
    listener.record(Image, 'snet/triplets')
    listener.record(String, 'snet/collector_status')
    image_pub = listener.node.create_publisher(Image, 'camera/image_raw', QoSProfile(depth=200))
    odom_pub = listener.node.create_publisher(Odometry, 'odom', QoSProfile(depth=200))
    _wait_matched(listener, image_pub, 1, node_procs)
    _wait_matched(listener, odom_pub, 1, node_procs)
    return image_pub, odom_pub


def test_collector_counts_bad_input_and_keeps_running(node_procs, listener, json_status):
    image_pub, odom_pub = _start_fed_collector(node_procs, listener, warmup=5)
    flight = CameraFlight(flight='xy', env_size=64, camera_shape=(12, 12), random_state=1)
    encodings = ['mono8', 'rgb8', 'bgr8', 'mono16', '32FC1']
    sent = {}   # stamp -> the good image message sent with it

    def send(k, t, image=None, pose=None, encoding=None):
        img, st = flight.frame(k * 0.25)
        odom_pub.publish(pose if pose is not None else _odom_msg(st.enu, t))
        if image is None:
            image = sent[t] = _image_msg(img, t, encoding or encodings[k % len(encodings)])
        image_pub.publish(image)
        time.sleep(0.03)

    k = 0
    for _ in range(30):  # 30 good frames of all encodings
        send(k, T0_NS + k * FRAME_NS)
        k += 1
    t = T0_NS + k * FRAME_NS
    bad = _image_msg(np.zeros((12, 12)), t)
    bad.step = 5  # step < width
    send(k, t, image=bad)
    bad = _image_msg(np.zeros((12, 12)), t + 1)
    bad.data = bytes(10)  # too short for its size
    send(k, t + 1, image=bad)
    bad = _image_msg(np.zeros((12, 12)), t + 2)
    bad.encoding = '16SC3'
    send(k, t + 2, image=bad)
    nan_pose = _odom_msg((math.nan, 0.0, 1.0, 0.0), t + 3)
    inf_pose = _odom_msg((0.0, math.inf, 1.0, 0.0), t + 4)
    send(k, t + 3, pose=nan_pose)
    send(k, t + 4, pose=inf_pose)
    k += 12  # a 3 s gap in both streams
    for _ in range(10):
        send(k, T0_NS + k * FRAME_NS)
        k += 1
    back = T0_NS - 100 * 1_000_000_000  # a looping bag: back 100 s
    for j in range(20):
        send(k + j, back + j * FRAME_NS)

    def counted():
        s = json_status(listener.got('snet/collector_status'))
        return (s.get('n_malformed_images', 0) >= 3 and s.get('n_bad_poses', 0) >= 2
                and s.get('n_gaps', 0) >= 1 and s.get('n_time_backwards', 0) >= 1
                and any(decode(m).stamp_ns < T0_NS for m in listener.got('snet/triplets')))

    listener.wait_for(counted, 30, 'the bad input counted and triplets after the loop',
                      node_procs)
    status = json_status(listener.got('snet/collector_status'))
    assert status['n_malformed_images'] == 3
    assert status['n_bad_poses'] == 2
    assert status['n_bad_images'] == 0  # all five encodings decoded
    assert node_procs.alive('collector')
    log = node_procs.log('collector')
    assert 'malformed image' in log and 'went back' in log
    # Pixel values: each triplet's images are the retinas of the frames sent at its stamps,
    # whatever their encoding.
    trips = [decode(m) for m in listener.got('snet/triplets')]
    assert len(trips) >= 10
    seen = set()
    for trip in trips:
        t1, t0 = trip.stamp_ns, trip.stamp_ns - int(round(trip.dt_s * 1e9))
        np.testing.assert_allclose(trip.i1, _expected_retina(sent[t1], (6, 6)), atol=1e-6)
        seen.add(sent[t1].encoding)
        if t0 in sent:
            np.testing.assert_allclose(trip.i0, _expected_retina(sent[t0], (6, 6)), atol=1e-6)
    assert seen == set(encodings)


def _expected_gray(msg):
    """Gray values of an Image computed from its bytes, without the package's decoder."""
    raw = bytes(msg.data)
    if msg.encoding == 'mono8':
        return np.frombuffer(raw, np.uint8).reshape(msg.height, msg.width) / 255.0
    if msg.encoding in ('rgb8', 'bgr8'):
        px = np.frombuffer(raw, np.uint8).reshape(msg.height, msg.width, 3) / 255.0
        r, g, b = (px[..., 0], px[..., 1], px[..., 2]) if msg.encoding == 'rgb8' else \
            (px[..., 2], px[..., 1], px[..., 0])
        return 0.299 * r + 0.587 * g + 0.114 * b      # ITU-R BT.601
    if msg.encoding == 'mono16':
        return np.frombuffer(raw, '<u2').reshape(msg.height, msg.width) / 65535.0
    assert msg.encoding == '32FC1'
    return np.clip(np.frombuffer(raw, '<f4').reshape(msg.height, msg.width), 0.0, 1.0)


def _expected_retina(msg, shape):
    import cv2

    # INTER_AREA, the collector's default interpolation
    return cv2.resize(_expected_gray(msg).astype(np.float64), shape[::-1],
                      interpolation=cv2.INTER_AREA).reshape(-1)


@pytest.mark.parametrize('transport', ['compressed'])
def test_collector_reads_compressed_images(node_procs, listener, transport):
    import cv2
    from sensor_msgs.msg import CompressedImage

    node_procs.start('collector', 'collector_node', {
        'image_transport': transport, 'retina_height': 6, 'retina_width': 6, 'warmup': 5})
    listener.record(Image, 'snet/triplets')
    pub = listener.node.create_publisher(CompressedImage, 'camera/image_raw/compressed',
                                         QoSProfile(depth=100))
    odom_pub = listener.node.create_publisher(Odometry, 'odom', QoSProfile(depth=100))
    _wait_matched(listener, pub, 1, node_procs)
    _wait_matched(listener, odom_pub, 1, node_procs)
    flight = CameraFlight(flight='xy', env_size=64, camera_shape=(12, 12), random_state=1)
    frames = {}
    for k in range(30):
        t = T0_NS + k * FRAME_NS
        img, st = flight.frame(k * 0.25)
        odom_pub.publish(_odom_msg(st.enu, t))
        frames[t] = np.rint(img * 255).astype(np.uint8)
        ok, png = cv2.imencode('.png', frames[t])
        pub.publish(_stamp(CompressedImage(format='png', data=png.tobytes()), t))
        time.sleep(0.03)
    listener.wait_for(lambda: len(listener.got('snet/triplets')) >= 10, 20, 'triplets',
                      node_procs)
    trips = [decode(m) for m in listener.got('snet/triplets')]
    assert trips[0].retina_shape == (6, 6)
    # PNG is lossless: the retinas are those of the 8-bit frames that were sent.
    for trip in trips:
        t0 = trip.stamp_ns - int(round(trip.dt_s * 1e9))
        for got, t in ((trip.i1, trip.stamp_ns), (trip.i0, t0)):
            expected = cv2.resize(frames[t] / 255.0, (6, 6), interpolation=cv2.INTER_AREA)
            np.testing.assert_allclose(got, expected.reshape(-1), atol=1e-6)


def test_collector_reloads_its_quantiser_after_a_restart(node_procs, listener, json_status,
                                                         tmp_path):
    # First run: 20 warm-up pairs fit the quantiser, which is saved to quantiser_path. After a
    # restart with the same path the collector skips the warm-up (11 new pairs are fewer than
    # 20) and gives the same moves the same action ids. Frames come every dt (0.5 s), so every
    # frame is kept whichever one a run sees first (a best-effort frame can be lost).
    path = tmp_path / 'quantiser.npz'
    params = {'retina_height': 6, 'retina_width': 6, 'warmup': 20, 'status_period_s': 0.3,
              'quantiser_path': str(path)}
    flight = CameraFlight(flight='xy', env_size=64, camera_shape=(12, 12), n_levels=3,
                          random_state=2)
    listener.record(Image, 'snet/triplets', QoSProfile(depth=200))
    listener.record(String, 'snet/collector_status')
    image_pub = listener.node.create_publisher(Image, 'camera/image_raw', QoSProfile(depth=200))
    odom_pub = listener.node.create_publisher(Odometry, 'odom', QoSProfile(depth=200))

    def run(frames):
        node_procs.start('collector', 'collector_node', params)
        _wait_matched(listener, image_pub, 1, node_procs)
        _wait_matched(listener, odom_pub, 1, node_procs)
        for k in frames:
            t = T0_NS + k * 500_000_000
            img, st = flight.frame(k * 0.5)
            odom_pub.publish(_odom_msg(st.enu, t))
            image_pub.publish(_image_msg(img, t))
            time.sleep(0.03)

    run(range(40))       # 39 pairs: 20 for the warm-up, then triplets flow
    listener.wait_for(lambda: len(listener.got('snet/triplets')) >= 25 and path.exists(), 30,
                      'triplets and the saved quantiser', node_procs)
    first = {t.stamp_ns: t for t in map(decode, listener.got('snet/triplets'))}
    assert node_procs.stop('collector') == 0
    listener.messages['snet/triplets'].clear()
    listener.messages['snet/collector_status'].clear()

    run(range(10, 22))   # a replay of 12 frames: 11 pairs, under the 20 of a warm-up
    listener.wait_for(lambda: len(listener.got('snet/triplets')) >= 5, 30,
                      'triplets without a warm-up', node_procs)
    assert 'quantiser loaded' in node_procs.log('collector')
    listener.wait_for(lambda: 'warmup_buffered' in json_status(
        listener.got('snet/collector_status')), 10, 'a status', node_procs)
    assert json_status(listener.got('snet/collector_status'))['warmup_buffered'] == 0
    again = {t.stamp_ns: t for t in map(decode, listener.got('snet/triplets'))}
    common = set(first) & set(again)
    assert len(common) >= 5, (sorted(first), sorted(again))
    n_actions = max(f.n_actions for f in first.values())   # with the ids added after warm-up
    for t in common:
        assert again[t].action == first[t].action
        assert again[t].n_actions == n_actions
        np.testing.assert_array_equal(again[t].i1, first[t].i1)


def test_a_pair_across_a_dropped_frame_carries_its_own_interval(node_procs, listener,
                                                                json_status):
    # The pairer keeps the next frame after a drop (up to max_gap_factor * dt_s later); the
    # triplet must say how long its move took, not the nominal dt_s.
    image_pub, odom_pub = _start_fed_collector(node_procs, listener, warmup=2)
    flight = CameraFlight(flight='xy', env_size=64, camera_shape=(12, 12), random_state=2)
    # Matched on our side is not yet on the collector's: prime with a frame 60 s earlier (a
    # gap, so it pairs with nothing) until the collector has counted one.
    img, st = flight.frame(0.0)
    for _ in range(100):
        odom_pub.publish(_odom_msg(st.enu, T0_NS - 60_000_000_000))
        image_pub.publish(_image_msg(img, T0_NS - 60_000_000_000))
        if json_status(listener.got('snet/collector_status')).get('n_images', 0) >= 1:
            break
        time.sleep(0.2)
    # frames every 0.5 s of stamps, the one at 1.5 s dropped: the pair (1.0, 2.0) spans 1.0 s
    seconds = [0.0, 0.5, 1.0, 2.0, 2.5, 3.0]
    for t_s in seconds:
        img, st = flight.frame(t_s)
        t = T0_NS + int(round(t_s * 1e9))
        odom_pub.publish(_odom_msg(st.enu, t))
        image_pub.publish(_image_msg(img, t))
        time.sleep(0.05)
    img, st = flight.frame(3.5)   # poses must cover the last frame's stamp
    odom_pub.publish(_odom_msg(st.enu, T0_NS + 3_500_000_000))
    listener.wait_for(lambda: len(listener.got('snet/triplets')) >= 5, 30,
                      '5 triplets', node_procs)
    got = {decode(m).stamp_ns: decode(m).dt_s for m in listener.got('snet/triplets')}
    expected = {T0_NS + int(t * 1e9): dt for t, dt in
                ((0.5, 0.5), (1.0, 0.5), (2.0, 1.0), (2.5, 0.5), (3.0, 0.5))}
    assert got == expected
