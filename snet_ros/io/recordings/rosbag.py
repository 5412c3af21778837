# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Stream images and poses out of ROS 1 (``.bag``) and ROS 2 (sqlite3 / mcap) bags.

Built on rosbags' ``AnyReader``. ROS 1 bags carry their message definitions, so custom types
such as ``ardrone_autonomy/msg/Navdata`` decode without registering anything. ROS 2 bags written
without definitions are decoded with the ROS 2 Jazzy typestore (or the ``typestore`` given).

Times
-----
Every sample's time is integer nanoseconds: ``header.stamp`` when it is nonzero, else the time
the bag recorded the message at (receive time). Within one stream the times must go strictly
forward; a repeat or a step back raises :class:`RecordingError`.

Topic auto-pick
---------------
Images (``image_topic=None``): ``/ardrone/front/image_raw``, then ``/ardrone/image_raw``, then
any ``sensor_msgs/msg/Image`` or ``sensor_msgs/msg/CompressedImage`` topic; among several the
one with most messages wins, ties broken by name. Motion (``odom_topic=None``):
``nav_msgs/msg/Odometry`` topics first (``/ardrone/odometry``, ``/odom``, ``/odometry``, then
most messages, then name), else ``ardrone_autonomy/msg/Navdata`` (``/ardrone/navdata`` first).
Each choice is logged at INFO and written to ``rec.picked[role]``.

