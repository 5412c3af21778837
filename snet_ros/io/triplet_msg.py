# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""One sensorimotor triplet as one standard ``sensor_msgs/Image`` (the ``snet/triplets`` topic).

Encoding
--------
A ``32FC1`` image (little-endian, ``step = 4 * width``) of height 3 and width
``W = max(Ns, 9)``, with ``Ns = retina_h * retina_w``:

=====  =====================================================================================
row    content (float32)
=====  =====================================================================================
0      ``i0``, the retina before the move, row-major, in [0, 1]; zero-padded to ``W``
1      ``i1``, the retina after the move, same layout
2      ``[action, dx, dy, dz, dyaw, retina_h, retina_w, n_actions, dt_s, 0, ...]``
=====  =====================================================================================

``action`` is the action id (exact in float32 below 2**24), ``(dx, dy, dz, dyaw)`` the
continuous move behind it (metres and radians, REP 103 frames; the collector's ``frame``
parameter says world or body), ``n_actions`` the collector's number of action ids when it sent
the triplet, and ``dt_s`` the time between ``i0`` and ``i1``. ``header.stamp`` is the time of
``i1`` and ``header.frame_id`` the camera frame. Only standard message types are used, so any
ROS 2 tool (``ros2 topic echo``, rosbag2, rviz as an image) can carry and show it.

The functions take and return plain values: :func:`encode_fields` gives the ``Image`` fields as
a dict (no ROS import), :func:`decode` reads any ``Image``-like object.
"""

from __future__ import annotations

import array
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

__all__ = ['TripletMsgError', 'DecodedTriplet', 'encode_fields', 'encode', 'decode',
           'META_LEN']

META_LEN = 9
ENCODING = '32FC1'


class TripletMsgError(ValueError):
    """An ``Image`` on ``snet/triplets`` does not follow the triplet encoding."""


class DecodedTriplet(NamedTuple):
    """The content of one triplet message.

    Attributes
    ----------
    i0, i1 : ndarray of float64 of shape (Ns,)
    action : int
    motion : ndarray of float64 of shape (4,)
        ``(dx, dy, dz, dyaw)``.
    retina_shape : tuple of int
    n_actions : int
    dt_s : float
    stamp_ns : int
        ``header.stamp`` (time of ``i1``).
    frame_id : str
    """

    i0: np.ndarray
    i1: np.ndarray
    action: int
    motion: np.ndarray
    retina_shape: tuple
    n_actions: int
    dt_s: float
    stamp_ns: int
    frame_id: str


def encode_fields(i0: ArrayLike, i1: ArrayLike, action: int, motion: ArrayLike,
                  retina_shape: tuple[int, int], n_actions: int, dt_s: float) -> dict[str, Any]:
    """Encode a triplet as the fields of a ``sensor_msgs/msg/Image``.

    The fields are ``height``, ``width``, ``encoding``, ``is_bigendian``, ``step`` and ``data``.

    Parameters
    ----------
    i0, i1 : array-like of shape (Ns,)
    action : int
    motion : array-like of shape (4,)
    retina_shape : tuple of int
    n_actions : int
    dt_s : float

    Returns
    -------
    dict
        ``Image(header=..., **encode_fields(...))`` builds the message.
    """
    h, w = (int(v) for v in retina_shape)
    ns = h * w
    i0 = np.asarray(i0, dtype=np.float32).reshape(-1)
    i1 = np.asarray(i1, dtype=np.float32).reshape(-1)
    motion = np.asarray(motion, dtype=np.float64).reshape(-1)
    if i0.size != ns or i1.size != ns:
        msg = (f'triplet_msg.encode (i0, i1): expected {ns} pixels for retina {h}x{w}, got '
               f'{i0.size} and {i1.size}')
        raise TripletMsgError(msg)
    if motion.size != 4:
        msg = f'triplet_msg.encode (motion): expected 4 values, got {motion.size}'
        raise TripletMsgError(msg)
    if not 0 <= int(action) < 2 ** 24:
        msg = f'triplet_msg.encode (action): expected an id in [0, 2**24), got {action!r}'
        raise TripletMsgError(msg)
    width = max(ns, META_LEN)
    rows = np.zeros((3, width), dtype='<f4')
    rows[0, :ns] = i0
    rows[1, :ns] = i1
    rows[2, :META_LEN] = [int(action), *motion, h, w, int(n_actions), float(dt_s)]
    return {'height': 3, 'width': width, 'encoding': ENCODING, 'is_bigendian': 0,
            'step': 4 * width, 'data': rows.tobytes()}


def encode(header: Any, i0: ArrayLike, i1: ArrayLike, action: int, motion: ArrayLike,
           retina_shape: tuple[int, int], n_actions: int, dt_s: float) -> Any:
    """Return a ``sensor_msgs/msg/Image`` holding the triplet (imports ``sensor_msgs``)."""
    from sensor_msgs.msg import Image

    return Image(header=header, **encode_fields(i0, i1, action, motion, retina_shape,
                                                n_actions, dt_s))


def _buffer(data):
    if isinstance(data, (bytes, bytearray, memoryview, array.array)):
        return np.frombuffer(data, dtype=np.uint8)
    return np.asarray(data, dtype=np.uint8).reshape(-1)


def decode(msg: Any) -> DecodedTriplet:
    """Read a triplet message (any object with the ``Image`` fields and a ``header``).

    Returns
    -------
    DecodedTriplet

    Raises
    ------
    TripletMsgError
        If the encoding, size, step, data length or metadata row is not as documented; the
        message says which.
    """
    enc, height, width, step = str(msg.encoding), int(msg.height), int(msg.width), int(msg.step)
    if enc != ENCODING or height != 3:
        msg_ = (f'triplet_msg.decode: expected a {ENCODING} image of height 3, got {enc} of '
                f'height {height}')
        raise TripletMsgError(msg_)
    if width < META_LEN or step != 4 * width:
        msg_ = (f'triplet_msg.decode: expected width >= {META_LEN} and step = 4 * width, got '
                f'width {width} and step {step}')
        raise TripletMsgError(msg_)
    buf = _buffer(msg.data)
    if buf.size != 3 * step:
        msg_ = f'triplet_msg.decode: expected {3 * step} bytes of data, got {buf.size}'
        raise TripletMsgError(msg_)
    dtype = '>f4' if getattr(msg, 'is_bigendian', 0) else '<f4'
    rows = np.frombuffer(buf, dtype=dtype).reshape(3, width).astype(np.float64)
    meta = rows[2, :META_LEN]
    if not np.all(np.isfinite(rows)):
        msg_ = 'triplet_msg.decode: the triplet has NaN or infinite values'
        raise TripletMsgError(msg_)
    action, h, w, n_actions = (int(round(v)) for v in meta[[0, 5, 6, 7]])
    if h < 1 or w < 1 or h * w > width or action < 0:
        msg_ = (f'triplet_msg.decode: bad metadata (action {action}, retina {h}x{w} for '
                f'width {width})')
        raise TripletMsgError(msg_)
    ns = h * w
    stamp = msg.header.stamp
    return DecodedTriplet(rows[0, :ns].copy(), rows[1, :ns].copy(), action, meta[1:5].copy(),
                          (h, w), n_actions, float(meta[8]),
                          int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec),
                          str(msg.header.frame_id))
