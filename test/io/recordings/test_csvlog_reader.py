# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The CSV pose log reader: happy path and each malformed case."""

import cv2
import numpy as np
import pytest

from snet_ros.io.recordings import CsvRecording, RecordingError, open_recording

HEADER = 't,image,x,y,z,yaw\n'


def write_log(tmp_path, rows, header=HEADER, n_frames=3, name='log.csv'):
    (tmp_path / 'frames').mkdir(exist_ok=True)
    for k in range(n_frames):
        img = np.full((5, 7), 40 * k, dtype=np.uint8)
        cv2.imwrite(str(tmp_path / 'frames' / f'{k:03d}.png'), img)
    path = tmp_path / name
    path.write_text(header + ''.join(rows))
    return path


def good_rows(n=3):
    return [f'{0.1 * k:.3f},frames/{k:03d}.png,{k}.0,{-k}.0,1.5,{0.1 * k}\n' for k in range(n)]


def test_csv_log_yields_gray_frames_and_enu_poses(tmp_path):
    path = write_log(tmp_path, good_rows())
    with open_recording(path) as rec:
        assert isinstance(rec, CsvRecording)
        assert rec.n_images == 3
        assert rec.duration_s == pytest.approx(0.2)
        assert rec.image_topic == 'image' and rec.motion_topic == 'pose'
        images = list(rec.images())
        poses = list(rec.poses())
    assert [t for t, _ in images] == [0, 100_000_000, 200_000_000]
    assert images[2][1].dtype == np.float32 and images[2][1].shape == (5, 7)
    np.testing.assert_allclose(images[2][1], 80 / 255.0, atol=1e-6)
    assert [p.t_ns for p in poses] == [0, 100_000_000, 200_000_000]
    assert (poses[2].x, poses[2].y, poses[2].z) == (2.0, -2.0, 1.5)
    assert poses[2].yaw == pytest.approx(0.2)


def test_csv_columns_may_come_in_any_order_with_extras(tmp_path):
    rows = [f'{k},{0.5 * k},0,0,0,frames/{k:03d}.png,x\n' for k in range(3)]
    path = write_log(tmp_path, rows, header='yaw,t,x,y,z,image,note\n')
    with open_recording(path) as rec:
        assert [p.t_ns for p in rec.poses()] == [0, 500_000_000, 1_000_000_000]


def test_empty_csv_raises(tmp_path):
    path = write_log(tmp_path, [], header='')
    with pytest.raises(RecordingError, match=r'log\.csv: empty CSV'):
        with open_recording(path):
            pass


def test_csv_with_header_only_raises(tmp_path):
    path = write_log(tmp_path, [])
    with pytest.raises(RecordingError, match=r'log\.csv: CSV has a header but no rows'):
        with open_recording(path):
            pass


def test_missing_columns_are_named(tmp_path):
    path = write_log(tmp_path, ['0,frames/000.png,0,0\n'], header='t,image,x,y\n')
    with pytest.raises(RecordingError, match=r'lacks column\(s\) z, yaw'):
        with open_recording(path):
            pass


def test_non_numeric_value_names_row_and_column(tmp_path):
    rows = good_rows()
    rows[1] = '0.1,frames/001.png,abc,0,0,0\n'
    with pytest.raises(RecordingError, match=r"row 3 column x: not a number: 'abc'"):
        with open_recording(write_log(tmp_path, rows)):
            pass


def test_nan_value_raises(tmp_path):
    rows = good_rows()
    rows[2] = '0.2,frames/002.png,0,0,0,nan\n'
    with pytest.raises(RecordingError, match=r"row 4 column yaw: not finite: 'nan'"):
        with open_recording(write_log(tmp_path, rows)):
            pass


def test_missing_image_file_is_named_with_its_row(tmp_path):
    rows = good_rows()
    rows[1] = '0.1,frames/gone.png,0,0,0,0\n'
    with pytest.raises(RecordingError, match=r"row 3: image file 'frames/gone\.png' not found"):
        with open_recording(write_log(tmp_path, rows)):
            pass


def test_short_row_raises(tmp_path):
    rows = good_rows()
    rows[0] = '0.0,frames/000.png,0\n'
    with pytest.raises(RecordingError, match=r'row 2 has 3 fields, header has 6'):
        with open_recording(write_log(tmp_path, rows)):
            pass


@pytest.mark.parametrize('t, what', [('0.05', 'goes backwards'), ('0.1', 'repeats')])
def test_time_going_backwards_or_repeating_raises(tmp_path, t, what):
    rows = good_rows()
    rows[2] = f'{t},frames/002.png,0,0,0,0\n'
    with pytest.raises(RecordingError, match=f'row 4: time {what}'):
        with open_recording(write_log(tmp_path, rows)):
            pass


def test_undecodable_image_raises_when_reached(tmp_path):
    path = write_log(tmp_path, good_rows())
    (tmp_path / 'frames' / '001.png').write_bytes(b'not a png')
    with open_recording(path) as rec:
        images = rec.images()
        next(images)
        with pytest.raises(RecordingError, match=r'001\.png: image file cannot be decoded '
                                                 r'by OpenCV \(row 3 of'):
            next(images)


def test_missing_csv_raises(tmp_path):
    with pytest.raises(RecordingError, match=r'nope\.csv: recording does not exist'):
        open_recording(tmp_path / 'nope.csv')
