# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
import array
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from snet_ros.io.errors import ImageFormatError
from snet_ros.io.images import (
    compressed_msg_to_gray,
    image_fields,
    image_msg_to_gray,
    to_gray,
    to_retina,
)

RNG = np.random.default_rng(0)
H, W = 5, 7
RGB = RNG.integers(0, 256, size=(H, W, 3), dtype=np.uint8)
BT601 = np.array([0.299, 0.587, 0.114])


def _msg(pixels, encoding, pad=0, bigendian=False, data_type=bytes):
    """Pack ``pixels`` (H, W[, C]) into Image fields with ``pad`` bytes at each row end."""
    pixels = np.asarray(pixels)
    dt = pixels.dtype.newbyteorder('>' if bigendian else '<') if pixels.itemsize > 1 else None
    if dt is not None:
        pixels = pixels.astype(dt)
    rows = pixels.reshape(pixels.shape[0], -1).view(np.uint8)
    rows = np.concatenate([rows, np.full((rows.shape[0], pad), 0xAB, np.uint8)], axis=1)
    raw = rows.tobytes()
    data = {bytes: raw, bytearray: bytearray(raw), list: list(raw),
            np.ndarray: np.frombuffer(raw, np.uint8),
            array.array: array.array('B', raw)}[data_type]
    return SimpleNamespace(height=pixels.shape[0], width=pixels.shape[1], encoding=encoding,
                           is_bigendian=int(bigendian), step=rows.shape[1], data=data)


def _expected_gray(encoding):
    gray8 = (RGB.astype(np.float64) @ BT601) / 255.0
    return {'rgb8': (RGB, gray8), 'bgr8': (RGB[..., ::-1], gray8),
            'rgba8': (np.dstack([RGB, np.full((H, W), 9, np.uint8)]), gray8),
            'bgra8': (np.dstack([RGB[..., ::-1], np.full((H, W), 9, np.uint8)]), gray8)}[encoding]


@pytest.mark.parametrize('data_type', [bytes, bytearray, list, np.ndarray, array.array])
@pytest.mark.parametrize('pad', [0, 3])
@pytest.mark.parametrize('encoding', ['mono8', '8UC1'])
def test_mono8_round_trips_for_every_data_type_and_step_padding(encoding, pad, data_type):
    pix = RNG.integers(0, 256, size=(H, W), dtype=np.uint8)
    gray = image_msg_to_gray(_msg(pix, encoding, pad, data_type=data_type))
    assert gray.dtype == np.float32 and gray.shape == (H, W)
    np.testing.assert_allclose(gray, pix / 255.0, atol=1e-6)


@pytest.mark.parametrize('bigendian', [False, True])
@pytest.mark.parametrize('pad', [0, 2])
@pytest.mark.parametrize('encoding', ['mono16', '16UC1'])
def test_16_bit_images_respect_endianness_and_padding(encoding, pad, bigendian):
    pix = RNG.integers(0, 65536, size=(H, W), dtype=np.uint16)
    gray = image_msg_to_gray(_msg(pix, encoding, pad, bigendian, data_type=array.array))
    np.testing.assert_allclose(gray, pix / 65535.0, atol=1e-6)


@pytest.mark.parametrize('bigendian', [False, True])
def test_32fc1_is_clipped_to_unit_range_and_nan_becomes_zero(bigendian):
    pix = np.array([[-0.5, 0.25, 0.75, 2.0, np.nan]], dtype=np.float32)
    gray = image_msg_to_gray(_msg(pix, '32FC1', pad=4, bigendian=bigendian))
    np.testing.assert_allclose(gray, [[0.0, 0.25, 0.75, 1.0, 0.0]])


@pytest.mark.parametrize('pad', [0, 5])
@pytest.mark.parametrize('encoding', ['rgb8', 'bgr8', 'rgba8', 'bgra8'])
def test_colour_images_become_bt601_gray(encoding, pad):
    pix, expected = _expected_gray(encoding)
    gray = image_msg_to_gray(_msg(pix, encoding, pad, data_type=array.array))
    np.testing.assert_allclose(gray, expected, atol=1.0 / 255.0)


def test_real_rclpy_image_message_converts():
    import sensor_msgs.msg as sensor_msgs  # ROS wheels are a dependency: a failure, not a skip
    pix = RNG.integers(0, 256, size=(H, W), dtype=np.uint8)
    msg = sensor_msgs.Image(**image_fields(pix / 255.0))
    assert isinstance(msg.data, array.array)
    np.testing.assert_allclose(image_msg_to_gray(msg), pix / 255.0, atol=1e-6)


def test_unsupported_encoding_raises_naming_it():
    msg = _msg(RGB, 'yuv422')
    with pytest.raises(ImageFormatError, match=r"'yuv422' \(7x5\)"):
        image_msg_to_gray(msg)


def test_wrong_data_length_raises_naming_encoding_and_size():
    msg = _msg(RGB, 'rgb8')
    msg.data = msg.data[:-1]
    with pytest.raises(ImageFormatError, match=r'rgb8 image 7x5 \(step 21\) needs 105 bytes'):
        image_msg_to_gray(msg)


def test_step_shorter_than_a_row_raises():
    msg = _msg(RGB, 'rgb8')
    msg.step = 20
    with pytest.raises(ImageFormatError, match='rgb8 image 7x5 has step 20'):
        image_msg_to_gray(msg)


@pytest.mark.parametrize('ext,fmt', [('.png', 'png'), ('.png', 'bgr8; png compressed bgr8')])
def test_compressed_images_decode_to_gray(ext, fmt):
    ok, enc = cv2.imencode(ext, RGB[..., ::-1])
    msg = SimpleNamespace(format=fmt, data=array.array('B', enc.tobytes()))
    expected = (RGB.astype(np.float64) @ BT601) / 255.0
    np.testing.assert_allclose(to_gray(msg), expected, atol=1.0 / 255.0)


def test_undecodable_compressed_image_raises_naming_format():
    msg = SimpleNamespace(format='jpeg', data=b'not a jpeg')
    with pytest.raises(ImageFormatError, match="10 bytes of format 'jpeg'"):
        compressed_msg_to_gray(msg)


def test_to_gray_dispatches_raw_images():
    pix = RNG.integers(0, 256, size=(H, W), dtype=np.uint8)
    np.testing.assert_allclose(to_gray(_msg(pix, 'mono8')), pix / 255.0, atol=1e-6)


def test_area_retina_is_the_block_mean_and_bilinear_is_available():
    big = RNG.random((150, 300)).astype(np.float32)
    retina = to_retina(big, (15, 15), interpolation='area')
    assert retina.shape == (225,) and retina.dtype == np.float64
    block_mean = big.reshape(15, 10, 15, 20).mean(axis=(1, 3)).reshape(-1)
    np.testing.assert_allclose(retina, block_mean, atol=1e-5)
    assert to_retina(big, (15, 15), interpolation='bilinear').shape == (225,)
    with pytest.raises(ValueError, match='nearest'):
        to_retina(big, interpolation='nearest')


def test_image_fields_round_trips_through_image_msg_to_gray():
    g = RNG.random((4, 6))
    fields = image_fields(g)
    assert fields['encoding'] == 'mono8' and fields['step'] == 6
    np.testing.assert_allclose(image_msg_to_gray(SimpleNamespace(**fields)), g, atol=0.5 / 255)
