# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""4-DoF poses from a MAVLink stream (pymavlink), without ROS.

``ATTITUDE`` gives the yaw; ``LOCAL_POSITION_NED`` (preferred once seen) or
``GLOBAL_POSITION_INT`` the position. Positions and yaw are NED (x north, y east, z down, yaw
clockwise from north) and become ENU :class:`~snet_ros.io.motion.Pose` s with
:func:`~snet_ros.io.motion.pose_from_ned`. ``GLOBAL_POSITION_INT`` is turned into a local
north/east offset from the first fix (equirectangular, fine over a few km) and
``relative_alt`` as the height.

Times: MAVLink stamps are ``time_boot_ms`` of the autopilot. With ``time_base='boot'`` a pose's
time is ``time_boot_ms + offset_s`` (for streams whose images are stamped on the same clock);
with ``'receipt'`` the offset is the receiving clock minus ``time_boot_ms`` of the first message,
re-estimated when ``time_boot_ms`` goes back (an autopilot reboot).
"""

from __future__ import annotations

from collections.abc import Callable
import logging
import math
import threading
from typing import Any, Self

from .errors import MotionError
from .motion import Pose, pose_from_ned

__all__ = ['MavlinkPoseReader', 'MAVLINK_TYPES']

_logger = logging.getLogger(__name__)
MAVLINK_TYPES = ['ATTITUDE', 'LOCAL_POSITION_NED', 'GLOBAL_POSITION_INT']
_EARTH_RADIUS_M = 6378137.0


class MavlinkPoseReader:
    """Read poses from ``url`` in a background thread and hand each to ``on_pose(pose)``.

    Parameters
    ----------
    url : str
        A pymavlink connection string, e.g. ``'udpin:127.0.0.1:14550'``.
    on_pose : callable
        Called (in the reader thread) with each :class:`~snet_ros.io.motion.Pose`.
    now_ns : callable
        The receiving clock in nanoseconds (for ``time_base='receipt'``).
    time_base : {'receipt', 'boot'}, default='receipt'
    offset_s : float, default=0.0
        Added to ``time_boot_ms`` with ``time_base='boot'``.

    Attributes
    ----------
    counts : dict
        Messages read per type, plus ``bad`` (NaN/inf values) and ``no_yaw`` (positions
        before any ATTITUDE).
    """

    def __init__(self, url: str, on_pose: Callable[[Pose], object], now_ns: Callable[[], int],
                 time_base: str = 'receipt', offset_s: float = 0.0) -> None:
        from pymavlink import mavutil

        self.url = url
        self.on_pose = on_pose
        self.now_ns = now_ns
        self.time_base = time_base
        self.offset_ns = int(round(float(offset_s) * 1e9))
        self.counts = dict.fromkeys(MAVLINK_TYPES, 0)
        self.counts.update(bad=0, no_yaw=0)
        self._conn = mavutil.mavlink_connection(url, source_system=255)
        self._yaw = None
        self._have_local = False
        self._origin = None
        self._last_boot_ms = None
        self._receipt_offset = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='mavlink', daemon=True)

    def start(self) -> Self:
        """Start the reader thread."""
        self._thread.start()
        return self

    def stop(self, timeout: float = 1.0) -> None:
        """Stop the thread and close the connection."""
        self._stop.set()
        self._thread.join(timeout)
        try:
            self._conn.close()
        except Exception:  # noqa: BLE001 -- closing a dead socket must not raise on shutdown
            pass

    def _time_ns(self, boot_ms):
        boot_ns = int(boot_ms) * 1_000_000
        if self.time_base == 'boot':
            return boot_ns + self.offset_ns
        if self._receipt_offset is None or (self._last_boot_ms is not None
                                            and boot_ms < self._last_boot_ms):
            self._receipt_offset = int(self.now_ns()) - boot_ns
        self._last_boot_ms = boot_ms
        return boot_ns + self._receipt_offset

    def _run(self):
        while not self._stop.is_set():
            try:
                msg = self._conn.recv_match(type=MAVLINK_TYPES, blocking=True, timeout=0.2)
            except Exception as err:  # noqa: BLE001 -- a socket error must not kill the node
                _logger.warning('MAVLink %s: %s', self.url, err)
                self._stop.wait(0.5)
                continue
            if msg is None:
                continue
            try:
                pose = self.handle(msg)
            except MotionError as err:
                self.counts['bad'] += 1
                _logger.debug('MAVLink: dropping %s: %s', msg.get_type(), err)
                continue
            if pose is not None:
                self.on_pose(pose)

    def handle(self, msg: Any) -> Pose | None:
        """Update the state from one message; return a Pose or None."""
        kind = msg.get_type()
        if kind not in self.counts:
            return None
        self.counts[kind] += 1
        if kind == 'ATTITUDE':
            if not math.isfinite(msg.yaw):
                raise MotionError(f'ATTITUDE (yaw): is {msg.yaw}')
            self._yaw = float(msg.yaw)
            return None
        if kind == 'LOCAL_POSITION_NED':
            self._have_local = True
            north, east, down = msg.x, msg.y, msg.z
        else:
            if self._have_local:
                return None
            lat, lon = msg.lat * 1e-7, msg.lon * 1e-7
            if self._origin is None:
                self._origin = (lat, lon)
            lat0, lon0 = self._origin
            north = math.radians(lat - lat0) * _EARTH_RADIUS_M
            east = math.radians(lon - lon0) * _EARTH_RADIUS_M * math.cos(math.radians(lat0))
            down = -msg.relative_alt * 1e-3
            if self._yaw is None and msg.hdg != 65535:
                self._yaw = math.radians(msg.hdg * 0.01)
        if self._yaw is None:
            self.counts['no_yaw'] += 1
            return None
        return pose_from_ned(self._time_ns(msg.time_boot_ms), north, east, down, self._yaw)