Navdata to Pose
---------------
ardrone_autonomy publishes Navdata already in ROS body axes (x forward, y left, angles
counter-clockwise positive). ``yaw = radians(rotZ)`` (rotZ in degrees), ``z = altd / 1000``
(altd in mm, as the driver's own odometry reads it; the .msg comment says cm), and the body
velocities ``vx, vy`` (mm/s) are rotated into the world by the yaw and integrated with the
trapezoid rule from ``x = y = 0`` at the first message::

    v_w(k) = R(yaw_k) [vx_k, vy_k] / 1000
    p(k) = p(k-1) + (v_w(k-1) + v_w(k)) / 2 * (t_k - t_{k-1})
"""

from __future__ import annotations

from collections.abc import Iterator
import logging
import math
import os
import sqlite3
import struct

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.highlevel.anyreader import AnyReaderError
from rosbags.rosbag1 import ReaderError as Reader1Error
from rosbags.rosbag2 import ReaderError as Reader2Error
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, TypesysError, get_typestore

from ..errors import ImageFormatError, StreamError
from ..images import to_gray
from ..motion import Pose, pose_from_odometry, stamp_to_ns, wrap_angle
from ._base import Recording, StrictlyIncreasing, check_finite_pose
from .errors import RecordingError

__all__ = ['IMAGE_TYPES', 'NAVDATA_TYPE', 'ODOMETRY_TYPE', 'RosbagRecording']

logger = logging.getLogger(__name__)

IMAGE_TYPES = ('sensor_msgs/msg/Image', 'sensor_msgs/msg/CompressedImage')
ODOMETRY_TYPE = 'nav_msgs/msg/Odometry'
NAVDATA_TYPE = 'ardrone_autonomy/msg/Navdata'
PREFERRED_IMAGE_TOPICS = ('/ardrone/front/image_raw', '/ardrone/image_raw')
PREFERRED_ODOMETRY_TOPICS = ('/ardrone/odometry', '/odom', '/odometry')
PREFERRED_NAVDATA_TOPICS = ('/ardrone/navdata',)
ROS2_SUFFIXES = ('.mcap', '.db3')

# What rosbags and its storage back ends raise on truncated or corrupt files.
_LOW_ERRORS = (AnyReaderError, Reader1Error, Reader2Error, SerdeError, TypesysError, OSError,
               sqlite3.Error, struct.error, EOFError, IndexError, KeyError, ValueError,
               AssertionError, RuntimeError, OverflowError, UnicodeDecodeError)


def _stamp_ns(msg, t_bag):
    """``header.stamp`` in ns when the message has a nonzero one, else the bag time."""
    header = getattr(msg, 'header', None)
    if header is not None:
        t_ns = stamp_to_ns(header.stamp)
        if t_ns != 0:
            return t_ns
    return int(t_bag)


def _resolve_bag_path(path):
    """Return ``(path given to AnyReader, 1 or 2)``; a ROS 2 bag is its folder when it has one."""
    if path.is_file() and path.suffix == '.bag':
        return path, 1
    if path.is_file() and path.suffix in ROS2_SUFFIXES:
        if (path.parent / 'metadata.yaml').is_file():
            return path.parent, 2
        return path, 2
    if path.is_dir():
        if (path / 'metadata.yaml').is_file():
            return path, 2
        files = sorted(p for p in path.iterdir() if p.suffix in ROS2_SUFFIXES)
        if len(files) == 1:
            return files[0], 2
        if files:
            msg = (f'{path}: ROS 2 bag folder has no metadata.yaml and several storage files '
                   f'({", ".join(p.name for p in files)}); give one file')
            raise RecordingError(msg)
    msg = f'{path}: not a ROS 1 .bag file nor a ROS 2 bag (folder with metadata.yaml, .mcap, .db3)'
    raise RecordingError(msg)


def _pick(candidates, preferred, counts):
    """Preferred names in order, else most messages then name; return ``(topic, reason)``."""
    for name in preferred:
        if name in candidates:
            return name, 'preferred name'
    ranked = sorted(candidates, key=lambda name: (-counts[name], name))
    if len(ranked) == 1:
        return ranked[0], 'only candidate'
    return ranked[0], (f'most messages ({counts[ranked[0]]}) among {len(ranked)} candidates '
                       f'{ranked}, ties broken by name')


class RosbagRecording(Recording):
    """A ROS 1 or ROS 2 bag read one message at a time.

    Parameters
    ----------
    path : str or Path
        A ``.bag`` file, a ROS 2 bag folder (``metadata.yaml``), or a ``.mcap`` / ``.db3`` file.
    image_topic : str, default=None
        ``sensor_msgs/msg/Image`` or ``CompressedImage`` topic; ``None`` auto-picks (module doc).
    odom_topic : str, default=None
        ``nav_msgs/msg/Odometry`` or ``ardrone_autonomy/msg/Navdata`` topic; ``None`` auto-picks.
    typestore : rosbags Typestore, default=None
        For ROS 2 bags without embedded definitions; ``None`` means ROS 2 Jazzy.

    Attributes (after ``open``)
    ---------------------------
    image_topic, motion_topic : str or None
        The streams ``images()`` and ``poses()`` read (``None`` when the bag has none).
    motion_type : str or None
        msgtype of ``motion_topic``.
    topics : dict of str to str
        Every topic of the bag and its msgtype.
    counts : dict of str to int
        Messages per topic, from the bag index.
    duration_s : float
        Time between the first and last message of the bag (receive times).
    n_images : int or None
        Messages on ``image_topic``.
    picked : dict of str to str
        ``'image'`` / ``'motion'`` -> how the topic was chosen.
    """

    kind = 'rosbag'

    def __init__(self, path: str | os.PathLike, image_topic: str | None = None,
                 odom_topic: str | None = None, typestore: object | None = None) -> None:
        super().__init__(path)
        self._image_topic_arg = image_topic
        self._odom_topic_arg = odom_topic
        self._typestore = typestore
        self._reader = None
        self.ros_version = None
        self.motion_type = None
        self.counts = {}

    # -- lifecycle ---------------------------------------------------------------------------
    def open(self) -> None:
        """Open the bag, read its index and pick the topics."""
        if self._is_open:
            return
        if not self.path.exists():
            msg = f'{self.path}: recording does not exist'
            raise RecordingError(msg)
        bag_path, self.ros_version = _resolve_bag_path(self.path)
        typestore = self._typestore or get_typestore(Stores.ROS2_JAZZY)
        try:
            reader = AnyReader([bag_path], default_typestore=typestore)
            reader.open()
        except (FileNotFoundError, *_LOW_ERRORS) as err:
            msg = f'{self.path}: cannot open bag (truncated or corrupt?): {_one_line(err)}'
            raise RecordingError(msg) from err
        self._reader = reader
        self._is_open = True
        try:
            infos = reader.topics
            self.topics = {name: info.msgtype for name, info in infos.items()}
            self.counts = {name: int(info.msgcount) for name, info in infos.items()}
            self.duration_s = reader.duration / 1e9 if reader.message_count else 0.0
            self._pick_topics()
        except BaseException:
            self.close()
            raise
        self.n_images = self.counts.get(self.image_topic) if self.image_topic else None

    def close(self) -> None:
        """Close the bag (idempotent)."""
        if self._reader is not None:
            reader, self._reader = self._reader, None
            try:
                reader.close()
            except _LOW_ERRORS:
                logger.debug('closing %s failed', self.path, exc_info=True)
        super().close()

    # -- topics ------------------------------------------------------------------------------
    def _topic_list(self):
        return ', '.join(f'{name} ({typ})' for name, typ in sorted(self.topics.items())) or 'none'

    def _check_given(self, topic, types, role):
        if topic not in self.topics:
            msg = f'{self.path}: no {role} topic {topic!r}; topics: {self._topic_list()}'
            raise RecordingError(msg)
        if self.topics[topic] not in types:
            msg = (f'{self.path}: {role} topic {topic!r} is {self.topics[topic]}, expected one '
                   f'of {", ".join(types)}')
            raise RecordingError(msg)

    def _pick_topics(self):
        motion_types = (ODOMETRY_TYPE, NAVDATA_TYPE)
        if self._image_topic_arg is not None:
            self._check_given(self._image_topic_arg, IMAGE_TYPES, 'image')
            self.image_topic = self._image_topic_arg
            self.picked['image'] = f'{self.image_topic} (given)'
        else:
            images = [n for n, t in self.topics.items() if t in IMAGE_TYPES]
            if images:
                self.image_topic, why = _pick(images, PREFERRED_IMAGE_TOPICS, self.counts)
                self.picked['image'] = f'{self.image_topic} (auto: {why})'
            else:
                self.picked['image'] = 'none (no Image or CompressedImage topic)'
        if self._odom_topic_arg is not None:
            self._check_given(self._odom_topic_arg, motion_types, 'motion')
            self.motion_topic = self._odom_topic_arg
            self.picked['motion'] = f'{self.motion_topic} (given)'
        else:
            odoms = [n for n, t in self.topics.items() if t == ODOMETRY_TYPE]
            navs = [n for n, t in self.topics.items() if t == NAVDATA_TYPE]
            if odoms:
                self.motion_topic, why = _pick(odoms, PREFERRED_ODOMETRY_TOPICS, self.counts)
                self.picked['motion'] = f'{self.motion_topic} (auto: Odometry, {why})'
            elif navs:
                self.motion_topic, why = _pick(navs, PREFERRED_NAVDATA_TOPICS, self.counts)
                self.picked['motion'] = f'{self.motion_topic} (auto: Navdata, {why})'
            else:
                self.picked['motion'] = 'none (no Odometry or Navdata topic)'
        self.motion_type = self.topics.get(self.motion_topic)
        for role, note in self.picked.items():
            logger.info('%s: %s topic %s', self.path, role, note)

    # -- streams -----------------------------------------------------------------------------
    def _messages(self, topic):
        """Yield ``(index, bag time ns, message)`` of one topic, wrapping rosbags' errors."""
        self._check_open()
        reader = self._reader
        conns = [c for c in reader.connections if c.topic == topic]
        stream = reader.messages(connections=conns)
        index = 0
        while True:
            try:
                item = next(stream)
            except StopIteration:
                return
            except _LOW_ERRORS as err:
                msg = (f'{self.path}: truncated or corrupt bag while reading {topic} message '
                       f'{index}: {_one_line(err)}')
                raise RecordingError(msg) from err
            conn, t_bag, raw = item
            try:
                msg_obj = reader.deserialize(raw, conn.msgtype)
            except _LOW_ERRORS as err:
                msg = (f'{self.path}: cannot decode {topic} message {index} '
                       f'({conn.msgtype}): {_one_line(err)}')
                raise RecordingError(msg) from err
            yield index, t_bag, msg_obj
            index += 1

    def _require(self, topic, role):
        self._check_open()
        if topic is None:
            msg = f'{self.path}: no {role} topic in the bag; topics: {self._topic_list()}'
            raise RecordingError(msg)

    def images(self) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(t_ns, gray)`` per message of ``image_topic``; gray float32 (H, W) in [0, 1].

        Decoding is :func:`snet_ros.io.images.to_gray`; an unsupported encoding or a message that
        does not decode raises RecordingError naming the topic and message index.
        """
        self._require(self.image_topic, 'image')
        check = StrictlyIncreasing(self.path, self.image_topic)
        for index, t_bag, msg_obj in self._messages(self.image_topic):
            t_ns = _stamp_ns(msg_obj, t_bag)
            check(t_ns, f' at message {index}')
            try:
                gray = to_gray(msg_obj)
            except ImageFormatError as err:
                msg = (f'{self.path}: {self.image_topic} message {index}: unsupported or bad '
                       f'image: {_one_line(err)}')
                raise RecordingError(msg) from err
            yield t_ns, gray

    def poses(self) -> Iterator[Pose]:
        """Yield :class:`~snet_ros.io.motion.Pose` per message of ``motion_topic`` (ENU, m, rad).

        Odometry goes through :func:`snet_ros.io.motion.pose_from_odometry`; Navdata is
        integrated as the module doc says.
        """
        self._require(self.motion_topic, 'motion')
        check = StrictlyIncreasing(self.path, self.motion_topic)
        if self.motion_type == NAVDATA_TYPE:
            yield from self._navdata_poses(check)
            return
        for index, t_bag, msg_obj in self._messages(self.motion_topic):
            where = f' at {self.motion_topic} message {index}'
            t_ns = _stamp_ns(msg_obj, t_bag)
            check(t_ns, f' at message {index}')
            try:
                pose = pose_from_odometry(msg_obj)
            except StreamError as err:
                msg = f'{self.path}: unusable odometry{where}: {_one_line(err)}'
                raise RecordingError(msg) from err
            check_finite_pose(self.path, (pose.x, pose.y, pose.z, pose.yaw), where)
            yield Pose(t_ns, pose.x, pose.y, pose.z, pose.yaw)

    def _navdata_poses(self, check):
        x = y = 0.0
        last = None
        for index, t_bag, msg_obj in self._messages(self.motion_topic):
            where = f' at {self.motion_topic} message {index}'
            t_ns = _stamp_ns(msg_obj, t_bag)
            check(t_ns, f' at message {index}')
            raw = (float(msg_obj.rotZ), float(msg_obj.altd), float(msg_obj.vx),
                   float(msg_obj.vy))
            check_finite_pose(self.path, raw, where + ' (rotZ, altd, vx, vy)')
            yaw = math.radians(raw[0])
            c, s = math.cos(yaw), math.sin(yaw)
            vx_b, vy_b = raw[2] / 1000.0, raw[3] / 1000.0
            v_w = (c * vx_b - s * vy_b, s * vx_b + c * vy_b)
            if last is not None:
                dt = (t_ns - last[0]) / 1e9
                x += 0.5 * (last[1][0] + v_w[0]) * dt
                y += 0.5 * (last[1][1] + v_w[1]) * dt
            last = (t_ns, v_w)
            yield Pose(t_ns, x, y, raw[1] / 1000.0, float(wrap_angle(yaw)))


def _one_line(err):
    text = ' '.join(str(err).split()) or type(err).__name__
    return text if len(text) <= 300 else text[:297] + '...'
