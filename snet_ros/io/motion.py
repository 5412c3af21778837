# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Poses, motion between two poses, and a bounded pose track interpolated at image times.

Conventions follow REP 103: metres, radians, an ENU world frame (x east, y north, z up) and
``yaw`` about +z, counter-clockwise from +x. Only the 4 degrees of freedom of the paper's drone
(x, y, z, yaw) are kept; roll and pitch are dropped. Times are integer nanoseconds.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable
from dataclasses import dataclass
import math
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike

from .errors import MotionError, TimeOrderError

__all__ = ['Pose', 'wrap_angle', 'stamp_to_ns', 'yaw_from_quaternion', 'pose_from_odometry',
           'ned_to_enu', 'pose_from_ned', 'motion_delta', 'PoseTrack', 'MOTION_AXES']

MOTION_AXES = ('dx', 'dy', 'dz', 'dyaw')


@dataclass(frozen=True)
class Pose:
    """A 4-DoF pose at time ``t_ns``: position ``(x, y, z)`` in metres, ``yaw`` in radians."""

    t_ns: int
    x: float
    y: float
    z: float
    yaw: float


def wrap_angle(angle: ArrayLike) -> np.ndarray:
    """Wrap an angle (scalar or array, radians) into ``(-pi, pi]``."""
    return math.pi - np.mod(math.pi - np.asarray(angle, dtype=np.float64), 2.0 * math.pi)


def stamp_to_ns(stamp: Any) -> int:
    """Turn a ``builtin_interfaces/Time``-like ``stamp`` (``sec``, ``nanosec``) into int ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rotation about +z, radians in ``(-pi, pi]``) of the unit quaternion ``(x, y, z, w)``.

    ``yaw = atan2(2 (w z + x y), 1 - 2 (y^2 + z^2))``, the z angle of the z-y'-x'' (yaw,
    pitch, roll) decomposition. The quaternion need not be normalised.
    """
    n2 = x * x + y * y + z * z + w * w
    if n2 == 0.0:
        msg = 'yaw_from_quaternion: the quaternion (0, 0, 0, 0) has no orientation'
        raise MotionError(msg)
    yaw = math.atan2(2.0 * (w * z + x * y), n2 - 2.0 * (y * y + z * z))
    return float(wrap_angle(yaw))


def _finite(value, name, caller):
    value = float(value)
    if not math.isfinite(value):
        msg = f'{caller} ({name}): is {value}'
        raise MotionError(msg)
    return value


def pose_from_odometry(msg: Any) -> Pose:
    """Read a :class:`Pose` from a ``nav_msgs/Odometry``-like message (ENU world frame).

    Uses ``header.stamp.sec/nanosec``, ``pose.pose.position.{x,y,z}`` and
    ``pose.pose.orientation.{x,y,z,w}``.

    Raises
    ------
    MotionError
        If a position or orientation field is NaN or inf (the message names the field), or
        the quaternion is zero.
    """
    caller = 'pose_from_odometry'
    pos, ori = msg.pose.pose.position, msg.pose.pose.orientation
    xyz = [_finite(getattr(pos, a), f'pose.pose.position.{a}', caller) for a in 'xyz']
    q = [_finite(getattr(ori, a), f'pose.pose.orientation.{a}', caller) for a in 'xyzw']
    return Pose(stamp_to_ns(msg.header.stamp), *xyz, yaw_from_quaternion(*q))


def ned_to_enu(x: float, y: float, z: float, yaw: float
               ) -> tuple[float, float, float, float]:
    """Convert a NED position and heading to ENU: ``(y, x, -z, pi/2 - yaw)`` (yaw wrapped).

    NED yaw is measured clockwise from north; ENU yaw counter-clockwise from east. The body
    frame goes from FRD to FLU, so the heading of the body's forward axis is preserved.
    """
    return float(y), float(x), -float(z), float(wrap_angle(math.pi / 2.0 - float(yaw)))


def pose_from_ned(t_ns: int, x: float, y: float, z: float, yaw: float) -> Pose:
    """Return a :class:`Pose` (ENU) from a NED position and NED yaw; see :func:`ned_to_enu`."""
    caller = 'pose_from_ned'
    vals = [_finite(v, n, caller) for v, n in zip((x, y, z, yaw), ('x', 'y', 'z', 'yaw'))]
    return Pose(int(t_ns), *ned_to_enu(*vals))


