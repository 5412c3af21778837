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


REGIONS = ('sky', 'vegetation', 'ground')
#: Elevation (degrees) above which a retina row counts as sky, not treeline: the sim's
#: treeline silhouette spans 3-14 degrees (:func:`snet_ros.sim.forward_camera.make_panorama`).
TREELINE_TOP_DEG = 10.0


def retina_regions(geometry, retina_shape=(15, 15), treeline_top_deg=TREELINE_TOP_DEG):
    """Label each retina pixel sky (0), vegetation (1) or ground (2) by its row's elevation.

    A retina row's elevation is that of the camera ray through the centre of the frame rows it
    averages (area reduction of ``geometry.shape`` to ``retina_shape``): ground below
    :data:`~snet_ros.sim.forward_camera.FAR_FIELD_EL_DEG`, vegetation up to
    ``treeline_top_deg``, sky above.

    Returns
    -------
    labels : ndarray of int64 of shape retina_shape
    elevation_deg : ndarray of shape (retina_shape[0],)
    """
    from snet_ros.sim.forward_camera import FAR_FIELD_EL_DEG
    rows, cols = (int(v) for v in retina_shape)
    h = geometry.shape[0]
    v = (np.arange(rows) + 0.5) * h / rows - 0.5          # frame row of each retina row centre
    angle_below_axis = np.degrees(np.arctan((v - geometry.cy) / geometry.fy))
    el = -geometry.pitch_deg - angle_below_axis
    label = np.where(el < FAR_FIELD_EL_DEG, 2, np.where(el < treeline_top_deg, 1, 0))
    return np.repeat(label[:, None], cols, axis=1).astype(np.int64), el


def rf_layout_stats(S, retina_shape, regions, pixel_aspect=1.0):
    """Shape and size of each RF of ``S`` and their summary by image region.

    Each retina pixel belongs to its strongest RF (:func:`snet_ros.viz.maps.rf_argmax_labels`,
    the partition the RF maps show). For an RF with pixel set ``A``: ``area = |A|``; its spread
    ``sx, sy`` is the standard deviation of its pixels' columns and rows, each pixel counted as
    a unit square (``var + 1/12``), and its aspect ratio ``sx / sy`` (> 1: wider than high);
    ``aspect_view = aspect * pixel_aspect`` is the same in view angle when a retina pixel spans
    ``pixel_aspect`` times more angle across than down. Its region is the region most of its
    pixels are in.

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    retina_shape : tuple of int
    regions : ndarray of int of shape retina_shape
        Region label of each pixel, indices into :data:`REGIONS`.
    pixel_aspect : float, default=1.0

    Returns
    -------
    stats : dict
        ``rfs``: per non-empty RF ``area``, ``sx``, ``sy``, ``aspect``, ``aspect_view``,
        ``region``; ``median_aspect``, ``median_aspect_view``, ``share_wider`` (share of RFs
        with ``aspect > 1``), ``share_wider_view``; ``regions``: per region name
        ``n_pixels``, ``n_rfs`` (RFs assigned to it), ``rfs_per_100px``, ``covering_area``
        (mean over the region's pixels of the area of the RF each belongs to: the typical RF
        size there) and ``mean_rf_area`` (mean area of the RFs assigned to it, NaN if none).
    """
    from snet_ros.viz.maps import rf_argmax_labels
    shape = tuple(int(v) for v in retina_shape)
    regions = np.asarray(regions)
    if regions.shape != shape:
        msg = f'rf_layout_stats (regions): expected shape {shape}, got {regions.shape}'
        raise ValueError(msg)
    labels = rf_argmax_labels(S, shape)
    rows, cols = np.indices(shape)
    area_of = np.zeros(shape)
    rfs = []
    for k in np.unique(labels[labels >= 0]):
        mask = labels == k
        area = int(mask.sum())
        sx = math.sqrt(cols[mask].var() + 1 / 12)
        sy = math.sqrt(rows[mask].var() + 1 / 12)
        region = int(np.bincount(regions[mask], minlength=len(REGIONS)).argmax())
        area_of[mask] = area
        rfs.append({'id': int(k), 'area': area, 'sx': sx, 'sy': sy, 'aspect': sx / sy,
                    'aspect_view': sx / sy * pixel_aspect, 'region': REGIONS[region]})
    out = {'rfs': rfs,
           'median_aspect': float(np.median([r['aspect'] for r in rfs])),
           'median_aspect_view': float(np.median([r['aspect_view'] for r in rfs])),
           'share_wider': float(np.mean([r['aspect'] > 1 for r in rfs])),
           'share_wider_view': float(np.mean([r['aspect_view'] > 1 for r in rfs])),
           'regions': {}}
    for i, name in enumerate(REGIONS):
        in_region = (regions == i) & (labels >= 0)
        assigned = [r['area'] for r in rfs if r['region'] == name]
        n_px = int((regions == i).sum())
        out['regions'][name] = {
            'n_pixels': n_px, 'n_rfs': len(assigned),
            'rfs_per_100px': 100.0 * len(assigned) / n_px if n_px else math.nan,
            'covering_area': float(area_of[in_region].mean()) if in_region.any() else math.nan,
            'mean_rf_area': float(np.mean(assigned)) if assigned else math.nan}
    return out


