# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The sample recordings of bags/: small, deterministic, in the documented layouts."""

from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from snet_ros.io.recordings import open_recording
from snet_ros.sim import make_environment
from snet_ros.tools import make_sample_bags as samples

BAGS = Path(__file__).resolve().parents[2] / 'bags'


def _size(path):
    return sum(p.stat().st_size for p in path.rglob('*') if p.is_file()) if path.is_dir() \
        else path.stat().st_size


@pytest.fixture(scope='module')
def env():
    return make_environment('texture', 256, random_state=0)


def test_shipped_samples_exist_and_are_under_5_mb_in_total():
    paths = [BAGS / samples.ARDRONE_BAG, BAGS / samples.MCAP_BAG, BAGS / samples.FORWARD_BAG]
    assert all(p.exists() for p in paths)
    assert _size(BAGS) < 5_000_000
    readme = (BAGS / 'README.md').read_text()
    assert 'make_sample_bags' in readme and samples.FORWARD_BAG in readme


def test_forward_sample_has_the_driver_topics_and_what_the_oracle_needs():
    from snet_ros.experiments.forward import geometry_from_recording
    with AnyReader([BAGS / samples.FORWARD_BAG]) as reader:
        topics = {name: info.msgtype for name, info in reader.topics.items()}
    assert topics == {'/ardrone/front/image_raw/compressed': 'sensor_msgs/msg/CompressedImage',
                      '/ardrone/front/camera_info': 'sensor_msgs/msg/CameraInfo',
                      '/tf_static': 'tf2_msgs/msg/TFMessage',
                      '/ardrone/navdata': samples.NAVDATA_TYPE}
    geo = geometry_from_recording(BAGS / samples.FORWARD_BAG)
    assert geo.shape == samples.FORWARD_SHAPE
    assert geo.pitch_deg == pytest.approx(samples.FORWARD_PITCH_DEG, abs=1e-6)
    assert geo.hfov_deg == pytest.approx(samples.FORWARD_HFOV_DEG, abs=1e-6)
    with open_recording(BAGS / samples.FORWARD_BAG) as rec:
        n = sum(1 for _ in rec.images())
    assert n == samples.FORWARD_DURATION_S * samples.FPS + 1


def test_forward_flight_is_parameterised_and_mostly_flies_forward():
    fast = samples.forward_flight(60.0, seed=2, speed_m_s=3.0)
    t = np.arange(0.0, 60.0, 0.5)
    vx, vy, _ = fast.body_velocity(t)
    speed = np.hypot(vx, vy)
    assert np.median(speed) == pytest.approx(3.0, rel=0.05)
    assert np.mean(vx > 0.5 * speed) > 0.5            # forward legs dominate
    other = samples.forward_flight(60.0, seed=3)
    assert not np.allclose(other.pose(t)[0], samples.forward_flight(60.0, seed=2).pose(t)[0])
    with pytest.raises(ValueError, match='cruise_ms'):
        samples.forward_flight(10.0, speed_m_s=0.0)


def test_forward_bag_with_the_object_records_its_ground_truth(tmp_path, env):
    bag = samples.write_forward_bag(tmp_path / 'f.bag', 8.0, seed=4, object=True, ground=env)
    with AnyReader([bag]) as reader:
        conn = [c for c in reader.connections if c.topic == '/sim/object']
        visible = [reader.deserialize(raw, c.msgtype).point.z
                   for c, _, raw in reader.messages(connections=conn)]
    with open_recording(bag) as rec:
        frames = [g for _, g in rec.images()]
    assert len(visible) == len(frames) == 33
    assert 0 < sum(visible) < len(visible)             # on 3 s, off 3 s
    # The object is the brightest thing in the frames it is in.
    assert max(f.max() for f, v in zip(frames, visible) if v) > 0.97


def test_ardrone_sample_has_the_driver_topics_and_embeds_the_navdata_definition():
    with AnyReader([BAGS / samples.ARDRONE_BAG]) as reader:  # no types registered
        topics = {name: info.msgtype for name, info in reader.topics.items()}
        assert topics == {'/ardrone/front/image_raw': 'sensor_msgs/msg/Image',
                          '/ardrone/navdata': samples.NAVDATA_TYPE}
        conn = next(c for c in reader.connections if c.topic == '/ardrone/navdata')
        _, _, raw = next(reader.messages(connections=[conn]))
        nav = reader.deserialize(raw, conn.msgtype)
    assert isinstance(nav.altd, int) and 2400 <= nav.altd <= 3600  # mm
    assert -180.0 <= nav.rotZ <= 180.0
    for field in ('batteryPercent', 'magX', 'wind_comp_angle', 'motor4', 'tags_distance', 'tm'):
        assert hasattr(nav, field)


def test_mcap_sample_has_compressed_images_and_odometry():
    with open_recording(BAGS / samples.MCAP_BAG) as rec:
        assert rec.ros_version == 2
        assert rec.topics == {'/camera/image_raw/compressed': 'sensor_msgs/msg/CompressedImage',
                              '/odom': 'nav_msgs/msg/Odometry'}
        t_ns, gray = next(iter(rec.images()))
    assert gray.shape == (samples.HEIGHT, samples.WIDTH) and t_ns == samples.T0_NS


