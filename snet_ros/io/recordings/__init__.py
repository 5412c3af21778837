# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Recordings read as streams: ROS 1/2 bags, CSV pose logs, image folders with a pose file.

Every reader is a context manager with one lifecycle and the same shape::

    with open_recording(path) as rec:
        rec.image_topic, rec.motion_topic, rec.topics, rec.duration_s, rec.n_images, rec.picked
        for t_ns, gray in rec.images():     # one decoded float32 (H, W) frame at a time
            ...
        poses = list(rec.poses())           # snet_ros.io.motion.Pose, ENU metres / radians

Times are integer nanoseconds and strictly increasing per stream. Every failure raises
:class:`RecordingError` with a one-line message naming the file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ._base import Recording
from .csvlog import CsvRecording
from .errors import RecordingError
from .posefolder import PoseFolderRecording, find_pose_folder
from .rosbag import RosbagRecording

__all__ = ['CsvRecording', 'open_recording', 'PoseFolderRecording', 'RecordingError',
           'RosbagRecording', 'SUPPORTED']

SUPPORTED = ('a ROS 1 .bag file', 'a ROS 2 bag (folder with metadata.yaml, .mcap or .db3)',
             'a .csv pose log (t,image,x,y,z,yaw)',
             'a folder of images with a pose .txt (tx ty tz qx qy qz qw per line)')


def open_recording(path: str | os.PathLike, image_topic: str | None = None,
                   odom_topic: str | None = None, **kwargs: Any) -> Recording:
    """Return the reader (not yet open; use it in a ``with`` block) for what ``path`` is.

    Parameters
    ----------
    path : str or Path
        ``.bag`` -> :class:`RosbagRecording` (ROS 1); folder with ``metadata.yaml`` or a
        ``.mcap`` / ``.db3`` file or folder -> :class:`RosbagRecording` (ROS 2); ``.csv`` ->
        :class:`CsvRecording`; folder with images and a pose ``.txt`` ->
        :class:`PoseFolderRecording`.
    image_topic, odom_topic : str, default=None
        Bags only; ``None`` auto-picks (see :mod:`snet_ros.io.recordings.rosbag`).
    **kwargs
        Passed to the reader: ``typestore`` (bags); ``frame``, ``rate_hz``, ``images_dir``,
        ``pose_file`` (pose folders).

    Raises
    ------
    RecordingError
        If the path does not exist or is none of the supported kinds, or a keyword does not
        apply to that kind.
    """
    path = Path(path)
    if not path.exists():
        msg = f'{path}: recording does not exist'
        raise RecordingError(msg)
    is_bag = (path.is_file() and path.suffix in ('.bag', '.mcap', '.db3')) or (
        path.is_dir() and ((path / 'metadata.yaml').is_file()
                           or any(p.suffix in ('.mcap', '.db3') for p in path.iterdir())))
    if is_bag:
        return _build(RosbagRecording, path, kwargs, image_topic=image_topic,
                      odom_topic=odom_topic)
    if image_topic is not None or odom_topic is not None:
        msg = f'{path}: image_topic / odom_topic apply to bags only, and this is not a bag'
        raise RecordingError(msg)
    if path.is_file() and path.suffix.lower() == '.csv':
        return _build(CsvRecording, path, kwargs)
    if path.is_dir() and find_pose_folder(path) is not None:
        return _build(PoseFolderRecording, path, kwargs)
    msg = f'{path}: unsupported recording; supported: {"; ".join(SUPPORTED)}'
    raise RecordingError(msg)


def _build(cls, path, kwargs, **fixed):
    try:
        return cls(path, **fixed, **kwargs)
    except TypeError as err:
        msg = f'{path}: {cls.__name__} does not take {sorted(kwargs)}: {err}'
        raise RecordingError(msg) from err
