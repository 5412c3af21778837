# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Shared lifecycle and time checks of the recording readers."""

from __future__ import annotations

from collections.abc import Iterator
import logging
import os
from pathlib import Path
from typing import Self

import numpy as np

from ..image_decode import ImageDecodeError, decode_image_bytes
from ..motion import Pose
from .errors import RecordingError

__all__ = ['Recording']

logger = logging.getLogger(__name__)


class Recording:
    """Base of the readers: one lifecycle (``open`` -> iterate -> ``close``), a context manager.

    Subclasses set, in ``open``: ``image_topic``, ``motion_topic``, ``topics`` (name -> msgtype),
    ``duration_s``, ``n_images`` (``None`` when not cheaply known) and ``picked`` (role ->
    sentence saying how the stream was chosen), and implement ``images()`` and ``poses()``.
    """

    kind = 'recording'

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.image_topic = None
        self.motion_topic = None
        self.topics = {}
        self.duration_s = 0.0
        self.n_images = None
        self.picked = {}
        self._is_open = False

    def open(self) -> None:
        """Open the recording; raise RecordingError when it cannot be read."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the file handles (idempotent)."""
        self._is_open = False

    def images(self) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(t_ns, gray)`` with gray a float32 ndarray of shape (H, W) in [0, 1]."""
        raise NotImplementedError

    def poses(self) -> Iterator[Pose]:
        """Yield :class:`snet_ros.io.motion.Pose` in time order."""
        raise NotImplementedError

    def __enter__(self) -> Self:
        self.open()
        return self

    def __exit__(self, exc_type: object, exc_val: object, exc_tb: object) -> bool:
        self.close()
        return False

    def __repr__(self):
        return (f'{type(self).__name__}({str(self.path)!r}, image_topic={self.image_topic!r}, '
                f'motion_topic={self.motion_topic!r}, n_images={self.n_images}, '
                f'duration_s={self.duration_s:.3f})')

    def _check_open(self):
        if not self._is_open:
            msg = f'{self.path}: {type(self).__name__} is not open (use it in a with block)'
            raise RecordingError(msg)


class StrictlyIncreasing:
    """Check that the times of one stream go strictly forward; name the stream when not."""

    def __init__(self, path, stream):
        self.path = path
        self.stream = stream
        self.last = None
        self.count = 0

    def __call__(self, t_ns, where=''):
        if self.last is not None and t_ns <= self.last:
            what = 'repeats' if t_ns == self.last else 'goes backwards'
            msg = (f'{self.path}: time {what} in {self.stream}{where}: {t_ns} ns after '
                   f'{self.last} ns (sample {self.count})')
            raise RecordingError(msg)
        self.last = t_ns
        self.count += 1


def read_gray_file(path, where=''):
    """Read an image file with OpenCV as float32 grayscale of shape (H, W) in [0, 1].

    8-bit files are divided by 255; 16-bit files (PNG/TIFF) by 65535; float files (TIFF) must
    hold finite values and are clipped to [0, 1]. The header's size is checked against
    :data:`snet_ros.io.image_decode.MAX_IMAGE_PIXELS` before decoding, and a frame the decoder
    reports as corrupt is refused rather than used.
    """
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError as err:
        msg = f'{path}: image file is missing{where}'
        raise RecordingError(msg) from err
    except OSError as err:
        msg = f'{path}: cannot read the image file{where}: {err.strerror or err}'
        raise RecordingError(msg) from err
    try:
        img = decode_image_bytes(data, str(path))
    except ImageDecodeError as err:
        if err.over_budget:
            msg = f'{path}: {err.reason}{where}'
        else:
            msg = f'{path}: image file cannot be decoded by OpenCV{where}: {err.reason}'
        raise RecordingError(msg) from err
    if img.dtype == np.uint8:
        return img.astype(np.float32) / np.float32(255.0)
    if img.dtype == np.uint16:
        return img.astype(np.float32) / np.float32(65535.0)
    img = img.astype(np.float32)
    if not np.all(np.isfinite(img)):
        bad = int(np.count_nonzero(~np.isfinite(img)))
        msg = f'{path}: float image holds {bad} NaN or inf pixel values{where}'
        raise RecordingError(msg)
    return np.clip(img, 0.0, 1.0)


#: The largest pose coordinate accepted, in metres: far beyond any flight (UTM northings are
#: below 1e7 m), small enough that differences of poses stay exact to millimetres.
MAX_POSE_COORDINATE_M = 1e9


def check_finite_pose(path, values, where, n_coordinates=3):
    """Raise RecordingError when any of ``values`` is NaN or infinite, or too large.

    The first ``n_coordinates`` values are positions in metres and must not exceed
    :data:`MAX_POSE_COORDINATE_M` in magnitude; the rest (angles, quaternions) only finite.
    """
    if not np.all(np.isfinite(values)):
        msg = f'{path}: non-finite pose {tuple(float(v) for v in values)}{where}'
        raise RecordingError(msg)
    if any(abs(float(v)) > MAX_POSE_COORDINATE_M for v in values[:n_coordinates]):
        msg = (f'{path}: pose {tuple(float(v) for v in values)}{where} has a coordinate '
               f'beyond {MAX_POSE_COORDINATE_M:g} m')
        raise RecordingError(msg)
