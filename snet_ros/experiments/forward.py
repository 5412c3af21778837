# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Forward-looking flights (paper IV-G): the camera geometry of a bag, and the oracle on it.

A forward sample bag (:func:`snet_ros.tools.make_sample_bags.write_forward_bag`) carries the
camera's intrinsics on ``/ardrone/front/camera_info`` and its mount (the pitch) on
``/tf_static``; with the poses the recording reader integrates from Navdata, that is all the
geometric oracle (:meth:`snet_ros.sim.forward_camera.ForwardGeometry.oracle_warp`) needs.
"""

import math
from pathlib import Path

import numpy as np

from snet_ros.sim.forward_camera import ForwardGeometry

__all__ = ['geometry_from_recording', 'oracle_rmse']


def _rotation(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def geometry_from_recording(path, info_topic='/ardrone/front/camera_info',
                            tf_topic='/tf_static'):
    """Read the forward camera's geometry from a bag's ``CameraInfo`` and static transform.

    Parameters
    ----------
    path : str or os.PathLike
        A ROS 1 or ROS 2 bag.
    info_topic, tf_topic : str
        The first ``sensor_msgs/CameraInfo`` gives ``K`` and the image size; the first
        transform on ``tf_topic`` whose child is the camera info's frame gives the rotation
        from the optical frame to the body, whose optical axis ``(cos p, 0, -sin p)`` gives
        the downward pitch ``p``.

    Returns
    -------
    geometry : ForwardGeometry

    Raises
    ------
    ValueError
        If a topic is missing, or the mount is not a pure pitch of a forward camera.
    """
    from rosbags.highlevel import AnyReader
    path = Path(path)
    with AnyReader([path]) as reader:
        conns = {c.topic: c for c in reader.connections}
        for topic in (info_topic, tf_topic):
            if topic not in conns:
                msg = f'{path}: no {topic} topic (needed for the forward camera geometry)'
                raise ValueError(msg)
        _, _, raw = next(reader.messages(connections=[conns[info_topic]]))
        info = reader.deserialize(raw, conns[info_topic].msgtype)
        K = np.asarray(getattr(info, 'K', getattr(info, 'k', None)), dtype=np.float64)
        frame = info.header.frame_id
        rot = None
        for _, _, raw in reader.messages(connections=[conns[tf_topic]]):
            for tf in reader.deserialize(raw, conns[tf_topic].msgtype).transforms:
                if tf.child_frame_id == frame:
                    r = tf.transform.rotation
                    rot = _rotation((r.x, r.y, r.z, r.w))
                    break
            if rot is not None:
                break
    if rot is None:
        msg = f'{path}: {tf_topic} has no transform to the camera frame {frame!r}'
        raise ValueError(msg)
    pitch = math.degrees(math.atan2(-rot[2, 2], rot[0, 2]))
    geo = ForwardGeometry((int(info.height), int(info.width)), pitch_deg=pitch,
                          intrinsics=(K[0], K[4], K[2], K[5]))
    if not np.allclose(geo.body_from_optical, rot, atol=1e-6):
        msg = f'{path}: the camera mount is not a pure downward pitch of a forward camera'
        raise ValueError(msg)
    return geo


def oracle_rmse(path, dt_s=0.5, retina_shape=(15, 15)):
    """RMSE of the oracle warp and of identity on a forward bag's frame pairs ``dt_s`` apart.

    Frames are paired as replay pairs them (each pair's ``i1`` starts the next pair); poses
    are the recording's (integrated Navdata), interpolated at the frame stamps; both
    predictions and targets are reduced to the retina by area averaging.

    Returns
    -------
    result : dict
        ``oracle``, ``identity`` (RMSE over all pairs and retina pixels), ``n_pairs``.
    """
    from snet_ros.io.images import to_retina
    from snet_ros.io.recordings import open_recording
    geo = geometry_from_recording(path)
    with open_recording(path) as rec:
        frames = [(t, np.asarray(g, dtype=np.float64)) for t, g in rec.images()]
        poses = np.array([[p.t_ns, p.x, p.y, p.z, p.yaw] for p in rec.poses()])
    t_pose = poses[:, 0]
    yaw = np.unwrap(poses[:, 4])

    def pose_at(t_ns):
        return [np.interp(t_ns, t_pose, poses[:, k]) for k in (1, 2, 3)] + \
            [np.interp(t_ns, t_pose, yaw)]

    err_o, err_i = [], []
    k = 0
    while True:
        t0 = frames[k][0]
        j = next((j for j in range(k + 1, len(frames))
                  if frames[j][0] - t0 >= (dt_s - 0.01) * 1e9), None)
        if j is None:
            break
        pred, _ = geo.oracle_warp(frames[k][1], pose_at(t0), pose_at(frames[j][0]))
        r1 = to_retina(frames[j][1], retina_shape)
        err_o.append(np.mean((to_retina(pred, retina_shape) - r1) ** 2))
        err_i.append(np.mean((to_retina(frames[k][1], retina_shape) - r1) ** 2))
        k = j
    return {'oracle': float(np.sqrt(np.mean(err_o))), 'identity': float(np.sqrt(np.mean(err_i))),
            'n_pairs': len(err_o)}
