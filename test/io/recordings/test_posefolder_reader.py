# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The image-folder-plus-pose-file reader (TartanAir layout)."""

import math

import cv2
import numpy as np
import pytest

from snet_ros.io.recordings import PoseFolderRecording, RecordingError, open_recording


def write_folder(tmp_path, n_images=4, n_lines=6, line=None):
    root = tmp_path / 'seq'
    (root / 'image_left').mkdir(parents=True)
    for k in range(n_images):
        img = np.full((4, 6, 3), 20 * k, dtype=np.uint8)
        cv2.imwrite(str(root / 'image_left' / f'{k:06d}_left.png'), img)
    # NED: moving north (x) by 0.1 m per frame at 1 m height (z = -1), heading east (yaw 90 deg)
    qz, qw = math.sin(math.pi / 4), math.cos(math.pi / 4)
    lines = [f'{0.1 * k} 0.0 -1.0 0.0 0.0 {qz} {qw}\n' for k in range(n_lines)]
    if line is not None:
        lines[line[0]] = line[1]
    (root / 'pose_left.txt').write_text(''.join(lines))
    return root


def test_ned_pose_folder_reads_as_enu(tmp_path):
    root = write_folder(tmp_path)
    with open_recording(root, frame='ned', rate_hz=10.0) as rec:
        assert isinstance(rec, PoseFolderRecording)
        assert rec.n_images == 4 and rec.n_pose_lines == 6
        assert rec.image_topic == 'image_left' and rec.motion_topic == 'pose_left.txt'
        assert rec.duration_s == pytest.approx(0.3)
        images = list(rec.images())
        poses = list(rec.poses())
    assert [t for t, _ in images] == [0, 100_000_000, 200_000_000, 300_000_000]
    assert images[3][1].shape == (4, 6) and images[3][1].dtype == np.float32
    np.testing.assert_allclose(images[3][1], 60 / 255.0, atol=1e-6)
    assert len(poses) == 4
    # ENU: north is +y, up is +z, and heading east is yaw 0
    assert poses[3].x == pytest.approx(0.0) and poses[3].y == pytest.approx(0.3)
    assert poses[3].z == pytest.approx(1.0)
    assert poses[3].yaw == pytest.approx(0.0, abs=1e-12)


def test_enu_pose_folder_is_taken_as_is(tmp_path):
    root = write_folder(tmp_path)
    with open_recording(root, frame='enu', rate_hz=5.0) as rec:
        poses = list(rec.poses())
    assert poses[1].t_ns == 200_000_000
    assert (poses[1].x, poses[1].y, poses[1].z) == pytest.approx((0.1, 0.0, -1.0))
    assert poses[1].yaw == pytest.approx(math.pi / 2)


def test_fewer_pose_lines_than_images_raises(tmp_path):
    root = write_folder(tmp_path, n_images=4, n_lines=3)
    with pytest.raises(RecordingError, match=r'pose_left\.txt: 3 pose lines for 4 images'):
        with open_recording(root):
            pass


def test_bad_pose_line_is_named(tmp_path):
    root = write_folder(tmp_path, line=(2, '1 2 3\n'))
    with pytest.raises(RecordingError, match=r'line 3 has 3 fields, expected 7'):
        with open_recording(root):
            pass


def test_nan_pose_raises(tmp_path):
    root = write_folder(tmp_path, line=(1, 'nan 0 0 0 0 0 1\n'))
    with pytest.raises(RecordingError, match=r'non-finite pose .* at line 2'):
        with open_recording(root):
            pass


def test_bad_frame_flag_raises(tmp_path):
    with pytest.raises(RecordingError, match=r"frame must be 'ned' or 'enu', got 'nwu'"):
        with open_recording(write_folder(tmp_path), frame='nwu'):
            pass


def test_folder_without_poses_is_unsupported(tmp_path):
    (tmp_path / 'a.png').write_bytes(b'')
    with pytest.raises(RecordingError, match='unsupported recording; supported: a ROS 1 .bag'):
        open_recording(tmp_path)


def test_topic_flags_on_a_non_bag_raise(tmp_path):
    with pytest.raises(RecordingError, match='apply to bags only'):
        open_recording(write_folder(tmp_path), image_topic='/cam')