def motion_delta(p0: Pose, p1: Pose, frame: str = 'world') -> np.ndarray:
    """Return the move from pose ``p0`` to pose ``p1``.

    Parameters
    ----------
    p0, p1 : Pose
    frame : {'world', 'body'}, default='world'
        ``'world'``: ``(dx, dy)`` in the world frame. ``'body'``: ``(dx, dy)`` rotated into
        the heading frame of ``p0`` (x forward, y left, z up; roll and pitch ignored)::

            dx_b =  cos(yaw0) dx + sin(yaw0) dy
            dy_b = -sin(yaw0) dx + cos(yaw0) dy

    Returns
    -------
    delta : ndarray of float64 of shape (4,)
        ``(dx, dy, dz, dyaw)`` with ``dyaw = wrap(yaw1 - yaw0)`` in ``(-pi, pi]``.
    """
    dx, dy, dz = p1.x - p0.x, p1.y - p0.y, p1.z - p0.z
    if frame == 'body':
        c, s = math.cos(p0.yaw), math.sin(p0.yaw)
        dx, dy = c * dx + s * dy, -s * dx + c * dy
    elif frame != 'world':
        msg = f"motion_delta (frame): expected 'world' or 'body', got {frame!r}"
        raise ValueError(msg)
    return np.array([dx, dy, dz, float(wrap_angle(p1.yaw - p0.yaw))])


class PoseTrack:
    """A bounded, time-ordered buffer of poses that answers "where was the robot at time t?".

    Poses and images arrive at different rates, so the pose at an image's stamp ``t`` is
    interpolated between the buffered poses ``a`` and ``b`` with ``a.t <= t <= b.t``::

        s = (t - a.t) / (b.t - a.t)
        position = a.pos + s (b.pos - a.pos)
        yaw = wrap(a.yaw + s wrap(b.yaw - a.yaw))      (the shortest arc)

    Parameters
    ----------
    max_len : int or None, default=2000
        Keep at most this many newest poses (``None``: unbounded, for offline use).
    max_gap_ns : int or None, default=500_000_000
        Refuse to interpolate (return None) when ``b.t - a.t`` exceeds this (a dropout).
    strict : bool, default=False
        Raise :class:`TimeOrderError` for a pose whose stamp is not after the last one;
        otherwise drop it and count it in ``n_dropped``.
    """

    def __init__(self, max_len: int | None = 2000, max_gap_ns: int | None = 500_000_000,
                 strict: bool = False) -> None:
        if max_len is not None and int(max_len) < 2:
            msg = f'PoseTrack (max_len): must be at least 2 or None, got {max_len!r}'
            raise ValueError(msg)
        self.max_len = None if max_len is None else int(max_len)
        self.max_gap_ns = None if max_gap_ns is None else int(max_gap_ns)
        self.strict = strict
        self.n_dropped = 0
        self._t = []
        self._poses = []

    @classmethod
    def from_poses(cls, poses: Iterable[Pose], max_gap_ns: int | None = 500_000_000,
                   strict: bool = False) -> Self:
        """Return an unbounded track holding ``poses`` (an iterable of :class:`Pose`)."""
        track = cls(max_len=None, max_gap_ns=max_gap_ns, strict=strict)
        for pose in poses:
            track.add(pose)
        return track

    def _first(self):
        # poses beyond max_len stay in the lists until the next chunked trim
        if self.max_len is not None and len(self._t) > self.max_len:
            return len(self._t) - self.max_len
        return 0

    def __len__(self) -> int:
        return len(self._t) - self._first()

    @property
    def span_ns(self) -> tuple[int, int] | None:
        """``(t_first, t_last)`` of the buffered poses, or None when empty."""
        return (self._t[self._first()], self._t[-1]) if self._t else None

    def add(self, pose: Pose) -> bool:
        """Append ``pose``; return False (or raise when ``strict``) if its time is not newer."""
        t = int(pose.t_ns)
        if self._t and t <= self._t[-1]:
            self.n_dropped += 1
            if self.strict:
                kind = 'repeats' if t == self._t[-1] else 'goes back from'
                msg = f'PoseTrack.add: pose time {t} ns {kind} the last pose time {self._t[-1]} ns'
                raise TimeOrderError(msg)
            return False
        self._t.append(t)
        self._poses.append(pose)
        if self.max_len is not None and len(self._t) > 2 * self.max_len:
            # trim in chunks so that adding stays amortised O(1)
            del self._t[:-self.max_len]
            del self._poses[:-self.max_len]
        return True

    def discard_before(self, t_ns: int) -> None:
        """Forget poses not needed to interpolate at times ``>= t_ns``."""
        i = bisect.bisect_right(self._t, int(t_ns)) - 1
        if i > 0:
            del self._t[:i]
            del self._poses[:i]

    def at(self, t_ns: int) -> Pose | None:
        """Return the pose interpolated at ``t_ns``, or None if out of range or across a gap."""
        t = int(t_ns)
        times = self._t
        lo = self._first()
        if not times or t < times[lo] or t > times[-1]:
            return None
        j = bisect.bisect_left(times, t, lo)
        if times[j] == t:
            return self._poses[j]
        a, b = self._poses[j - 1], self._poses[j]
        if self.max_gap_ns is not None and b.t_ns - a.t_ns > self.max_gap_ns:
            return None
        s = (t - a.t_ns) / (b.t_ns - a.t_ns)
        yaw = float(wrap_angle(a.yaw + s * float(wrap_angle(b.yaw - a.yaw))))
        return Pose(t, a.x + s * (b.x - a.x), a.y + s * (b.y - a.y), a.z + s * (b.z - a.z), yaw)
