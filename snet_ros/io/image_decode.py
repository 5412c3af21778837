# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Decode image files safely: a pixel budget read from the header, and decoder errors kept.

Used for camera and recording frames (:mod:`snet_ros.io`) and for environment images
(:mod:`snet_ros.sim`); it imports nothing else of snet_ros.

Two things OpenCV does not do for us:

- It decodes whatever size a header declares (up to its own 2**30 pixels): a 389 KB PNG of
  20000x20000 costs 2 GB. The size is read from the PNG / JPEG / TIFF / BMP header first and
  checked against :data:`MAX_IMAGE_PIXELS`, as Pillow does.
- libjpeg only *warns* about corrupt data (on fd 2) and returns a garbage frame, and libpng
  prints its error on fd 2 before OpenCV returns ``None``. The decoder's messages are
  collected around the call: corrupt data becomes an error with the library's own words,
  and nothing stray reaches the terminal.
"""

import atexit
import contextlib
import logging
import os
import struct
import sys
import tempfile
import threading

import cv2
import numpy as np

__all__ = ['ImageDecodeError', 'MAX_IMAGE_PIXELS', 'check_pixel_budget', 'decode_image_bytes',
           'encoded_image_size']

_logger = logging.getLogger(__name__)

#: The largest image (width * height) any reader decodes, like Pillow's ``MAX_IMAGE_PIXELS``:
#: a small compressed file can declare a huge image (a 389 KB PNG of 20000x20000 costs 2 GB
#: once decoded), so sizes are checked from the header before decoding. 8192x8192 covers
#: every camera the package targets. Read at call time, so it can be changed at run time.
MAX_IMAGE_PIXELS = 8192 * 8192


class ImageDecodeError(ValueError):
    """An image is over the pixel budget, does not decode, or decodes with corrupt data.

    ``reason`` is the message without the image's name; ``over_budget`` tells the cases apart.
    """

    def __init__(self, what, reason, over_budget=False):
        super().__init__(f'{what}: {reason}')
        self.reason = reason
        self.over_budget = over_budget


def _as_bytes(data):
    if isinstance(data, np.ndarray):
        return np.ascontiguousarray(data).view(np.uint8).reshape(-1)
    return np.frombuffer(bytes(data) if not isinstance(data, (bytes, bytearray, memoryview))
                         else data, dtype=np.uint8)


def check_pixel_budget(width, height, what):
    """Raise ImageDecodeError when ``width x height`` exceeds :data:`MAX_IMAGE_PIXELS`.

    ``what`` names the image in the message (a file name, a topic and message index, ...).
    """
    if int(width) * int(height) > MAX_IMAGE_PIXELS:
        reason = (f'image of {int(width)}x{int(height)} pixels exceeds the pixel budget of '
                  f'{MAX_IMAGE_PIXELS} pixels (snet_ros.io.image_decode.MAX_IMAGE_PIXELS)')
        raise ImageDecodeError(what, reason, over_budget=True)


def _png_size(buf):
    if buf[:8] == b'\x89PNG\r\n\x1a\n' and len(buf) >= 24 and buf[12:16] == b'IHDR':
        return struct.unpack('>II', buf[16:24])
    return None


def _jpeg_size(buf):
    if buf[:2] != b'\xff\xd8':
        return None
    pos, n = 2, len(buf)
    while pos + 4 <= n:
        if buf[pos] != 0xFF:
            return None
        marker = buf[pos + 1]
        if marker == 0xFF:  # fill byte
            pos += 1
            continue
        if marker in (0x01, *range(0xD0, 0xD8)):  # markers without a length
            pos += 2
            continue
        (length,) = struct.unpack('>H', buf[pos + 2:pos + 4])
        # SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC) carry the frame size
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            if pos + 9 > n:
                return None
            height, width = struct.unpack('>HH', buf[pos + 5:pos + 9])
            return width, height
        if marker == 0xDA:  # start of scan before any frame header
            return None
        pos += 2 + length
    return None


def _tiff_size(buf):
    order = {b'II': '<', b'MM': '>'}.get(bytes(buf[:2]))
    if order is None or len(buf) < 8 or struct.unpack(order + 'H', buf[2:4])[0] != 42:
        return None
    (ifd,) = struct.unpack(order + 'I', buf[4:8])
    if ifd + 2 > len(buf):
        return None
    (count,) = struct.unpack(order + 'H', buf[ifd:ifd + 2])
    size = {}
    for k in range(count):
        entry = ifd + 2 + 12 * k
        if entry + 12 > len(buf):
            break
        tag, kind = struct.unpack(order + 'HH', buf[entry:entry + 4])
        if tag in (256, 257):  # ImageWidth, ImageLength: SHORT (3) or LONG (4)
            fmt = order + ('H' if kind == 3 else 'I')
            size[tag] = struct.unpack(fmt, buf[entry + 8:entry + 8 + struct.calcsize(fmt)])[0]
    return (size[256], size[257]) if len(size) == 2 else None


def _bmp_size(buf):
    if buf[:2] == b'BM' and len(buf) >= 26:
        width, height = struct.unpack('<ii', buf[18:26])
        return abs(width), abs(height)
    return None


def encoded_image_size(data):
    """Return the ``(width, height)`` a PNG, JPEG, TIFF or BMP header declares, else None.

    Reads only the header, so a file's size can be checked before it is decoded.
    """
    buf = bytes(_as_bytes(data)[:65536])
    for reader in (_png_size, _jpeg_size, _tiff_size, _bmp_size):
        try:
            size = reader(buf)
        except struct.error:
            size = None
        if size is not None:
            return size
    return None


# Decoder messages libjpeg and libpng print on fd 2. A corrupt-data warning means the frame
# decoded to garbage, so it is an error; other library warnings are logged at debug level.
_DECODER_ERRORS = ('Corrupt JPEG data', 'Premature end of JPEG file', 'libpng error',
                   'Invalid SOS parameters', 'Bogus marker length', 'Unsupported marker type')
_DECODER_NOTES = ('libpng warning', 'JPEG', 'TIFF', 'libtiff', 'Warning:')
_native_lock = threading.Lock()
_capture_file = {}  # pid -> the temporary file fd 2 points to during a decode (reused)


def _close_capture_files():
    """Close the capture files (at exit, and the parent's copy after a fork)."""
    for tmp in _capture_file.values():
        tmp.close()
    _capture_file.clear()


atexit.register(_close_capture_files)


def _capture_target():
    """Return the process's reusable capture file, emptied (a new one after a fork)."""
    tmp = _capture_file.get(os.getpid())
    if tmp is None:
        _close_capture_files()
        tmp = _capture_file[os.getpid()] = tempfile.TemporaryFile()
    tmp.seek(0)
    tmp.truncate()
    return tmp


@contextlib.contextmanager
def _native_stderr():
    """Collect what C libraries write to fd 2 during the block into the yielded list.

    The text is appended when the block ends. Lines that are not decoder messages (another
    thread's log line written meanwhile) are written back to fd 2.
    """
    with _native_lock:
        try:
            sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError, AttributeError):
            yield []  # no usable fd 2: decode without collecting
            return
        collected = []
        tmp = _capture_target()
        os.dup2(tmp.fileno(), 2)
        try:
            yield collected
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode('utf-8', errors='replace')
        other = []
        for line in text.splitlines():
            if any(key in line for key in _DECODER_ERRORS + _DECODER_NOTES):
                collected.append(line.strip())
            else:
                other.append(line)
        if other:
            os.write(2, ('\n'.join(other) + '\n').encode())


