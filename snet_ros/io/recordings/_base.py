# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Shared lifecycle and time checks of the recording readers."""

from __future__ import annotations

from collections.abc import Iterator
import logging
import os
from pathlib import Path
from typing import Self

import cv2
import numpy as np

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

    8-bit files are divided by 255; 16-bit files (PNG/TIFF) by 65535.
    """
    try:
        img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE | cv2.IMREAD_ANYDEPTH)
    except cv2.error as err:
        msg = f'{path}: OpenCV cannot read the image{where}: {err}'
        raise RecordingError(msg) from err
    if img is None:
        what = 'is missing' if not Path(path).exists() else 'cannot be decoded by OpenCV'
        msg = f'{path}: image file {what}{where}'
        raise RecordingError(msg)
    if img.dtype == np.uint8:
        return img.astype(np.float32) / np.float32(255.0)
    if img.dtype == np.uint16:
        return img.astype(np.float32) / np.float32(65535.0)
    return np.clip(img.astype(np.float32), 0.0, 1.0)


def check_finite_pose(path, values, where):
    """Raise RecordingError when any of ``values`` (x, y, z, yaw) is NaN or infinite."""
    if not np.all(np.isfinite(values)):
        msg = f'{path}: non-finite pose {tuple(float(v) for v in values)}{where}'
        raise RecordingError(msg)
