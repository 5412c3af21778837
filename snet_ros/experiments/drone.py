# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Sensorimotor development with real data (paper IV-G, Figs. 14 and 15).

A recording (by default the sample bag shipped in ``bags/``; any bag, CSV log or pose folder by
path) is turned into triplets as in the paper: frame pairs 0.5 s apart, gray 15x15 retinas, each
of the 4 degrees of freedom ``(dx, dy, dz, dyaw)`` quantised into 4 bins by k-means and each seen
bin combination one action id (:func:`snet_ros.io.triplet_builder.build_triplets`). Train /
validation / test sets are contiguous time blocks (consecutive triplets are near-copies, so a
random split would test on training data), seeded per run. SNet is fitted with 9 and with 16
RFs (9 MFs); the linear NNet, identity and patch mean are references. Beside the paper's SNet,
each run also fits the forms ``replay`` and the learner node choose among, on the package's
default body-frame moves (same frame pairs, same blocks), and reports the one its validation
block picks (``selected``).
"""

from pathlib import Path
import time

import numpy as np

from snet_ros.core.baselines import IdentityPredictor, LinearNNet, PatchMeanPredictor
from snet_ros.core.metrics import rmse_per_pixel
from snet_ros.core.parallel import TaskRunner
from snet_ros.core.residual import action_motion_from
from snet_ros.core.splits import split_blocks

from ._common import (
    Progress,
    fit_snet,
    fit_timed,
    mean_sd,
    package_version,
    rmse_summary,
    to_list,
)

__all__ = ['default_recording', 'load_triplets', 'run_drone']

_BAGS = Path(__file__).resolve().parents[2] / 'bags'


def default_recording(bags_dir=_BAGS):
    """Find the sample recording: ``bags/ardrone_sim.bag``, else the first bag in ``bags/``.

    Raises
    ------
    ValueError
        If ``bags/`` holds no recording.
    """
    bags_dir = Path(bags_dir)
    preferred = bags_dir / 'ardrone_sim.bag'
    if preferred.is_file():
        return preferred
    if bags_dir.is_dir():
        for path in sorted(bags_dir.iterdir()):
            if path.suffix in ('.bag', '.mcap', '.db3') or (path / 'metadata.yaml').is_file():
                return path
    msg = (f'drone: no sample recording in {bags_dir}; pass --recording PATH (a bag, CSV log '
           'or pose folder)')
    raise ValueError(msg)


def load_triplets(recording, retina_shape=(15, 15), dt_s=0.5, n_bins=4, random_state=0,
                  frame='world'):
    """Triplets of a recording; return ``(triplets, info)`` with the reader's choices.

    ``frame`` is the frame of the moves before quantisation: ``'world'`` as the paper
    measured, ``'body'`` (the heading frame) as the collector and replay do by default. The
    frame pairs, and so the images of every triplet, do not depend on it.
    """
    from snet_ros.io.errors import StreamError
    from snet_ros.io.recordings import RecordingError, open_recording
    from snet_ros.io.triplet_builder import build_triplets
    try:
        with open_recording(recording) as rec:
            poses = list(rec.poses())
            triplets, _ = build_triplets(rec.images(), poses, retina_shape=retina_shape,
                                         dt_s=dt_s, n_bins=n_bins, frame=frame,
                                         random_state=random_state)
            info = {'image_topic': rec.image_topic, 'motion_topic': rec.motion_topic,
                    'duration_s': float(rec.duration_s)}
    except (RecordingError, StreamError) as err:
        msg = f'drone: cannot build triplets from {recording}: {err}'
        raise ValueError(msg) from err
    return triplets, info


def _split(n, seed):
    s = split_blocks(n, random_state=seed)
    return s.train, s.val, s.test, s.note


def _select_fit(train, val, test, sizes, n_motors, seed_r, max_iter, action_motion):
    """Fit the forms replay and the learner node choose among; score the validation's choice.

    Every form of :data:`snet_ros.core.selection.FORMS` (the paper's SNet, the residual SNet
    and the local residual model, at each of ``sizes`` RFs) is fitted on ``train`` and the one
    with the lowest validation RMSE is scored on ``test``, as ``replay`` does. The paper's SNet
    rows of this experiment stay the paper's; this row shows what a user of the package gets.
    """
    from snet_ros.core.selection import fit_and_select, make_candidates

    candidates = make_candidates(sizes, n_motors, n_actions=int(train.n_actions),
                                 retina_shape=tuple(int(v) for v in train.retina_shape),
                                 random_state=seed_r, max_iter=max_iter)
    validation = (val.I0, val.I1, val.actions) if len(val) else None
    name, fitted, results = fit_and_select(candidates, (train.I0, train.I1, train.actions),
                                           validation, action_motion=action_motion)
    if name is None:
        errors = '; '.join(f'{k}: {v.get("error")}' for k, v in results.items())
        raise ValueError(f'drone: every forward-model form failed to fit ({errors})')
    return {'chosen': name, 'rmse': float(fitted[name].rmse(test.I0, test.I1, test.actions)),
            'val_rmse': {k: v.get('val_rmse') for k, v in results.items()}}


def _drone_fit(train, val, test, what, n_motors, seed_r, max_iter, r, runs, sizes=(),
               action_motion=None, *, say):
    """Run one task of :func:`run_drone`: SNet with ``what`` RFs, references or selection.

    ``what`` is a number of RFs, ``'references'`` or ``'selected'`` (:func:`_select_fit`).
    """
    from snet_ros.viz import maps
    val_arg = val if len(val) else None
    if what == 'selected':
        out = _select_fit(train, val, test, sizes, n_motors, seed_r, max_iter, action_motion)
        say(f"drone run {r + 1}/{runs} (seed {seed_r}): validation chose {out['chosen']}, "
            f"test RMSE {out['rmse']:.4f}")
        return out
    if what == 'references':
        n_actions = int(train.n_actions)
        out = {}
        for name, est in (('NNet', LinearNNet(n_actions=n_actions)),
                          ('identity', IdentityPredictor(n_actions=n_actions)),
                          ('patch mean', PatchMeanPredictor(n_actions=n_actions))):
            fit_timed(est, train, val_arg)
            out[name] = float(est.rmse(test.I0, test.I1, test.actions))
        return out
    model, secs = fit_snet(train, val_arg, n_sensors=what, n_motors=n_motors, seed=seed_r,
                           max_iter=max_iter)
    pred = model.predict(test.I0, test.actions)
    err = float(np.sqrt(np.mean((pred - test.I1) ** 2)))
    out = {'rmse': err, 'pp': rmse_per_pixel(pred, test.I1),
           'n_used': int(len(maps.used_rfs(model.S_))), 'n_iter': int(model.n_iter_),
           'fit_s': secs, 'example': None}
    if r == 0:
        idx = np.linspace(0, len(test) - 1, 3).round().astype(np.int64)
        out['example'] = {
            'S': to_list(model.S_), 'M': to_list(model.M_),
            'retina_shape': [int(v) for v in train.retina_shape],
            'history': model.history_, 'n_iter': int(model.n_iter_),
            'strips': {'I0': to_list(test.I0[idx], 4), 'I1': to_list(test.I1[idx], 4),
                       'pred': to_list(np.clip(pred[idx], 0, 1), 4),
                       'actions': [int(a) for a in test.actions[idx]]}}
    say(f'drone run {r + 1}/{runs} (seed {seed_r}): SNet {what} RFs fitted in '
        f'{secs:.1f} s ({model.n_iter_} iterations), test RMSE {err:.4f}')
    return out


def run_drone(recording=None, sizes=(9, 16), runs=10, seed=0, n_motors=9, max_iter=500,
              dt_s=0.5, progress=None, runner=None):
    """Run the real-data experiment; return a JSON-serialisable dict.

    Every (run, size) fit and each run's references are tasks of ``runner``
    (:class:`snet_ros.core.parallel.TaskRunner`; default: in this process, one after another).

    Returns
    -------
    result : dict
        ``sizes``: per number of RFs ``rmse_runs`` and mean/sd, ``per_pixel_rmse`` (mean over
        runs), ``n_used_mean``, ``n_iter_mean``, ``example`` (run 0: ``S``, ``M``, strips);
        ``references``: RMSE of NNet, identity and patch mean; ``selected``: the package's
        own choice per run (:func:`_select_fit`: ``chosen_runs``, ``rmse_runs``, mean/sd and
        every candidate's validation RMSE).
    """
    progress = progress if isinstance(progress, Progress) else Progress(progress)
    t_start = time.perf_counter()
    path = Path(recording) if recording is not None else default_recording()
    # The paper's reproduction keeps the world frame it was measured with.
    trip, info = load_triplets(path, dt_s=dt_s, random_state=seed, frame='world')
    progress(f'drone: {len(trip)} triplets, {trip.n_actions} action ids from {path.name}')
    # The package's own choice gets the package's default, body-frame moves, on the same frame
    # pairs: the same images, so the same test blocks and the same identity RMSE.
    body, _ = load_triplets(path, dt_s=dt_s, random_state=seed, frame='body')
    if len(body) != len(trip) or not np.array_equal(body.I0, trip.I0):
        msg = (f'drone: the world- and body-frame triplets of {path} differ in their frames '
               f'({len(trip)} against {len(body)} triplets)')
        raise ValueError(msg)
    # The move behind each id feeds the residual and local forms; moves are inputs, not
    # targets, so every triplet may say (as in replay and the learner).
    body_motion = action_motion_from(body.motion, body.actions, body.n_actions)
    shape = tuple(int(v) for v in trip.retina_shape)
    entries = {int(ns): {'n_sensors': int(ns), 'rmse_runs': [], 'pp': [], 'n_used_runs': [],
                         'n_iter_runs': [], 'fit_s_runs': []} for ns in sizes}
    refs = {'NNet': [], 'identity': [], 'patch mean': []}
    runner = runner if runner is not None else TaskRunner()
    tasks, notes = [], []
    for r in range(int(runs)):
        seed_r = int(seed) + r
        tr, va, te, note = _split(len(trip), seed_r)
        notes.append(note)
        parts = (trip.subset(tr), trip.subset(va), trip.subset(te))
        tasks += [(*parts, what, n_motors, seed_r, max_iter, r, int(runs))
                  for what in [*entries, 'references']]
        tasks.append((body.subset(tr), body.subset(va), body.subset(te), 'selected', n_motors,
                      seed_r, max_iter, r, int(runs), tuple(entries), body_motion))
    note = notes[-1] if notes else ''
    selected = {'rmse_runs': [], 'chosen_runs': [], 'val_rmse_runs': []}
    for task, fit in zip(tasks, runner.map(_drone_fit, tasks, say=progress)):
        what, r = task[3], task[7]
        if what == 'references':
            for name, value in fit.items():
                refs[name].append(value)
            continue
        if what == 'selected':
            selected['rmse_runs'].append(fit['rmse'])
            selected['chosen_runs'].append(fit['chosen'])
            selected['val_rmse_runs'].append(fit['val_rmse'])
            continue
        entry = entries[what]
        for key in ('rmse', 'pp', 'n_used', 'n_iter', 'fit_s'):
            entry[key if key == 'pp' else f'{key}_runs'].append(fit[key])
        if r == 0:
            entry['example'] = fit['example']
    out = []
    for entry in entries.values():
        mean, sd = mean_sd(entry['rmse_runs'])
        entry.update({'rmse_mean': mean, 'rmse_std': sd,
                      'per_pixel_rmse': to_list(np.mean(entry.pop('pp'), axis=0)),
                      'n_used_mean': float(np.mean(entry['n_used_runs'])),
                      'n_iter_mean': float(np.mean(entry['n_iter_runs']))})
        out.append(entry)
    references = rmse_summary(refs)
    selected['rmse_mean'], selected['rmse_std'] = mean_sd(selected['rmse_runs'])
    settings = {'recording': str(path), 'recording_name': path.name, 'runs': int(runs),
                'seed': int(seed), 'seeds': [int(seed) + r for r in range(int(runs))],
                'sizes': [int(v) for v in sizes], 'n_motors': int(n_motors), 'dt_s': dt_s,
                'n_triplets': len(trip), 'n_actions': int(trip.n_actions),
                'n_actions_body': int(body.n_actions),
                'retina_shape': list(shape), 'split': note, 'snet_max_iter': int(max_iter),
                'version': package_version(), **info}
    return {'experiment': 'drone', 'settings': settings, 'sizes': out, 'references': references,
            'selected': selected, 'summary': {'wall_s': time.perf_counter() - t_start}}