def decode_image_bytes(data, what, flags=cv2.IMREAD_GRAYSCALE | cv2.IMREAD_ANYDEPTH):
    """Decode encoded image bytes with OpenCV, checking the size first and the decoder after.

    Parameters
    ----------
    data : bytes-like or ndarray of uint8
    what : str
        Names the image in error messages.
    flags : int
        ``cv2.imdecode`` flags.

    Returns
    -------
    image : ndarray
        As ``cv2.imdecode`` returns it.

    Raises
    ------
    ImageDecodeError
        If the header declares more than :data:`MAX_IMAGE_PIXELS`, OpenCV cannot decode the
        data, or the decoder reported corrupt data (libjpeg only warns and returns garbage).
    """
    buf = _as_bytes(data)
    if not buf.size:
        raise ImageDecodeError(what, 'no image data (0 bytes)')
    size = encoded_image_size(buf)
    if size is not None:
        check_pixel_budget(*size, what)
    with _native_stderr() as notes:
        try:
            image = cv2.imdecode(buf, flags)
        except cv2.error as err:
            image, notes_err = None, ' '.join(str(err).split())
        else:
            notes_err = None
    errors = [n for n in notes if any(key in n for key in _DECODER_ERRORS)]
    for note in notes:
        if note not in errors:
            _logger.debug('%s: %s', what, note)
    if image is None or errors:
        why = '; '.join(errors) or notes_err or 'OpenCV cannot decode it'
        raise ImageDecodeError(what, f'cannot decode {buf.size} bytes: {why}')
    check_pixel_budget(image.shape[1], image.shape[0], what)
    return image


