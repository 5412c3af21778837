# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The flight path of a recording (paper Fig. 13), for the report's drone section.

The poses come from the recording's reader exactly as the drone experiment reads them
(:func:`snet_ros.io.recordings.open_recording`), in its world frame (REP 103: x east, y north,
yaw counter-clockwise from +x).
"""

import numpy as np

__all__ = ['flight_track']


def flight_track(recording, max_points=2000):
    """Read the x/y track and yaw of a recording, thinned to at most ``max_points`` poses.

    Parameters
    ----------
    recording : str or PathLike
        A bag, CSV log or pose folder (anything :func:`open_recording` reads).
    max_points : int, default=2000
        Poses kept, evenly spaced in index (first and last always kept), so the report stays
        small however long the flight.

    Returns
    -------
    dict
        ``t_s`` (seconds since the first pose), ``x``, ``y`` (m), ``yaw`` (rad), as lists;
        ``n_poses`` (before thinning), ``duration_s`` and ``frame``.

    Raises
    ------
    ValueError
        If the recording cannot be read or holds fewer than 2 poses.
    """
    from snet_ros.io.errors import StreamError
    from snet_ros.io.recordings import RecordingError, open_recording
    if not isinstance(max_points, (int, np.integer)) or max_points < 2:
        msg = f'flight_track (max_points): expected an int >= 2, got {max_points!r}'
        raise ValueError(msg)
    try:
        with open_recording(recording) as rec:
            poses = list(rec.poses())
    except (RecordingError, StreamError) as err:
        msg = f'flight_track: cannot read the poses of {recording}: {err}'
        raise ValueError(msg) from err
    if len(poses) < 2:
        msg = f'flight_track: {recording} holds {len(poses)} poses, a path needs 2'
        raise ValueError(msg)
    idx = np.unique(np.linspace(0, len(poses) - 1, min(len(poses), int(max_points)))
                    .round().astype(np.int64))
    t0 = poses[0].t_ns
    sel = [poses[i] for i in idx]
    return {'t_s': [round((p.t_ns - t0) * 1e-9, 3) for p in sel],
            'x': [round(float(p.x), 3) for p in sel], 'y': [round(float(p.y), 3) for p in sel],
            'yaw': [round(float(p.yaw), 4) for p in sel], 'n_poses': len(poses),
            'duration_s': (poses[-1].t_ns - t0) * 1e-9,
            'frame': 'world (REP 103: x east, y north, yaw counter-clockwise from +x)'}
