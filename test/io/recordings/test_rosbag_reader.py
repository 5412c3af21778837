# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Round trips through ROS 1 and ROS 2 bags written with rosbags, and their failures."""

import logging
import math

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from snet_ros.io.recordings import RecordingError, RosbagRecording, open_recording

T0 = 1_700_000_000_000_000_000


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_ros2_bag_round_trips_images_and_odometry(kit, tmp_path, ros2_msgs, storage):
    bag = kit.write_ros2_bag(tmp_path / 'bag', storage, kit.camera_and_odometry(ros2_msgs))
    with open_recording(bag) as rec:
        assert isinstance(rec, RosbagRecording)
        assert rec.image_topic == '/cam/image_raw'
        assert rec.motion_topic == '/odom'
        assert rec.topics == {'/cam/image_raw': 'sensor_msgs/msg/Image',
                              '/odom': 'nav_msgs/msg/Odometry'}
        assert rec.n_images == 4
        assert rec.duration_s == pytest.approx(0.3)
        images = list(rec.images())
        poses = list(rec.poses())
    assert [t for t, _ in images] == [T0 + k * 100_000_000 for k in range(4)]
    for k, (_, gray) in enumerate(images):
        assert gray.dtype == np.float32 and gray.shape == (6, 8)
        np.testing.assert_allclose(gray, kit.frame(k) / 255.0, atol=1e-6)
    assert [p.t_ns for p in poses] == [T0 + k * 50_000_000 + 1 for k in range(7)]
    assert poses[3].x == pytest.approx(0.3) and poses[3].y == pytest.approx(-0.6)
    assert poses[3].z == pytest.approx(1.0) and poses[3].yaw == pytest.approx(0.15)


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_ros2_bag_decodes_compressed_images(kit, tmp_path, ros2_msgs, storage):
    items = kit.camera_and_odometry(ros2_msgs, image_topic='/cam/image_raw/compressed',
                                    compressed=True)
    bag = kit.write_ros2_bag(tmp_path / 'bag', storage, items)
    with open_recording(bag) as rec:
        images = list(rec.images())
    assert len(images) == 4
    np.testing.assert_allclose(images[2][1], kit.frame(2) / 255.0, atol=1e-6)


def test_ros2_storage_file_opens_directly(kit, tmp_path, ros2_msgs):
    bag = kit.write_ros2_bag(tmp_path / 'bag', 'mcap', kit.camera_and_odometry(ros2_msgs))
    (mcap,) = bag.glob('*.mcap')
    with open_recording(mcap) as rec:
        assert rec.n_images == 4


def test_header_stamp_zero_falls_back_to_bag_time(kit, tmp_path, ros2_msgs):
    items = [('/cam', 'sensor_msgs/msg/Image', T0 + k, ros2_msgs.image(0, kit.frame(k)))
             for k in range(3)]
    bag = kit.write_ros2_bag(tmp_path / 'bag', 'sqlite3', items)
    with open_recording(bag) as rec:
        assert [t for t, _ in rec.images()] == [T0, T0 + 1, T0 + 2]


def test_ros1_navdata_reads_without_registered_custom_type(kit, tmp_path, ros1_msgs):
    # yaw 90 deg, flying 1 m/s forward (body x) for 1 s -> world +y by 1 m (trapezoid)
    items = []
    for k in range(11):
        t = T0 + k * 100_000_000
        items.append(('/ardrone/navdata', kit.NAVDATA, t,
                      ros1_msgs.navdata(t, 90.0, 1500, 1000.0, 0.0)))
    items.append(('/ardrone/image_raw', 'sensor_msgs/msg/Image', T0,
                  ros1_msgs.image(T0, kit.frame(0))))
    items.sort(key=lambda item: item[2])
    bag = kit.write_ros1_bag(tmp_path / 'drone.bag', items, ros1_msgs.ts)
    # the reader only knows the default ROS 2 store; Navdata comes from the bag's definitions
    assert kit.NAVDATA not in get_typestore(Stores.ROS2_JAZZY).types
    with open_recording(bag) as rec:
        assert rec.motion_topic == '/ardrone/navdata'
        assert rec.topics['/ardrone/navdata'] == kit.NAVDATA
        assert 'Navdata' in rec.picked['motion']
        poses = list(rec.poses())
        assert len(list(rec.images())) == 1
    assert len(poses) == 11
    assert poses[-1].t_ns == T0 + 1_000_000_000
    assert poses[-1].x == pytest.approx(0.0, abs=1e-6)
    assert poses[-1].y == pytest.approx(1.0, abs=1e-6)
    assert poses[-1].z == pytest.approx(1.5)
    assert poses[-1].yaw == pytest.approx(math.pi / 2)