def rf_layout(recording, sizes=(9, 16), seeds=(0, 1, 2, 3, 4), init='correlation',
              n_motors=9, dt_s=0.5, treeline_top_deg=TREELINE_TOP_DEG, regions=True):
    """Fit SNet on a forward recording as replay does and measure its RF layout (IV-G).

    Per seed: the triplets at the paper's defaults (:func:`snet_ros.experiments.drone.
    load_triplets`), replay's time-block split (:func:`snet_ros.core.splits.split_blocks`),
    an :class:`~snet_ros.core.model.SNet` per size fitted on the training blocks with the
    validation blocks for early stopping (``init``: SNet's default ``'correlation'`` start as
    replay uses, or the paper's ``'partition'``), then :func:`rf_layout_stats` with the
    regions of :func:`retina_regions` from the bag's camera geometry. With ``regions=False``
    (a recording without camera geometry, e.g. a down-looking one, as a control for the
    aspect ratios) every pixel is in one region and only the RF shapes are summarised.

    Returns
    -------
    result : dict
        ``settings`` and, per size, ``runs`` (the stats of each seed, without the per-RF list)
        and means over seeds of ``median_aspect``, ``median_aspect_view``, ``share_wider`` and,
        per region, ``covering_area``, ``rfs_per_100px``, ``mean_rf_area`` (NaN-skipping).
    """
    from snet_ros.core.model import SNet
    from snet_ros.core.splits import split_blocks

    from .drone import load_triplets
    trip, info = load_triplets(recording, dt_s=dt_s)
    shape = tuple(int(v) for v in trip.retina_shape)
    if regions:
        geo = geometry_from_recording(recording)
        labels, el = retina_regions(geo, shape, treeline_top_deg)
        frame_shape = geo.shape
    else:
        from snet_ros.io.recordings import open_recording
        with open_recording(recording) as rec:
            frame_shape = next(iter(rec.images()))[1].shape
        labels, el = np.zeros(shape, dtype=np.int64), np.full(shape[0], np.nan)
    pixel_aspect = (frame_shape[1] / shape[1]) / (frame_shape[0] / shape[0])
    result = {'settings': {'recording': str(recording), 'n_triplets': len(trip),
                           'n_actions': int(trip.n_actions), 'seeds': list(seeds),
                           'init': init, 'n_motors': int(n_motors), 'pixel_aspect': pixel_aspect,
                           'row_elevation_deg': [float(v) for v in el], **info},
              'sizes': {}}
    for ns in sizes:
        runs = []
        for seed in seeds:
            split = split_blocks(len(trip), random_state=int(seed))
            train, val = trip.subset(split.train), trip.subset(split.val)
            model = SNet(int(ns), int(n_motors), n_actions=int(trip.n_actions),
                         retina_shape=shape, init=init, random_state=int(seed))
            model.fit(*train.as_fit_args(), validation=val.as_fit_args() if len(val) else None)
            stats = rf_layout_stats(model.S_, shape, labels, pixel_aspect)
            stats['test_rmse'] = float(model.rmse(*trip.subset(split.test).as_fit_args()))
            runs.append(stats)
        summary = {key: float(np.mean([r[key] for r in runs]))
                   for key in ('median_aspect', 'median_aspect_view', 'share_wider',
                               'share_wider_view', 'test_rmse')}
        summary['regions'] = {
            name: {key: float(np.nanmean([r['regions'][name][key] for r in runs]))
                   for key in ('covering_area', 'rfs_per_100px', 'mean_rf_area')}
            for name in REGIONS} if regions else {}
        result['sizes'][int(ns)] = {'runs': [{k: v for k, v in r.items() if k != 'rfs'}
                                             for r in runs], **summary}
    return result


def main(args=None):
    """Print the oracle and RF layout of a bag: ``python -m snet_ros.experiments.forward``."""
    import argparse
    default = Path(__file__).resolve().parents[2] / 'bags' / 'ardrone_forward.bag'
    parser = argparse.ArgumentParser(prog='python -m snet_ros.experiments.forward',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('recording', nargs='?', type=Path, default=default)
    parser.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2, 3, 4])
    parser.add_argument('--init', choices=('correlation', 'partition'), default='correlation')
    parser.add_argument('--no-regions', action='store_true',
                        help='RF shapes only (a recording without camera geometry)')
    opts = parser.parse_args(args)
    if not opts.no_regions:
        res = oracle_rmse(opts.recording)
        print(f"{opts.recording.name}: {res['n_pairs']} pairs, RMSE oracle "
              f"{res['oracle']:.4f}, identity {res['identity']:.4f} "
              f"({res['oracle'] / res['identity']:.2f}x)")
    lay = rf_layout(opts.recording, seeds=tuple(opts.seeds), init=opts.init,
                    regions=not opts.no_regions)
    if not opts.no_regions:
        el = ', '.join(f'{v:.1f}' for v in lay['settings']['row_elevation_deg'])
        print(f'retina row elevations (deg): {el}')
    print(f"pixel aspect {lay['settings']['pixel_aspect']:.2f}; init {opts.init}, "
          f'seeds {opts.seeds}')
    for ns, e in lay['sizes'].items():
        print(f"SNet {ns}: test RMSE {e['test_rmse']:.4f}; median aspect {e['median_aspect']:.2f}"
              f" (view {e['median_aspect_view']:.2f}); wider than high {e['share_wider']:.0%}"
              f" (view {e['share_wider_view']:.0%})")
        for name, r in e['regions'].items():
            print(f"  {name:10s} covering RF area {r['covering_area']:5.1f} px, "
                  f"{r['rfs_per_100px']:4.1f} RFs per 100 px, mean RF area "
                  f"{r['mean_rf_area']:5.1f} px")
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
