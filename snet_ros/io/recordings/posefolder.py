# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Stream an image folder with a pose file, the way public drone datasets ship (TartanAir).

Layout
------
``path/`` holds a pose file (``*.txt``) and the images, either directly in ``path`` or in a
sub-folder (``image_left/`` in TartanAir). The pose file has one line per frame::

    tx ty tz qx qy qz qw

(whitespace or comma separated; blank lines and ``#`` comments skipped): the position in metres
and the orientation quaternion of the camera body in the world frame. ``frame='ned'`` (the
default, TartanAir: world x north, y east, z down; body x forward, y right, z down) is turned
into ENU by :func:`snet_ros.io.motion.pose_from_ned`; ``frame='enu'`` is taken as is. Yaw is
:func:`snet_ros.io.motion.yaw_from_quaternion`.

Times are ``round(index * 1e9 / rate_hz)`` ns (``rate_hz=10``: TartanAir's 10 Hz).

Images are the files with an image extension sorted by name; frame ``k`` pairs with pose line
``k``. A pose file may describe a longer sequence than the images kept (the shared TartanAir
excerpt: 16 images, 189 pose lines): then only the first ``n_images`` lines are used (and
parsed). Fewer pose lines than images is an error.
"""

from __future__ import annotations

from collections.abc import Iterator
import logging
import os
from pathlib import Path

import numpy as np

from ..errors import MotionError
from ..motion import Pose, pose_from_ned, yaw_from_quaternion
from ._base import Recording, check_finite_pose, read_gray_file
from .errors import RecordingError

__all__ = ['find_pose_folder', 'IMAGE_SUFFIXES', 'PoseFolderRecording']

logger = logging.getLogger(__name__)

IMAGE_SUFFIXES = ('.png', '.jpg', '.jpeg', '.bmp', '.tif', '.tiff', '.pgm', '.ppm')
FRAMES = ('ned', 'enu')


#: Frame rates a pose folder may declare: the frame times are int64 nanoseconds, and below
#: one frame per 1000 s (or above 1 MHz) a rate is a typo, not a camera.
MIN_RATE_HZ, MAX_RATE_HZ = 1e-3, 1e6


def _image_files(folder):
    return sorted(p for p in folder.iterdir()
                  if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)


def find_pose_folder(path: str | os.PathLike, images_dir: str | None = None,
                     pose_file: str | None = None) -> tuple[Path, Path, str] | None:
    """Return ``(images folder, pose file, note)`` for a pose folder, or None if ``path`` isn't.

    Pose file: ``pose_file`` if given, else the ``*.txt`` in ``path`` whose name contains
    ``pose`` (among several: the one sharing the image folder's suffix, e.g. ``pose_left.txt``
    for ``image_left``, else the first by name). Images: ``images_dir`` if given, else ``path``
    itself when it holds images, else its sub-folder holding images (``image_left`` first,
    else the first by name).
    """
    path = Path(path)
    if not path.is_dir():
        return None
    notes = []
    if images_dir is not None:
        folder = path / images_dir
    elif _image_files(path):
        folder = path
    else:
        subs = sorted(p for p in path.iterdir() if p.is_dir() and _image_files(p))
        if not subs:
            return None
        names = [p.name for p in subs]
        folder = path / 'image_left' if 'image_left' in names else subs[0]
        if len(subs) > 1:
            notes.append(f'images {folder.name}/ picked among {names}')
    if pose_file is not None:
        poses = path / pose_file
    else:
        txts = sorted(p for p in path.iterdir() if p.is_file() and p.suffix == '.txt')
        cands = [p for p in txts if 'pose' in p.name.lower()] or txts
        if not cands:
            return None
        suffix = folder.name.split('_', 1)[1] if '_' in folder.name else None
        same = [p for p in cands if suffix and p.stem.endswith('_' + suffix)]
        poses = (same or cands)[0]
        if len(cands) > 1:
            notes.append(f'pose file {poses.name} picked among {[p.name for p in cands]}')
    return folder, poses, '; '.join(notes)


class PoseFolderRecording(Recording):
    """An image folder and a ``tx ty tz qx qy qz qw`` pose file (layout in the module doc).

    Parameters
    ----------
    path : str or Path
        The dataset folder.
    frame : {'ned', 'enu'}, default='ned'
        World frame of the pose file (TartanAir: NED).
    rate_hz : float, default=10.0
        Frame rate; frame ``k`` is at ``k / rate_hz`` seconds.
    images_dir, pose_file : str, default=None
        Relative to ``path``; ``None`` finds them (see :func:`find_pose_folder`).

    Attributes (after ``open``)
    ---------------------------
    image_topic : str
        Name of the image folder; ``motion_topic`` is the pose file's name.
    topics : dict of str to str
        ``{image folder: 'folder/images', pose file: 'txt/pose_<frame>'}``.
    n_images : int
        Image files (= poses used).
    n_pose_lines : int
        Non-blank lines in the pose file.
    duration_s : float
        ``(n_images - 1) / rate_hz``.
    """

    kind = 'pose_folder'

    def __init__(self, path: str | os.PathLike, frame: str = 'ned', rate_hz: float = 10.0,
                 images_dir: str | None = None, pose_file: str | None = None) -> None:
        super().__init__(path)
        self.frame = frame
        self.rate_hz = rate_hz
        self.images_dir = images_dir
        self.pose_file = pose_file
        self.n_pose_lines = None
        self._files = []
        self._poses = []

    def open(self) -> None:
        """List the images and read the pose lines they need."""
        if self._is_open:
            return
        if self.frame not in FRAMES:
            msg = f"{self.path}: frame must be 'ned' or 'enu', got {self.frame!r}"
            raise RecordingError(msg)
        try:
            rate = float(self.rate_hz)
        except (TypeError, ValueError) as err:
            msg = f'{self.path}: rate_hz must be a positive number, got {self.rate_hz!r}'
            raise RecordingError(msg) from err
        if not MIN_RATE_HZ <= rate <= MAX_RATE_HZ:
            msg = (f'{self.path}: rate_hz must be between {MIN_RATE_HZ:g} and '
                   f'{MAX_RATE_HZ:g} Hz, got {self.rate_hz!r}')
            raise RecordingError(msg)
        if not self.path.is_dir():
            msg = f'{self.path}: pose folder does not exist or is not a folder'
            raise RecordingError(msg)
        found = find_pose_folder(self.path, self.images_dir, self.pose_file)
        if found is None:
            msg = f'{self.path}: no images with a pose .txt file found'
            raise RecordingError(msg)
        folder, pose_path, note = found
        if not folder.is_dir():
            msg = f'{self.path}: image folder {folder} does not exist'
            raise RecordingError(msg)
        if not pose_path.is_file():
            msg = f'{self.path}: pose file {pose_path} does not exist'
            raise RecordingError(msg)
        files = _image_files(folder)
        if not files:
            msg = f'{self.path}: no image files ({", ".join(IMAGE_SUFFIXES)}) in {folder}'
            raise RecordingError(msg)
        lines = self._read_lines(pose_path)
        if len(lines) < len(files):
            msg = (f'{pose_path}: {len(lines)} pose lines for {len(files)} images in {folder}; '
                   f'need at least one line per image')
            raise RecordingError(msg)
        if len(lines) > len(files):
            logger.info('%s: %d pose lines, %d images: using the first %d lines',
                        pose_path, len(lines), len(files), len(files))
        self._poses = [self._parse_pose(pose_path, k, line_no, text, rate)
                       for k, (line_no, text) in enumerate(lines[:len(files)])]
        self._files = files
        self.n_pose_lines = len(lines)
        self.n_images = len(files)
        self.duration_s = (len(files) - 1) / rate
        self.image_topic = folder.name if folder != self.path else '.'
        self.motion_topic = pose_path.name
        self.topics = {self.image_topic: 'folder/images',
                       self.motion_topic: f'txt/pose_{self.frame}'}
        extra = f'; {note}' if note else ''
        self.picked = {'image': f'{self.image_topic} ({len(files)} files sorted by name{extra})',
                       'motion': (f'{self.motion_topic} (first {len(files)} of {len(lines)} '
                                  f'lines, {self.frame.upper()} at {rate:g} Hz)')}
        if note:
            logger.info('%s: %s', self.path, note)
        self._is_open = True

    @staticmethod
    def _read_lines(pose_path):
        try:
            with open(pose_path, encoding='utf-8') as fh:
                return [(no, text) for no, text in enumerate(fh, start=1)
                        if text.strip() and not text.lstrip().startswith('#')]
        except (OSError, UnicodeDecodeError) as err:
            msg = f'{pose_path}: cannot read pose file: {err}'
            raise RecordingError(msg) from err

    def _parse_pose(self, pose_path, index, line_no, text, rate):
        fields = text.replace(',', ' ').split()
        if len(fields) != 7:
            msg = (f'{pose_path}: line {line_no} has {len(fields)} fields, expected 7 '
                   f'(tx ty tz qx qy qz qw)')
            raise RecordingError(msg)
        try:
            tx, ty, tz, qx, qy, qz, qw = (float(v) for v in fields)
        except ValueError as err:
            msg = f'{pose_path}: line {line_no} is not numeric: {text.strip()!r}'
            raise RecordingError(msg) from err
        where = f' at line {line_no}'
        check_finite_pose(pose_path, (tx, ty, tz, qx, qy, qz, qw), where)
        t_ns = round(index * 1e9 / rate)
        try:
            yaw = yaw_from_quaternion(qx, qy, qz, qw)
            if self.frame == 'ned':
                return pose_from_ned(t_ns, tx, ty, tz, yaw)
        except MotionError as err:
            msg = f'{pose_path}: unusable pose{where}: {err}'
            raise RecordingError(msg) from err
        return Pose(t_ns, tx, ty, tz, yaw)

    def close(self) -> None:
        """Forget the file list and poses."""
        self._files = []
        self._poses = []
        super().close()

    def images(self) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(t_ns, gray)`` per image file, read when reached; float32 (H, W) in [0, 1]."""
        self._check_open()
        for pose, image_path in zip(self._poses, self._files):
            yield pose.t_ns, read_gray_file(image_path, f' (frame {image_path.name})')

    def poses(self) -> Iterator[Pose]:
        """Yield the :class:`~snet_ros.io.motion.Pose` of each image (ENU, metres, radians)."""
        self._check_open()
        yield from self._poses