def test_navdata_integration_is_trapezoidal(kit, tmp_path, ros1_msgs):
    # vx ramps 0 -> 1000 mm/s over 1 s at yaw 0: trapezoid gives exactly 0.5 m
    items = [('/ardrone/navdata', kit.NAVDATA, T0 + k * 10**9,
              ros1_msgs.navdata(T0 + k * 10**9, 0.0, 0, 1000.0 * k, 0.0)) for k in range(2)]
    bag = kit.write_ros1_bag(tmp_path / 'ramp.bag', items, ros1_msgs.ts)
    with open_recording(bag) as rec:
        poses = list(rec.poses())
    assert poses[1].x == pytest.approx(0.5)


def test_ros1_bag_round_trips_odometry_and_images(kit, tmp_path, ros1_msgs):
    bag = kit.write_ros1_bag(tmp_path / 'odom.bag', kit.camera_and_odometry(ros1_msgs),
                             ros1_msgs.ts)
    with open_recording(bag) as rec:
        assert rec.image_topic == '/cam/image_raw' and rec.motion_topic == '/odom'
        assert len(list(rec.images())) == 4
        assert len(list(rec.poses())) == 7


def test_auto_pick_prefers_ardrone_names_then_most_messages_then_name(kit, tmp_path,
                                                                      ros2_msgs, caplog):
    items = kit.camera_and_odometry(ros2_msgs, n_images=2, image_topic='/b/image')
    items += kit.camera_and_odometry(ros2_msgs, n_images=2, n_odom=0,
                                     image_topic='/a/image')
    items += kit.camera_and_odometry(ros2_msgs, n_images=3, n_odom=0, image_topic='/c/image',
                                     t0=T0 + 7)
    items.sort(key=lambda item: item[2])
    bag = kit.write_ros2_bag(tmp_path / 'several', 'sqlite3', items)
    with caplog.at_level(logging.INFO), RosbagRecording(bag) as rec:
        assert rec.image_topic == '/c/image'
        assert 'most messages' in rec.picked['image']
    assert '/c/image' in caplog.text

    items = kit.camera_and_odometry(ros2_msgs, n_images=2, image_topic='/a/image')
    items += kit.camera_and_odometry(ros2_msgs, n_images=2, n_odom=0, image_topic='/b/image',
                                     t0=T0 + 3)
    items.sort(key=lambda item: item[2])
    bag = kit.write_ros2_bag(tmp_path / 'tie', 'sqlite3', items)
    with RosbagRecording(bag) as rec:
        assert rec.image_topic == '/a/image'

    items = kit.camera_and_odometry(ros2_msgs, n_images=5, image_topic='/z/image')
    items += kit.camera_and_odometry(ros2_msgs, n_images=1, n_odom=0,
                                     image_topic='/ardrone/image_raw', t0=T0 + 3)
    items.sort(key=lambda item: item[2])
    bag = kit.write_ros2_bag(tmp_path / 'ardrone', 'sqlite3', items)
    with RosbagRecording(bag) as rec:
        assert rec.image_topic == '/ardrone/image_raw'
        assert 'preferred' in rec.picked['image']


def test_absent_topic_lists_the_topics_that_exist(kit, tmp_path, ros2_msgs):
    bag = kit.write_ros2_bag(tmp_path / 'bag', 'sqlite3', kit.camera_and_odometry(ros2_msgs))
    with pytest.raises(RecordingError, match=r"bag: no image topic '/nope'; topics: "
                                             r'/cam/image_raw \(sensor_msgs/msg/Image\), '
                                             r'/odom \(nav_msgs/msg/Odometry\)'):
        with open_recording(bag, image_topic='/nope'):
            pass
    with pytest.raises(RecordingError, match=r"motion topic '/cam/image_raw' is "
                                             r'sensor_msgs/msg/Image'):
        with open_recording(bag, odom_topic='/cam/image_raw'):
            pass


def test_bag_without_motion_says_so_when_poses_are_asked(kit, tmp_path, ros2_msgs):
    bag = kit.write_ros2_bag(tmp_path / 'bag', 'sqlite3',
                             kit.camera_and_odometry(ros2_msgs, n_odom=0))
    with open_recording(bag) as rec:
        assert rec.motion_topic is None
        with pytest.raises(RecordingError, match='no motion topic in the bag; topics: /cam'):
            next(rec.poses())