def test_integrated_navdata_follows_the_simulated_flight(tmp_path, env):
    bag = samples.write_ardrone_bag(tmp_path / 'a.bag', 20.0, env=env)
    with open_recording(bag) as rec:
        poses = list(rec.poses())
    t = np.array([(p.t_ns - samples.T0_NS) / 1e9 for p in poses])
    x, y, z, yaw = samples.simulate_flight(20.0).pose(t)
    got = np.array([[p.x, p.y, p.z, p.yaw] for p in poses])
    # Navdata integration starts at x = y = 0 at the first message.
    assert np.allclose(got[:, 0] - got[0, 0], x - x[0], atol=0.02)
    assert np.allclose(got[:, 1] - got[0, 1], y - y[0], atol=0.02)
    assert np.allclose(got[:, 2], z, atol=1e-3)
    assert np.allclose(got[:, 3], yaw, atol=1e-5)


def test_a_shorter_flight_is_the_start_of_the_shipped_one():
    t = np.linspace(0.0, 20.0, 81)
    short, full = samples.simulate_flight(20.0), samples.simulate_flight(samples.DURATION_S)
    assert np.array_equal(np.array(short.pose(t)), np.array(full.pose(t)))


def test_flight_moves_a_fifth_of_the_footprint_per_half_second_and_stays_over_the_terrain():
    flight = samples.simulate_flight(samples.DURATION_S)
    t = np.arange(0.0, samples.DURATION_S + 1e-9, 0.5)
    x, y, z, yaw = flight.pose(t)
    step = np.hypot(np.diff(x), np.diff(y))
    footprint_m = samples.WIDTH * samples.ENV_PX_PER_CAM_PX * samples.METRES_PER_PX
    assert 0.15 < np.median(step) / footprint_m < 0.3
    assert np.degrees(np.abs(np.diff(yaw))).max() > 15
    assert samples.ALT_M[0] - 1e-9 <= z.min() and z.max() <= samples.ALT_M[1] + 1e-9
    half_env_m = samples.ENV_SIZE / 2 * samples.METRES_PER_PX
    assert np.abs(np.r_[x, y]).max() < half_env_m - footprint_m


def test_flight_velocities_are_the_derivatives_of_the_pose():
    flight = samples.simulate_flight(60.0)
    t, h = np.linspace(0.1, 60.0, 400), 1e-5
    numeric = (np.array(flight.pose(t + h)) - np.array(flight.pose(t - h))) / (2 * h)
    assert np.allclose(numeric, np.array(flight.world_velocity(t)), atol=1e-6)


def test_generator_is_deterministic(tmp_path, env):
    a = samples.write_ardrone_bag(tmp_path / 'a.bag', 5.0, env=env)
    b = samples.write_ardrone_bag(tmp_path / 'b.bag', 5.0, env=env)
    assert a.read_bytes() == b.read_bytes()
    (tmp_path / 'c').mkdir()
    (tmp_path / 'd').mkdir()
    c = samples.write_mcap_bag(tmp_path / 'c' / 'bag', 5.0, env=env)
    d = samples.write_mcap_bag(tmp_path / 'd' / 'bag', 5.0, env=env)
    assert (c / 'bag.mcap').read_bytes() == (d / 'bag.mcap').read_bytes()  # the name is inside
    e = samples.write_forward_bag(tmp_path / 'e.bag', 3.0, ground=env)
    f = samples.write_forward_bag(tmp_path / 'f.bag', 3.0, ground=env)
    assert e.read_bytes() == f.read_bytes()


def _contents(path):
    """Topics, per-topic stamps, decoded frames (uint8 levels) and poses of a recording."""
    with AnyReader([path]) as reader:
        stamps = {}
        for conn, t_ns, _ in reader.messages():
            stamps.setdefault(conn.topic, []).append(t_ns)
        topics = {name: info.msgtype for name, info in reader.topics.items()}
    with open_recording(path) as rec:
        frames = [(t_ns, np.rint(gray * 255.0)) for t_ns, gray in rec.images()]
        poses = np.array([[p.t_ns, p.x, p.y, p.z, p.yaw] for p in rec.poses()])
    return topics, stamps, frames, poses


@pytest.mark.slow
def test_regenerating_reproduces_the_shipped_samples(tmp_path):
    # Rendering is floating point, and another CPU rounds a few pixels to the next gray
    # level, so bytes cannot match across machines: compare what a user reads instead.
    paths = samples.write_samples(tmp_path)
    for new, shipped in ((paths['ardrone'], BAGS / samples.ARDRONE_BAG),
                         (paths['mcap'], BAGS / samples.MCAP_BAG),
                         (paths['forward'], BAGS / samples.FORWARD_BAG)):
        topics, stamps, frames, poses = _contents(new)
        topics0, stamps0, frames0, poses0 = _contents(shipped)
        assert topics == topics0 and stamps == stamps0
        assert len(frames) == len(frames0) > 0
        for (t, img), (t0, img0) in zip(frames, frames0):
            assert t == t0 and img.shape == img0.shape
            assert np.abs(img - img0).max() <= 1, f'{new.name} frame at {t} ns'
        assert poses.shape == poses0.shape
        assert np.allclose(poses, poses0, rtol=0, atol=1e-9)
