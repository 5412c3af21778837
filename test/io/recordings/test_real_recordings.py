# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The readers on the shared real data (skipped when ../shared/data is absent)."""

import math

import numpy as np
import pytest

from snet_ros.io.recordings import open_recording

FISHEYES = ('/camera/fisheye1/image_raw', '/camera/fisheye2/image_raw')


@pytest.fixture
def t265_bag(shared_data):
    path = shared_data / 'kapture_t265' / 'trimmed_locoffice.bag'
    if not path.is_file():
        pytest.skip(f'not found: {path}')
    return path


@pytest.fixture
def tartanair(shared_data):
    path = shared_data / 'tartanair_excerpt'
    if not path.is_dir():
        pytest.skip(f'not found: {path}')
    return path


@pytest.mark.parametrize('topic', FISHEYES)
def test_t265_bag_reads_three_fisheye_frames_per_topic(t265_bag, topic):
    with open_recording(t265_bag, image_topic=topic) as rec:
        assert rec.n_images == 3
        frames = list(rec.images())
    assert len(frames) == 3
    for _, gray in frames:
        assert gray.shape == (800, 848) and gray.dtype == np.float32
        assert 0.0 <= gray.min() and gray.max() <= 1.0
    # header stamps (camera time), ~30 fps; both fisheyes are exposed together
    assert frames[0][0] == 1_553_180_224_360_915_899
    assert np.diff([t for t, _ in frames]) == pytest.approx([33_333_540, 33_333_302], abs=10)


def test_t265_bag_reads_nineteen_odometry_poses_with_header_times(t265_bag):
    with open_recording(t265_bag) as rec:
        assert rec.motion_topic == '/camera/odom/sample'
        assert rec.image_topic == FISHEYES[0]  # 3 vs 3 messages: the tie goes to the name
        assert rec.duration_s == pytest.approx(0.090, abs=1e-3)
        poses = list(rec.poses())
    assert len(poses) == 19
    assert poses[0].t_ns == 1_553_180_224_371_164_322
    assert poses[-1].t_ns == 1_553_180_224_461_337_328
    steps = np.diff([p.t_ns for p in poses])
    assert steps.min() > 0 and np.median(steps) == pytest.approx(5e6, rel=0.01)  # 200 Hz
    assert all(math.isfinite(v) for p in poses for v in (p.x, p.y, p.z, p.yaw))


def test_tartanair_excerpt_reads_sixteen_frames_and_enu_poses(tartanair):
    with open_recording(tartanair) as rec:
        assert rec.n_images == 16 and rec.n_pose_lines == 189
        frames = list(rec.images())
        poses = list(rec.poses())
    assert len(frames) == 16 and len(poses) == 16
    assert frames[0][1].shape == (480, 640)
    assert [t for t, _ in frames] == [k * 100_000_000 for k in range(16)]
    # the first line is NED (-12.840, 13.279, -8.343): ENU swaps x/y and flips z
    assert (poses[0].x, poses[0].y, poses[0].z) == pytest.approx((13.279, -12.840, 8.343),
                                                                 abs=1e-3)
    # SOURCE.md: NED yaw -142.3 -> -141.4 deg, so ENU yaw = 90 - yaw_ned = -127.7 -> -128.6
    assert math.degrees(poses[0].yaw) == pytest.approx(-127.7, abs=0.1)
    assert math.degrees(poses[-1].yaw) == pytest.approx(-128.6, abs=0.1)
    xyz = np.array([(p.x, p.y, p.z) for p in poses])
    assert np.linalg.norm(np.diff(xyz, axis=0), axis=1).mean() == pytest.approx(0.106, abs=2e-3)
    assert np.linalg.norm(xyz[-1] - xyz[0]) == pytest.approx(1.59, abs=0.01)
