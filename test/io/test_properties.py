# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Property-based bad input: each reader returns good values or raises its own error type.

hypothesis generates the inputs (derandomized, so CI sees the same examples every run): the
triplet message decoder, raw and compressed image conversion, the CSV and pose-folder
readers, and the MAVLink pose reader. A property fails on any other exception type, and on
a value that breaks the reader's documented contract (shape, range, finiteness).
"""

import math
from types import SimpleNamespace

import cv2
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from snet_ros.io.errors import ImageFormatError, MotionError
from snet_ros.io.images import ENCODINGS, compressed_msg_to_gray, image_msg_to_gray
from snet_ros.io.recordings import RecordingError, open_recording
from snet_ros.io.triplet_msg import TripletMsgError, decode, encode_fields

FAST = settings(max_examples=80, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-2**70, 2**70).map(float),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1e308, 1e308, 2**63, 9.3e9]))


def _header(sec=0, nanosec=0):
    return SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nanosec), frame_id='cam')


# -- the triplet message decoder -----------------------------------------------------------------

@st.composite
def triplet_like(draw):
    """Triplet-shaped messages, most of them slightly wrong in one or more fields."""
    h, w = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    fields = encode_fields(np.full(h * w, 0.5), np.full(h * w, 0.25), draw(st.integers(0, 80)),
                           [0.1, 0.0, 0.0, 0.0], (h, w), 81, 0.5)
    data = bytearray(fields['data'])
    if draw(st.booleans()):  # overwrite some float32 cells with arbitrary values
        cells = np.frombuffer(bytes(data), dtype='<f4').copy()
        with np.errstate(over='ignore'):  # a float64 beyond float32 becomes inf
            for _ in range(draw(st.integers(1, 4))):
                cells[draw(st.integers(0, cells.size - 1))] = draw(NUMBERS)
        data = bytearray(cells.tobytes())
    cut = draw(st.integers(-8, 8))
    if cut < 0:
        data = data[:cut]
    elif cut > 0:
        data += bytes(cut)
    return SimpleNamespace(
        header=_header(draw(st.integers(0, 2**31)), draw(st.integers(0, 999_999_999))),
        encoding=draw(st.sampled_from(['32FC1', '32FC1', '32FC1', 'mono8', '64FC1', ''])),
        height=draw(st.sampled_from([3, 3, 3, 0, 1, 4])),
        width=fields['width'] + draw(st.sampled_from([0, 0, 0, -1, 1, -100])),
        step=fields['step'] + draw(st.sampled_from([0, 0, 0, 4, -4, 1])),
        is_bigendian=draw(st.sampled_from([0, 0, 1])), data=bytes(data))


@FAST
@given(triplet_like())
def test_triplet_decoder_returns_a_consistent_triplet_or_raises_its_error(msg):
    try:
        t = decode(msg)
    except TripletMsgError:
        return
    ns = t.retina_shape[0] * t.retina_shape[1]
    assert t.i0.shape == t.i1.shape == (ns,) and t.motion.shape == (4,)
    assert np.all(np.isfinite(t.i0)) and np.all(np.isfinite(t.i1))
    assert t.action >= 0 and math.isfinite(t.dt_s)


@FAST
@given(st.integers(1, 6), st.integers(1, 6), st.integers(0, 2**24 - 1),
       st.lists(st.floats(-10, 10), min_size=4, max_size=4), st.integers(1, 2**20),
       st.floats(1e-3, 10))
def test_triplet_encode_decode_round_trip(h, w, action, motion, n_actions, dt_s):
    rng = np.random.default_rng(h * 7 + w)
    i0, i1 = rng.uniform(size=h * w), rng.uniform(size=h * w)
    msg = SimpleNamespace(header=_header(5, 7),
                          **encode_fields(i0, i1, action, motion, (h, w), n_actions, dt_s))
    t = decode(msg)
    np.testing.assert_allclose(t.i0, i0, rtol=1e-6)
    assert t.action == action and t.retina_shape == (h, w) and t.stamp_ns == 5_000_000_007


# -- raw and compressed image conversion -------------------------------------------------------

@st.composite
def image_like(draw):
    """Image messages of every encoding with odd steps, truncated or padded data."""
    encoding = draw(st.sampled_from(sorted(ENCODINGS) + ['yuv422', 'MONO8', '']))
    base, channels, _ = ENCODINGS.get(encoding, ('u1', 1, None))
    bpp = int(base[1]) * channels
    height, width = draw(st.integers(-1, 6)), draw(st.integers(-1, 6))
    step = max(width, 0) * bpp + draw(st.sampled_from([0, 0, 1, 3, -1, -bpp]))
    size = max(step, 0) * max(height, 0) + draw(st.sampled_from([0, 0, 0, -1, 1, -5]))
    data = draw(st.binary(min_size=max(size, 0), max_size=max(size, 0)))
    as_type = draw(st.sampled_from(['bytes', 'list', 'ndarray']))
    if as_type == 'list':
        data = list(data)
    elif as_type == 'ndarray':
        data = np.frombuffer(data, dtype=np.uint8)
    return SimpleNamespace(encoding=encoding, height=height, width=width, step=step,
                           is_bigendian=draw(st.sampled_from([0, 1])), data=data)


@FAST
@given(image_like())
def test_raw_image_conversion_gives_a_unit_range_frame_or_raises_its_error(msg):
    try:
        gray = image_msg_to_gray(msg)
    except ImageFormatError:
        return
    assert gray.dtype == np.float32 and gray.shape == (msg.height, msg.width)
    assert np.all(np.isfinite(gray)) and gray.min() >= 0.0 and gray.max() <= 1.0


def _encoded(ext, seed, shape=(9, 11), dtype=np.uint8):
    rng = np.random.default_rng(seed)
    top = 255 if dtype == np.uint8 else 65535
    ok, buf = cv2.imencode(ext, (rng.uniform(size=shape) * top).astype(dtype))
    assert ok
    return buf.tobytes()


ENCODED = [_encoded('.png', 0), _encoded('.jpg', 1), _encoded('.png', 2, dtype=np.uint16),
           _encoded('.bmp', 3), _encoded('.tiff', 4)]


@st.composite
def compressed_like(draw):
    """Real PNG / JPEG / BMP / TIFF bytes, truncated, flipped, or random."""
    data = bytearray(draw(st.sampled_from(ENCODED)))
    action = draw(st.sampled_from(['keep', 'truncate', 'flip', 'random']))
    if action == 'truncate':
        data = data[:draw(st.integers(0, len(data) - 1))]
    elif action == 'flip':
        for _ in range(draw(st.integers(1, 4))):
            pos = draw(st.integers(0, len(data) - 1))
            data[pos] ^= draw(st.integers(1, 255))
    elif action == 'random':
        data = bytearray(draw(st.binary(max_size=64)))
    return SimpleNamespace(format=draw(st.sampled_from(['png', 'jpeg', 'bgr8; jpeg'])),
                           data=bytes(data))


@FAST
@given(msg=compressed_like())
def test_compressed_conversion_gives_a_unit_range_frame_or_raises_its_error(msg, capfd):
    try:
        gray = compressed_msg_to_gray(msg)
    except ImageFormatError:
        pass
    else:
        assert gray.dtype == np.float32 and gray.ndim == 2 and gray.size
        assert np.all(np.isfinite(gray)) and gray.min() >= 0.0 and gray.max() <= 1.0
    # the decoders' own lines (libpng error, libjpeg warnings) never reach the terminal
    err = capfd.readouterr().err
    assert 'libpng' not in err and 'JPEG' not in err, err


# -- the CSV and pose-folder readers -------------------------------------------------------------

CELL = st.one_of(NUMBERS.map(repr), st.sampled_from(['', ' ', 'nan', 'inf', '-inf', '1e309',
                                                     'abc', '"1,2"', '0x10', '1_000', '\x00']))


@pytest.fixture(scope='module')
def frames_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp('frames')
    for k in range(3):
        cv2.imwrite(str(folder / f'f{k}.png'), np.full((6, 8), 40 * k, dtype=np.uint8))
    (folder / 'bad.png').write_bytes(b'\x89PNG\r\n\x1a\n broken')
    return folder


@st.composite
def csv_text(draw):
    columns = ['t', 'image', 'x', 'y', 'z', 'yaw']
    header = draw(st.permutations(columns))
    if draw(st.integers(0, 5)) == 0:
        header = header[:draw(st.integers(0, 5))]
    lines = [','.join(header)]
    for k in range(draw(st.integers(0, 4))):
        cells = []
        for name in header:
            if name == 'image':
                cells.append(draw(st.sampled_from(['f0.png', 'f1.png', 'f2.png', 'bad.png',
                                                   'missing.png', ''])))
            elif name == 't' and draw(st.booleans()):
                cells.append(repr(0.5 * k))
            else:
                cells.append(draw(CELL))
        if draw(st.integers(0, 6)) == 0:
            cells = cells[:-1]
        lines.append(','.join(cells))
    prefix = draw(st.sampled_from(['', '', '\ufeff', '\n']))
    return prefix + '\n'.join(lines) + draw(st.sampled_from(['\n', '', '\n\n']))


def _read_all(rec):
    poses = list(rec.poses())
    frames = list(rec.images())
    return poses, frames


def _check_recording(poses, frames):
    for pose in poses:
        assert isinstance(pose.t_ns, int)
        assert all(math.isfinite(v) and abs(v) <= 1e9 for v in (pose.x, pose.y, pose.z))
        assert math.isfinite(pose.yaw)
    stamps = [t for t, _ in frames]
    assert stamps == sorted(set(stamps))
    for _, gray in frames:
        assert gray.dtype == np.float32 and np.all((gray >= 0) & (gray <= 1))


@FAST
@given(text=csv_text())
def test_csv_reader_reads_a_valid_log_or_raises_recording_error(text, frames_dir):
    path = frames_dir / 'log.csv'
    path.write_bytes(text.encode('utf-8', errors='surrogatepass'))
    try:
        with open_recording(path) as rec:
            poses, frames = _read_all(rec)
    except RecordingError:
        return
    _check_recording(poses, frames)


@st.composite
def pose_lines(draw):
    lines = []
    for _ in range(draw(st.integers(0, 5))):
        n = draw(st.sampled_from([7, 7, 7, 6, 8]))
        values = [draw(st.one_of(CELL, st.floats(-2, 2).map(repr))) for _ in range(n)]
        lines.append(draw(st.sampled_from([' ', ',', '\t'])).join(values))
    return '\n'.join(lines) + '\n'


@FAST
@given(text=pose_lines(), rate=st.one_of(NUMBERS, st.sampled_from(['10', 'x', None])),
       frame=st.sampled_from(['ned', 'enu', 'NED']))
def test_pose_folder_reader_reads_valid_poses_or_raises_recording_error(text, rate, frame,
                                                                         tmp_path_factory):
    folder = tmp_path_factory.mktemp('seq')
    (folder / 'image_left').mkdir()
    for k in range(3):
        cv2.imwrite(str(folder / 'image_left' / f'{k:06d}.png'),
                    np.full((6, 8), 40 * k, dtype=np.uint8))
    (folder / 'pose_left.txt').write_text(text)
    try:
        with open_recording(folder, rate_hz=rate, frame=frame) as rec:
            poses, frames = _read_all(rec)
    except RecordingError:
        return
    _check_recording(poses, frames)


# -- the MAVLink pose reader ---------------------------------------------------------------------

def _mav(kind, **fields):
    return SimpleNamespace(get_type=lambda: kind, **fields)


MAV_NUMBERS = st.one_of(st.floats(-1e4, 1e4), st.sampled_from([math.nan, math.inf, -math.inf,
                                                               1e308, -1e308]))
BOOT_MS = st.one_of(st.integers(0, 2**32 - 1), st.sampled_from([0, 2**32 - 1, 2**32 - 100]))


@st.composite
def mavlink_stream(draw):
    """Draw MAVLink pose messages: NaN, huge values, wraps at 2**32 ms, reboots.

    ATTITUDE, LOCAL_POSITION_NED and GLOBAL_POSITION_INT (and a HEARTBEAT, ignored), with
    ``time_boot_ms`` steps of 20 ms, 0 (repeat), back by 5 s (a reboot) or a full wrap.
    """
    msgs = []
    boot = draw(BOOT_MS)
    for _ in range(draw(st.integers(1, 12))):
        step = draw(st.sampled_from([20, 20, 20, 0, -5000, 2**32]))
        boot = (boot + step) % 2**32 if step != -5000 else max(0, boot - 5000)
        kind = draw(st.sampled_from(['ATTITUDE', 'LOCAL_POSITION_NED', 'GLOBAL_POSITION_INT',
                                     'HEARTBEAT']))
        if kind == 'ATTITUDE':
            msgs.append(_mav(kind, time_boot_ms=boot, yaw=draw(MAV_NUMBERS)))
        elif kind == 'LOCAL_POSITION_NED':
            msgs.append(_mav(kind, time_boot_ms=boot, x=draw(MAV_NUMBERS),
                             y=draw(MAV_NUMBERS), z=draw(MAV_NUMBERS)))
        elif kind == 'GLOBAL_POSITION_INT':
            msgs.append(_mav(kind, time_boot_ms=boot, lat=draw(st.integers(-900_000_000,
                                                                           900_000_000)),
                             lon=draw(st.integers(-1_800_000_000, 1_800_000_000)),
                             relative_alt=draw(st.integers(-2**31, 2**31 - 1)),
                             hdg=draw(st.sampled_from([65535, 0, 18000, 35999]))))
        else:
            msgs.append(_mav(kind))
    return msgs


@pytest.fixture(scope='module')
def mavlink_reader_factory():
    from snet_ros.io.mavlink import MavlinkPoseReader
    made = []

    def make(time_base):
        clock = iter(range(10**12, 10**13, 10**7))
        reader = MavlinkPoseReader('udpin:127.0.0.1:0', on_pose=lambda pose: None,
                                   now_ns=lambda: next(clock), time_base=time_base,
                                   offset_s=1.5)
        made.append(reader)
        return reader
    yield make
    for reader in made:
        reader._conn.close()  # never started: only the socket to close


@FAST
@given(msgs=mavlink_stream(), time_base=st.sampled_from(['receipt', 'boot']))
def test_mavlink_reader_gives_finite_poses_or_raises_motion_error(msgs, time_base,
                                                                  mavlink_reader_factory):
    reader = mavlink_reader_factory(time_base)
    for msg in msgs:
        try:
            pose = reader.handle(msg)
        except MotionError:
            continue
        if pose is None:
            continue
        assert isinstance(pose.t_ns, int) and pose.t_ns >= 0
        assert all(math.isfinite(v) for v in (pose.x, pose.y, pose.z, pose.yaw))
        assert -math.pi <= pose.yaw <= math.pi
