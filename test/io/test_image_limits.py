# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The pixel budget is read from the header, before decoding; decoder warnings are errors."""

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from snet_ros.io import image_decode
from snet_ros.io.errors import ImageFormatError
from snet_ros.io.images import compressed_msg_to_gray, encoded_image_size, image_msg_to_gray


@pytest.mark.parametrize('ext', ['.png', '.jpg', '.tiff', '.bmp'])
@pytest.mark.parametrize('shape', [(7, 13), (300, 2)])
def test_header_size_matches_what_opencv_decodes(ext, shape):
    ok, buf = cv2.imencode(ext, np.zeros(shape, dtype=np.uint8))
    assert ok
    assert encoded_image_size(buf.tobytes()) == (shape[1], shape[0])


def test_header_size_of_garbage_is_unknown():
    assert encoded_image_size(b'') is None
    assert encoded_image_size(b'\xff\xd8\xff\xe0\x00') is None
    assert encoded_image_size(bytes(range(256))) is None


def test_compressed_image_over_the_budget_is_refused_before_decoding(monkeypatch):
    ok, buf = cv2.imencode('.png', np.zeros((40, 50), dtype=np.uint8))
    monkeypatch.setattr(image_decode, 'MAX_IMAGE_PIXELS', 1999)
    decoded = []
    monkeypatch.setattr(cv2, 'imdecode', lambda *a: decoded.append(1))
    msg = SimpleNamespace(format='png', data=buf.tobytes())
    with pytest.raises(ImageFormatError, match='50x40 pixels exceeds the pixel budget of 1999'):
        compressed_msg_to_gray(msg)
    assert not decoded


def test_raw_image_over_the_budget_is_refused_from_its_size_fields(monkeypatch):
    monkeypatch.setattr(image_decode, 'MAX_IMAGE_PIXELS', 100)
    msg = SimpleNamespace(encoding='mono8', height=20000, width=20000, step=20000, data=b'')
    with pytest.raises(ImageFormatError, match='20000x20000 pixels exceeds the pixel budget'):
        image_msg_to_gray(msg)


def test_an_image_at_the_budget_decodes(monkeypatch):
    ok, buf = cv2.imencode('.png', np.full((10, 10), 255, dtype=np.uint8))
    monkeypatch.setattr(image_decode, 'MAX_IMAGE_PIXELS', 100)
    gray = compressed_msg_to_gray(SimpleNamespace(format='png', data=buf.tobytes()))
    assert gray.shape == (10, 10) and gray.min() == 1.0


def test_corrupt_jpeg_is_an_error_and_prints_nothing(capfd):
    rng = np.random.default_rng(0)
    ok, buf = cv2.imencode('.jpg', (rng.uniform(size=(64, 64)) * 255).astype(np.uint8))
    data = bytearray(buf.tobytes())
    data[len(data) // 2:len(data) // 2 + 20] = bytes(20)
    with pytest.raises(ImageFormatError, match='Corrupt JPEG data'):
        compressed_msg_to_gray(SimpleNamespace(format='jpeg', data=bytes(data)))
    assert capfd.readouterr().err == ''


def test_other_output_on_stderr_during_a_decode_is_passed_through(capfd, monkeypatch):
    import os
    ok, buf = cv2.imencode('.png', np.zeros((4, 4), dtype=np.uint8))
    real = cv2.imdecode

    def noisy(*args):
        os.write(2, b'another thread logs this\n')
        return real(*args)
    monkeypatch.setattr(cv2, 'imdecode', noisy)
    compressed_msg_to_gray(SimpleNamespace(format='png', data=buf.tobytes()))
    assert capfd.readouterr().err == 'another thread logs this\n'
