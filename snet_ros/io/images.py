# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Camera messages to grayscale arrays, and grayscale frames to retina vectors.

The functions read the standard fields of ``sensor_msgs/msg/Image`` (``height``, ``width``,
``encoding``, ``is_bigendian``, ``step``, ``data``) and ``sensor_msgs/msg/CompressedImage``
(``format``, ``data``) from any object that has them: rclpy messages, rosbags-deserialised
messages or a ``types.SimpleNamespace``. Nothing here imports ROS.
"""

from __future__ import annotations

import array
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike

from . import image_decode
from .errors import ImageFormatError
from .image_decode import ImageDecodeError, encoded_image_size

__all__ = ['ENCODINGS', 'image_msg_to_gray', 'compressed_msg_to_gray', 'to_gray', 'to_retina',
           'image_fields', 'WRITE_ENCODINGS', 'encoded_image_size',
           'decode_image_bytes']


# encoding -> (numpy base type, channels, channel order for colour or None)
ENCODINGS = {
    'mono8': ('u1', 1, None),
    '8UC1': ('u1', 1, None),
    'mono16': ('u2', 1, None),
    '16UC1': ('u2', 1, None),
    '32FC1': ('f4', 1, None),
    'rgb8': ('u1', 3, 'rgb'),
    'bgr8': ('u1', 3, 'bgr'),
    'rgba8': ('u1', 4, 'rgb'),
    'bgra8': ('u1', 4, 'bgr'),
}

_TO_GRAY_CODE = {
    ('rgb', 3): cv2.COLOR_RGB2GRAY, ('bgr', 3): cv2.COLOR_BGR2GRAY,
    ('rgb', 4): cv2.COLOR_RGBA2GRAY, ('bgr', 4): cv2.COLOR_BGRA2GRAY,
}

_INTERPOLATIONS = {'area': cv2.INTER_AREA, 'bilinear': cv2.INTER_LINEAR}


def decode_image_bytes(data, what):
    """Decode with :func:`snet_ros.io.image_decode.decode_image_bytes`; raise ImageFormatError.

    The pixel budget is checked from the header and corrupt data reported by the decoder is
    an error.
    """
    try:
        return image_decode.decode_image_bytes(data, what)
    except ImageDecodeError as err:
        raise ImageFormatError(str(err)) from err


def _as_bytes_array(data):
    """View ``data`` as a flat uint8 array, copying only when it is a Python list."""
    if isinstance(data, np.ndarray):
        if data.dtype != np.uint8:
            data = np.ascontiguousarray(data).view(np.uint8)
        return data.reshape(-1)
    if isinstance(data, (bytes, bytearray, memoryview, array.array)):
        # array.array('B') is what rclpy gives for uint8[]; frombuffer shares its memory
        return np.frombuffer(data, dtype=np.uint8)
    return np.asarray(data, dtype=np.uint8).reshape(-1)


def image_msg_to_gray(msg: Any) -> np.ndarray:
    """Convert a ``sensor_msgs/Image``-like message to a grayscale float image.

    Parameters
    ----------
    msg : object
        With ``height``, ``width``, ``encoding``, ``step``, ``data`` and ``is_bigendian``
        (missing ``is_bigendian`` means little-endian). ``data`` may be ``bytes``,
        ``bytearray``, ``array.array('B')`` (rclpy), a list of ints or a numpy array.
        Supported encodings are the keys of :data:`ENCODINGS`.

    Returns
    -------
    gray : ndarray of float32 of shape (height, width)
        Intensities in [0, 1]. 8-bit values are divided by 255 and 16-bit ones by 65535.
        Colour is weighted like OpenCV's ``cvtColor`` (ITU-R BT.601:
        ``0.299 R + 0.587 G + 0.114 B``); alpha is ignored.
        ``32FC1`` values are clipped to [0, 1] and NaN becomes 0. They are clipped, not
        normalised per frame, because a per-frame min/max stretch would change the intensity
        of the same scene from one frame to the next, and the model predicts ``i1`` from
        ``i0`` on one fixed intensity scale.

    Raises
    ------
    ImageFormatError
        If the encoding is unsupported, ``step < width * bytes_per_pixel``, or
        ``len(data) != step * height``. The message names the encoding and the size.
    """
    encoding = str(msg.encoding)
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    if encoding not in ENCODINGS:
        msg_ = (f'image_msg_to_gray: unsupported encoding {encoding!r} ({width}x{height}); '
                f'supported: {", ".join(ENCODINGS)}')
        raise ImageFormatError(msg_)
    base, channels, order = ENCODINGS[encoding]
    itemsize = int(base[1])
    bpp = itemsize * channels
    if height <= 0 or width <= 0:
        msg_ = f'image_msg_to_gray: {encoding} image has an empty size {width}x{height}'
        raise ImageFormatError(msg_)
    try:
        image_decode.check_pixel_budget(width, height, f'image_msg_to_gray: {encoding} image')
    except ImageDecodeError as err:
        raise ImageFormatError(str(err)) from err
    if step < width * bpp:
        msg_ = (f'image_msg_to_gray: {encoding} image {width}x{height} has step {step} < '
                f'width * {bpp} bytes per pixel = {width * bpp}')
        raise ImageFormatError(msg_)
    buf = _as_bytes_array(msg.data)
    if buf.size != step * height:
        msg_ = (f'image_msg_to_gray: {encoding} image {width}x{height} (step {step}) needs '
                f'{step * height} bytes of data, got {buf.size}')
        raise ImageFormatError(msg_)
    endian = '>' if getattr(msg, 'is_bigendian', 0) else '<'
    dtype = np.dtype(base if itemsize == 1 else endian + base)
    # a strided view over the buffer: row padding (step) is skipped without a copy
    pix = np.ndarray((height, width, channels), dtype=dtype, buffer=buf,
                     strides=(step, bpp, itemsize))
    if channels == 1:
        pix = pix[:, :, 0]
        if base == 'u1':
            return pix.astype(np.float32) * np.float32(1.0 / 255.0)
        if base == 'u2':
            return pix.astype(np.float32) * np.float32(1.0 / 65535.0)
        gray = pix.astype(np.float32)  # native byte order, a copy
        np.nan_to_num(gray, copy=False, nan=0.0)
        return np.clip(gray, 0.0, 1.0, out=gray)
    # cvtColor wants a contiguous array; the copy is of the 8-bit data only
    gray8 = cv2.cvtColor(np.ascontiguousarray(pix), _TO_GRAY_CODE[(order, channels)])
    return gray8.astype(np.float32) * np.float32(1.0 / 255.0)


def compressed_msg_to_gray(msg: Any) -> np.ndarray:
    """Decode a ``sensor_msgs/CompressedImage``-like message to a grayscale float image.

    Parameters
    ----------
    msg : object
        With ``format`` (e.g. ``'jpeg'``, ``'png'``, ``'bgr8; jpeg compressed bgr8'``) and
        ``data`` (the compressed bytes). ``compressedDepth`` payloads are not supported.

    Returns
    -------
    gray : ndarray of float32 of shape (height, width)
        Intensities in [0, 1]; 16-bit PNGs are divided by 65535.

    Raises
    ------
    ImageFormatError
        If OpenCV cannot decode the data, the decoder reports corrupt data, or the header
        declares more than :data:`snet_ros.io.image_decode.MAX_IMAGE_PIXELS`; the message names
        the format and the byte count.
    """
    fmt = str(msg.format)
    if 'compresseddepth' in fmt.lower():
        msg_ = f'compressed_msg_to_gray: format {fmt!r} (compressedDepth) is not supported'
        raise ImageFormatError(msg_)
    try:
        gray = image_decode.decode_image_bytes(msg.data, 'compressed_msg_to_gray')
    except ImageDecodeError as err:
        size = _as_bytes_array(msg.data).size
        msg_ = f'compressed_msg_to_gray: {size} bytes of format {fmt!r}: {err.reason}'
        raise ImageFormatError(msg_) from err
    if gray.dtype not in (np.uint8, np.uint16):
        msg_ = (f'compressed_msg_to_gray: format {fmt!r} decodes to {gray.dtype}, expected '
                '8 or 16 bit')
        raise ImageFormatError(msg_)
    scale = 1.0 / 65535.0 if gray.dtype == np.uint16 else 1.0 / 255.0
    return gray.astype(np.float32) * np.float32(scale)


def to_gray(msg: Any) -> np.ndarray:
    """Convert an ``Image`` or ``CompressedImage``-like message (has ``format``) to gray.

    See :func:`image_msg_to_gray` and :func:`compressed_msg_to_gray`.
    """
    if hasattr(msg, 'format') and not hasattr(msg, 'encoding'):
        return compressed_msg_to_gray(msg)
    return image_msg_to_gray(msg)


def to_retina(gray: ArrayLike, retina_shape: tuple[int, int] = (15, 15),
              interpolation: str = 'area') -> np.ndarray:
    """Resize a grayscale frame to the retina and flatten it row-major.

    Parameters
    ----------
    gray : ndarray of shape (height, width)
        Float intensities in [0, 1]; ``uint8`` and ``uint16`` images are scaled by 1/255 and
        1/65535 (e.g. a frame read with ``cv2.imread(path, cv2.IMREAD_GRAYSCALE)``).
    retina_shape : tuple of int, default=(15, 15)
        ``(rows, cols)`` of the retina.
    interpolation : {'area', 'bilinear'}, default='area'
        ``'area'`` (``cv2.INTER_AREA``): each retina pixel is the mean of the source pixels
        its footprint covers, weighted by overlap. The paper says "bilinear subsampling", but
        a plain bilinear resize (``'bilinear'``, ``cv2.INTER_LINEAR``) of an HD frame to 15x15
        reads only the 4 pixels around each sample point, so it aliases badly and is noisy
        from frame to frame. Area averaging is the anti-aliased equivalent and is the
        default; for upscaling or mild reductions both agree closely.

    Returns
    -------
    retina : ndarray of float64 of shape (rows * cols,)
    """
    if interpolation not in _INTERPOLATIONS:
        msg = (f"to_retina (interpolation): expected 'area' or 'bilinear', "
               f'got {interpolation!r}')
        raise ValueError(msg)
    arr = np.asarray(gray)
    if arr.ndim != 2 or arr.size == 0:
        msg = f'to_retina (gray): expected a non-empty 2-D image, got shape {arr.shape}'
        raise ValueError(msg)
    rows, cols = (int(v) for v in retina_shape)
    if arr.dtype == np.uint8:
        arr = arr.astype(np.float32) * np.float32(1.0 / 255.0)
    elif arr.dtype == np.uint16:
        arr = arr.astype(np.float32) * np.float32(1.0 / 65535.0)
    elif arr.dtype not in (np.float32, np.float64):
        arr = arr.astype(np.float32)
    small = cv2.resize(arr, (cols, rows), interpolation=_INTERPOLATIONS[interpolation])
    return small.astype(np.float64).reshape(-1)


#: Encodings :func:`image_fields` writes.
WRITE_ENCODINGS = ('mono8', 'mono16', '32FC1', 'rgb8', 'bgr8')


def image_fields(image: ArrayLike, encoding: str = 'mono8') -> dict[str, Any]:
    """Return the fields of a ``sensor_msgs/Image`` holding ``image``.

    The one encoder of the package: the sim's camera, the learner's retina images and maps,
    and the tests all build their messages with it.

    Parameters
    ----------
    image : array-like of shape (height, width) or (height, width, 3)
        Gray or RGB. ``uint8`` values are taken as they are (0..255); any other dtype is an
        intensity in [0, 1], clipped for the integer encodings (NaN becomes 0). ``32FC1``
        keeps float values unclipped, since residuals are signed.
    encoding : {'mono8', 'mono16', '32FC1', 'rgb8', 'bgr8'}
        A gray image written as ``rgb8`` / ``bgr8`` repeats its value in all channels.

    Returns
    -------
    fields : dict
        ``height``, ``width``, ``encoding``, ``is_bigendian=0``, ``step`` and ``data``
        (``bytes``, which rclpy's ``uint8[]`` setter accepts quickly), e.g.
        ``Image(header=header, **image_fields(g))``.
    """
    arr = np.asarray(image)
    if encoding not in WRITE_ENCODINGS:
        msg = f'image_fields (encoding): expected one of {WRITE_ENCODINGS}, got {encoding!r}'
        raise ValueError(msg)
    color = arr.ndim == 3 and arr.shape[2] == 3
    if not (arr.ndim == 2 or color) or (color and encoding not in ('rgb8', 'bgr8')):
        msg = (f'image_fields (image): expected a 2-D gray image (or H x W x 3 for rgb8 / '
               f'bgr8), got shape {arr.shape} for {encoding}')
        raise ValueError(msg)
    height, width = arr.shape[:2]
    scale = 1.0 / 255.0 if arr.dtype == np.uint8 else 1.0
    values = arr.astype(np.float64) * scale
    if encoding == '32FC1':
        data, step = np.ascontiguousarray(values, dtype='<f4').tobytes(), 4 * width
    else:
        values = np.clip(np.nan_to_num(values, nan=0.0), 0.0, 1.0)
        if encoding == 'mono16':
            data, step = np.rint(values * 65535.0).astype('<u2').tobytes(), 2 * width
        else:
            u8 = arr if arr.dtype == np.uint8 else np.rint(values * 255.0).astype(np.uint8)
            if encoding in ('rgb8', 'bgr8'):
                if not color:
                    u8 = np.repeat(u8[:, :, None], 3, axis=2)
                if encoding == 'bgr8':
                    u8 = u8[:, :, ::-1]
            data, step = np.ascontiguousarray(u8).tobytes(), width * (3 if u8.ndim == 3 else 1)
    return {'height': height, 'width': width, 'encoding': encoding, 'is_bigendian': 0,
            'step': step, 'data': data}
