# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Exafference detection on simulated flights with an external object (issue 11, part 3).

A flight with the sim's external object (a bright square crossing the image, visible 3 s,
hidden 3 s) is turned into triplets at the paper's defaults; a triplet is *exafferent* when the
object is visible in its ``i0`` or its ``i1``. An :class:`~snet_ros.core.model.SNet` is fitted
on the training blocks of a time-block split (they include object frames, as a learner on the
robot would see them), and every test triplet whose action the model has seen is scored two
ways:

* the learner's score (:class:`snet_ros.core.ExafferenceScorer`, the learner node's):
  ``s = rmse(i1 - i1') / L`` with ``i1'`` the SNet prediction and ``L`` the running
  self-caused level: it starts at the validation RMSE, and each frame with ``s < threshold``
  updates ``L <- (1 - alpha) L + alpha rmse``;
* frame differencing, which needs no learning: ``rmse(i1 - i0)``.

The ROC AUC of each (:func:`roc_auc`) says how well it ranks exafferent triplets above the
others.
"""

import math

import numpy as np

__all__ = ['down_object_flight', 'exafference_auc', 'forward_object_flight', 'learner_scores',
           'roc_auc']


def roc_auc(scores, labels):
    """Area under the ROC curve: P(score of a positive > score of a negative), ties count 1/2.

    Computed from the ranks (Mann-Whitney U): ``(R_pos - n_pos (n_pos + 1) / 2) / (n_pos
    n_neg)`` with ``R_pos`` the sum of the positives' mid-ranks.

    Parameters
    ----------
    scores : array-like of shape (n,)
    labels : array-like of bool of shape (n,)

    Returns
    -------
    auc : float
        In [0, 1].

    Raises
    ------
    ValueError
        If the shapes differ, a score is not finite, or one class is empty.
    """
    s = np.asarray(scores, dtype=np.float64).reshape(-1)
    y = np.asarray(labels).reshape(-1).astype(bool)
    if s.shape != y.shape:
        msg = f'roc_auc: {s.size} scores but {y.size} labels'
        raise ValueError(msg)
    if not np.all(np.isfinite(s)):
        msg = 'roc_auc (scores): contains NaN or inf'
        raise ValueError(msg)
    n_pos, n_neg = int(y.sum()), int((~y).sum())
    if n_pos == 0 or n_neg == 0:
        msg = f'roc_auc (labels): need both classes, got {n_pos} positive and {n_neg} negative'
        raise ValueError(msg)
    order = np.argsort(s, kind='mergesort')
    sorted_s = s[order]
    ranks = np.empty(s.size)
    # mid-ranks of tied runs
    starts = np.r_[0, np.flatnonzero(np.diff(sorted_s)) + 1]
    ends = np.r_[starts[1:], s.size]
    for a, b in zip(starts, ends):
        ranks[order[a:b]] = (a + b + 1) / 2.0
    return float((ranks[y].sum() - n_pos * (n_pos + 1) / 2.0) / (n_pos * n_neg))


def learner_scores(residuals, level0, alpha=0.05, threshold=3.0):
    """Score residuals in time order as the learner does (``core.ExafferenceScorer``).

    Parameters
    ----------
    residuals : array-like of shape (n, Ns)
        ``i1 - i1'`` of each frame, in time order.
    level0 : float
        Starting level ``L`` (the validation RMSE); ``<= 0`` starts at the first frame's RMSE.
    alpha, threshold : float, default=0.05, 3.0
        The learner's ``exafference_alpha`` and ``exafference_threshold``.

    Returns
    -------
    scores : ndarray of shape (n,)
    """
    from snet_ros.core.exafference import ExafferenceScorer
    scorer = ExafferenceScorer(alpha, threshold, level=level0)
    return np.array([scorer.score(r).score for r in np.asarray(residuals, dtype=np.float64)])


def _poses(states_or_array, t_ns):
    from snet_ros.io.motion import Pose
    return [Pose(int(t), float(x), float(y), float(z), float(yaw))
            for t, (x, y, z, yaw) in zip(t_ns, states_or_array)]


def forward_object_flight(duration_s=360.0, object_start_s=240.0, seed=0, fps=2.0,
                          object_px=8, object_speed_px_s=10.0, object_value=1.0, on_s=2.0,
                          off_s=6.0, ground=None, speed_m_s=2.0, oversample=None):
    """Frames, poses and object visibility of a forward waypoint flight with the object.

    The forward sample's flight and camera (:func:`snet_ros.tools.make_sample_bags.
    write_forward_bag`: plan, ground and sky from ``seed``), rendered in memory at ``fps``
    (no JPEG; 2 fps gives frames exactly ``dt = 0.5 s`` apart), with the external object
    (``object_px`` square of ``object_value``, start and direction from
    ``default_rng(seed + 1000)``) from ``object_start_s`` on, visible ``on_s`` of every
    ``on_s + off_s`` seconds, as the down-looking demo schedules it.

    Returns
    -------
    frames : list of (int, ndarray)
        ``(t_ns, gray)``, gray float64 (36, 64) in [0, 1] quantised to 8 bits.
    poses : list of Pose
        At the frame stamps.
    visible : ndarray of bool of shape (n_frames,)
    geometry : ForwardCamera
        The camera (for the oracle warp).
    """
    from snet_ros.sim.forward_camera import ForwardCamera
    from snet_ros.sim.world import bouncing_square, draw_square
    from snet_ros.tools import make_sample_bags as samples
    flight = samples.forward_flight(duration_s, seed, speed_m_s)
    env = samples.forward_ground('terrain', seed) if ground is None else ground
    camera = ForwardCamera(env, samples.FORWARD_SHAPE, samples.FORWARD_HFOV_DEG,
                           samples.FORWARD_PITCH_DEG, metres_per_pixel=samples.METRES_PER_PX,
                           oversample=oversample or samples.FORWARD_OVERSAMPLE,
                           random_state=seed)
    rng = np.random.default_rng(int(seed) + 1000)
    angle = rng.uniform(0, 2 * math.pi)
    direction, start = np.array([math.cos(angle), math.sin(angle)]), rng.uniform(0, 1, 2)
    t = np.arange(int(math.floor(duration_s * fps + 1e-9)) + 1) / fps
    pose = np.array(flight.pose(t)).T
    frames, visible = [], []
    for k, t_s in enumerate(t):
        img = camera.render(pose[k])
        vis, xy = bouncing_square(t_s, camera.shape, object_px, object_speed_px_s, start,
                                  direction, object_start_s, on_s, off_s)
        if vis:
            draw_square(img, xy, object_px, object_value)
        frames.append((int(round(t_s * 1e9)), np.rint(img * 255) / 255))
        visible.append(vis)
    return frames, _poses(pose, [f[0] for f in frames]), np.array(visible), camera


def down_object_flight(duration_s=360.0, object_start_s=240.0, seed=0, fps=2.0, on_s=2.0,
                       off_s=6.0, flight='xy'):
    """Frames, poses and object visibility of the down-looking demo's flight.

    :class:`snet_ros.sim.world.CameraFlight` with the demo's settings (``snet_ros.tools.demo``:
    the ``'xy'`` flight by default, 32x32 camera over a 256 px texture, ``max_step_px`` 6,
    3 levels, a 12 px object at 20 px/s, on 2 s and off 6 s), the object from
    ``object_start_s`` on.

    Returns
    -------
    frames, poses, visible
        As :func:`forward_object_flight`; ``geometry`` is None (no oracle here).
    """
    from snet_ros.sim.world import CameraFlight
    flight = CameraFlight('texture', 256, (32, 32), flight, max_step_px=6.0, n_levels=3,
                          object_enabled=True, object_start_s=object_start_s,
                          object_size_px=12, object_speed_px_s=20.0, object_on_s=on_s,
                          object_off_s=off_s, random_state=seed)
    frames, poses, visible = [], [], []
    for k in range(int(math.floor(duration_s * fps + 1e-9)) + 1):
        img, st = flight.frame(k / fps)
        frames.append((int(round(k / fps * 1e9)), np.rint(img * 255) / 255))
        poses.append(st.enu)
        visible.append(st.object_visible)
    return frames, _poses(poses, [f[0] for f in frames]), np.array(visible), None


def exafference_auc(frames, poses, visible, object_start_s, n_sensors=9, n_motors=9, seed=0,
                    dt_s=0.5, retina_shape=(15, 15), alpha=0.05, threshold=3.0,
                    val_fraction=0.15, max_iter=500, geometry=None, make_model=None,
                    forms=None, frame='body'):
    """ROC AUC of the learner's exafference score and of frame differencing (module doc).

    As on the robot, the model learns from the flight before anything else moves: triplets
    that end before ``object_start_s`` (seconds after the first frame) are the training data,
    the last ``val_fraction`` of them (after one purged triplet) the validation set that gives
    the start level; the triplets that start at or after it are scored, in time order, if the
    model has seen their action (the learner gives unseen actions no score).

    Parameters
    ----------
    frames : list of (int, ndarray)
        ``(t_ns, gray)`` in time order.
    poses : list of Pose
    visible : array-like of bool of shape (n_frames,)
        Whether the external object is in each frame; a triplet is exafferent when it is in
        its ``i0`` or its ``i1``.
    object_start_s : float
    n_sensors, n_motors, seed, max_iter
        The :class:`~snet_ros.core.model.SNet` (default correlation start).
    dt_s, retina_shape
        Triplet building (:func:`snet_ros.io.triplet_builder.build_triplets`, 4 bins per axis).
    alpha, threshold : float
        The learner's level update.
    geometry : ForwardGeometry, optional
        Also score the geometric oracle's residual (``auc_oracle``): the detector a forward
        model as good as the scene's geometry would give.
    make_model : callable, optional
        ``make_model(n_actions, retina_shape)`` returns the unfitted estimator to score with
        (``fit(I0, I1, actions, validation=...)``, ``predict``, ``rmse``); default: the batch
        learner's own choice, the candidate of ``forms`` with the lowest validation RMSE
        (:func:`snet_ros.core.selection.fit_and_select`).
    forms : sequence of {'paper', 'residual', 'local'}, optional
        The learner's ``forms`` parameter (default all of
        :data:`snet_ros.core.selection.FORMS`); ``('paper',)`` scores the paper's SNet alone.
    frame : {'body', 'world'}, default='body'
        Frame of the moves (the collector's ``frame`` parameter).

    Returns
    -------
    result : dict
        ``auc_learned``, ``auc_frame_difference``, ``auc_residual_rmse`` (the residual RMSE
        alone, without the level), ``auc_oracle`` (with ``geometry``), ``n_scored``,
        ``n_exafferent``, ``n_unseen_actions`` (skipped), ``n_train``, ``n_triplets``,
        ``n_actions``, and on the scored triplets without the object the RMSE of SNet,
        identity (and the oracle): ``rmse_clean``.
    """
    from snet_ros.core.selection import FORMS, fit_and_select, make_candidates
    from snet_ros.io.images import to_retina
    from snet_ros.io.triplet_builder import build_triplets
    frames = list(frames)
    visible = np.asarray(visible, dtype=bool)
    if visible.shape != (len(frames),):
        msg = (f'exafference_auc (visible): expected one flag per frame ({len(frames)}), got '
               f'shape {visible.shape}')
        raise ValueError(msg)
    stamps = np.array([t for t, _ in frames], dtype=np.int64)
    trip, quantiser = build_triplets(iter(frames), poses, retina_shape=retina_shape,
                                     dt_s=dt_s, frame=frame, random_state=seed)
    # i1 is the frame at the triplet's stamp; i0 the last frame at least dt_s - 10 ms before
    # it (the pairer's rule).
    i1 = np.searchsorted(stamps, trip.stamps_ns)
    i0 = np.searchsorted(stamps, trip.stamps_ns - int(round((dt_s - 0.01) * 1e9)),
                         side='right') - 1
    exafferent = visible[i1] | visible[i0]
    start_ns = stamps[0] + int(round(object_start_s * 1e9))
    pre = np.flatnonzero(trip.stamps_ns < start_ns)
    post = np.flatnonzero(stamps[i0] >= start_ns)
    if exafferent[pre].any():
        msg = 'exafference_auc (visible): the object is visible before object_start_s'
        raise ValueError(msg)
    n_val = max(1, int(round(val_fraction * pre.size)))
    train, val = trip.subset(pre[:-n_val - 1]), trip.subset(pre[-n_val:])
    if make_model is None:
        candidates = make_candidates(
            (int(n_sensors),), int(n_motors), n_actions=int(trip.n_actions),
            retina_shape=tuple(trip.retina_shape), random_state=seed, max_iter=int(max_iter),
            forms=tuple(forms) if forms is not None else FORMS)
        name, fitted, _ = fit_and_select(candidates, train.as_fit_args(), val.as_fit_args(),
                                         action_motion=quantiser.action_motions())
        model = fitted[name]
    else:
        name = None
        model = make_model(int(trip.n_actions), tuple(trip.retina_shape))
        model.fit(*train.as_fit_args(), validation=val.as_fit_args())
    level0 = float(model.rmse(*val.as_fit_args()))
    seen = np.isin(trip.actions[post], np.unique(train.actions))
    keep = post[seen]
    pred = model.predict(trip.I0[keep], trip.actions[keep])
    residuals = trip.I1[keep] - pred
    res = np.sqrt(np.mean(residuals ** 2, axis=1))
    diff = np.sqrt(np.mean((trip.I1[keep] - trip.I0[keep]) ** 2, axis=1))
    labels = exafferent[keep]
    learned = learner_scores(residuals, level0, alpha, threshold)
    out = {'auc_learned': roc_auc(learned, labels),
           'auc_frame_difference': roc_auc(diff, labels),
           'auc_residual_rmse': roc_auc(res, labels), 'n_scored': int(keep.size),
           'n_exafferent': int(labels.sum()), 'n_unseen_actions': int((~seen).sum()),
           'n_train': len(train), 'n_triplets': len(trip), 'n_actions': int(trip.n_actions),
           'level0': level0, 'model': name}
    clean = ~labels
    rmse_clean = {'snet': float(np.sqrt(np.mean(res[clean] ** 2))),
                  'identity': float(np.sqrt(np.mean(diff[clean] ** 2)))}
    if geometry is not None:
        pose = {p.t_ns: (p.x, p.y, p.z, p.yaw) for p in poses}

        def oracle_residual(k):
            a, b = frames[i0[k]], frames[i1[k]]
            warped, _ = geometry.oracle_warp(a[1], pose[a[0]], pose[b[0]])
            return trip.I1[k] - to_retina(warped, retina_shape)

        oracle_res = np.array([oracle_residual(k) for k in keep])
        oracle = np.sqrt(np.mean(oracle_res ** 2, axis=1))
        level_o = float(np.sqrt(np.mean([oracle_residual(k) ** 2 for k in pre[-n_val:]])))
        out['auc_oracle'] = roc_auc(learner_scores(oracle_res, level_o, alpha, threshold),
                                    labels)
        rmse_clean['oracle'] = float(np.sqrt(np.mean(oracle[clean] ** 2)))
    out['rmse_clean'] = rmse_clean
    return out


def main(args=None):
    """Print the AUCs over seeds: ``python -m snet_ros.experiments.exafference [--mode ...]``."""
    import argparse
    import json
    parser = argparse.ArgumentParser(prog='python -m snet_ros.experiments.exafference',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('--mode', choices=('forward', 'down'), default='forward')
    parser.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2, 3, 4])
    parser.add_argument('--seconds', type=float, default=360.0)
    parser.add_argument('--object-start', type=float, default=240.0)
    parser.add_argument('--sensors', type=int, default=9)
    parser.add_argument('--json', action='store_true', help='print one JSON line per seed')
    opts = parser.parse_args(args)
    make = forward_object_flight if opts.mode == 'forward' else down_object_flight
    rows = []
    for seed in opts.seeds:
        frames, poses, visible, geo = make(opts.seconds, opts.object_start, seed=seed)
        res = exafference_auc(frames, poses, visible, opts.object_start, seed=seed,
                              n_sensors=opts.sensors, geometry=geo)
        rows.append(res)
        if opts.json:
            print(json.dumps({'mode': opts.mode, 'seed': seed, **res}))
        else:
            oracle = f" oracle {res['auc_oracle']:.3f}" if 'auc_oracle' in res else ''
            print(f"{opts.mode} seed {seed}: AUC learned {res['auc_learned']:.3f}, frame "
                  f"difference {res['auc_frame_difference']:.3f}, residual RMSE "
                  f"{res['auc_residual_rmse']:.3f}{oracle}; model {res['model']}; "
                  f"{res['n_scored']} scored "
                  f"({res['n_exafferent']} with the object), {res['n_unseen_actions']} unseen "
                  f"actions; clean-frame RMSE " + ', '.join(
                      f'{k} {v:.4f}' for k, v in res['rmse_clean'].items()))
    for key in ('auc_learned', 'auc_frame_difference', 'auc_residual_rmse', 'auc_oracle'):
        vals = [r[key] for r in rows if key in r]
        if vals:
            print(f'{key}: mean {np.mean(vals):.3f}, min {np.min(vals):.3f}, '
                  f'max {np.max(vals):.3f} over {len(vals)} seeds')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