def test_truncated_ros1_bag_raises_naming_the_file(kit, tmp_path, ros1_msgs):
    bag = kit.write_ros1_bag(tmp_path / 'whole.bag', kit.camera_and_odometry(ros1_msgs),
                             ros1_msgs.ts)
    cut = tmp_path / 'cut.bag'
    data = bag.read_bytes()
    cut.write_bytes(data[:len(data) // 2])
    with pytest.raises(RecordingError, match=r'cut\.bag: ') as info:
        with open_recording(cut) as rec:
            list(rec.images())
            list(rec.poses())
    assert info.value.__cause__ is not None
    assert '\n' not in str(info.value)


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_truncated_ros2_bag_raises_naming_the_file(kit, tmp_path, ros2_msgs, storage):
    bag = kit.write_ros2_bag(tmp_path / 'bag', storage, kit.camera_and_odometry(ros2_msgs))
    (store,) = [p for p in bag.iterdir() if p.suffix in ('.db3', '.mcap')]
    data = store.read_bytes()
    store.write_bytes(data[:len(data) // 2])
    with pytest.raises(RecordingError, match=r'bag: '):
        with open_recording(bag) as rec:
            list(rec.images())
            list(rec.poses())


def test_corrupt_index_of_a_bag_raises_at_open_naming_the_file(kit, tmp_path, ros1_msgs):
    bag = kit.write_ros1_bag(tmp_path / 'bad.bag', kit.camera_and_odometry(ros1_msgs),
                             ros1_msgs.ts)
    data = bytearray(bag.read_bytes())
    data[-300:] = np.random.default_rng(0).integers(0, 256, 300, dtype=np.uint8).tobytes()
    bag.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=r'bad\.bag: cannot open bag'):
        with open_recording(bag):
            pass


def test_corrupt_bytes_inside_a_chunk_raise_while_reading(kit, tmp_path, ros1_msgs):
    bag = kit.write_ros1_bag(tmp_path / 'bad.bag', kit.camera_and_odometry(ros1_msgs),
                             ros1_msgs.ts)
    data = bytearray(bag.read_bytes())
    data[4400:4600] = b'\xff' * 200  # record headers in the first chunk, index intact
    bag.write_bytes(bytes(data))
    with open_recording(bag) as rec:
        with pytest.raises(RecordingError, match=r'bad\.bag: truncated or corrupt bag while '
                                                 r'reading /cam/image_raw message 0'):
            list(rec.images())


def test_garbage_file_with_bag_suffix_raises(tmp_path):
    bag = tmp_path / 'noise.bag'
    bag.write_bytes(b'not a bag at all' * 10)
    with pytest.raises(RecordingError, match=r'noise\.bag: cannot open bag'):
        with open_recording(bag):
            pass


def test_unsupported_encoding_raises_naming_topic_and_message(kit, tmp_path, ros2_msgs):
    msg = ros2_msgs.image(T0, kit.frame(0))
    msg.encoding = 'yuv422'
    bag = kit.write_ros2_bag(tmp_path / 'bag', 'sqlite3',
                             [('/cam', 'sensor_msgs/msg/Image', T0, msg)])
    with open_recording(bag) as rec:
        with pytest.raises(RecordingError, match=r"/cam message 0: unsupported .*'yuv422'"):
            list(rec.images())


def test_nan_odometry_raises(kit, tmp_path, ros2_msgs):
    items = [('/odom', 'nav_msgs/msg/Odometry', T0 + k,
              ros2_msgs.odometry(T0 + k, float('nan') if k else 0.0, 0.0, 0.0, 0.0))
             for k in range(2)]
    bag = kit.write_ros2_bag(tmp_path / 'bag', 'sqlite3', items)
    with open_recording(bag) as rec:
        with pytest.raises(RecordingError, match=r'/odom message 1'):
            list(rec.poses())


@pytest.mark.parametrize('stamps, what', [((3, 2), 'goes backwards'), ((3, 3), 'repeats')])
def test_image_stamps_going_backwards_or_repeating_raise(kit, tmp_path, ros2_msgs, stamps, what):
    items = [('/cam', 'sensor_msgs/msg/Image', T0 + k, ros2_msgs.image(T0 + s, kit.frame(k)))
             for k, s in enumerate(stamps)]
    bag = kit.write_ros2_bag(tmp_path / 'bag', 'sqlite3', items)
    with open_recording(bag) as rec:
        with pytest.raises(RecordingError, match=f'time {what} in /cam at message 1'):
            list(rec.images())


def test_reading_outside_the_with_block_raises(kit, tmp_path, ros2_msgs):
    bag = kit.write_ros2_bag(tmp_path / 'bag', 'sqlite3', kit.camera_and_odometry(ros2_msgs))
    with open_recording(bag) as rec:
        pass
    with pytest.raises(RecordingError, match='not open'):
        next(rec.images())
