# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Sensorimotor development with real data (paper IV-G, Figs. 14 and 15).

A recording (by default the sample bag shipped in ``bags/``; any bag, CSV log or pose folder by
path) is turned into triplets as in the paper: frame pairs 0.5 s apart, gray 15x15 retinas, each
of the 4 degrees of freedom ``(dx, dy, dz, dyaw)`` quantised into 4 bins by k-means and each seen
bin combination one action id (:func:`snet_ros.io.triplet_builder.build_triplets`). Train /
validation / test sets are contiguous time blocks (consecutive triplets are near-copies, so a
random split would test on training data), seeded per run. SNet is fitted with 9 and with 16
RFs (9 MFs); the linear NNet, identity and patch mean are references.
"""

from pathlib import Path
import time

import numpy as np

from snet_ros.core.baselines import IdentityPredictor, LinearNNet, PatchMeanPredictor
from snet_ros.core.metrics import rmse_per_pixel
from snet_ros.core.parallel import TaskRunner
from snet_ros.core.splits import split_blocks

from ._common import Progress, fit_snet, fit_timed, mean_sd, package_version, to_list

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


def load_triplets(recording, retina_shape=(15, 15), dt_s=0.5, n_bins=4, random_state=0):
    """Triplets of a recording; return ``(triplets, info)`` with the reader's choices."""
    from snet_ros.io.errors import StreamError
    from snet_ros.io.recordings import RecordingError, open_recording
    from snet_ros.io.triplet_builder import build_triplets
    try:
        with open_recording(recording) as rec:
            poses = list(rec.poses())
            # The paper's reproduction keeps the world frame it was measured with.
            triplets, _ = build_triplets(rec.images(), poses, retina_shape=retina_shape,
                                         dt_s=dt_s, n_bins=n_bins, frame='world',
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


def _drone_fit(train, val, test, what, n_motors, seed_r, max_iter, r, runs, say):
    """One task of :func:`run_drone`: an SNet with ``what`` RFs, or ``'references'``."""
    from snet_ros.viz import maps
    val_arg = val if len(val) else None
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
        ``references``: RMSE of NNet, identity and patch mean.
    """
    progress = progress if isinstance(progress, Progress) else Progress(progress)
    t_start = time.perf_counter()
    path = Path(recording) if recording is not None else default_recording()
    trip, info = load_triplets(path, dt_s=dt_s, random_state=seed)
    progress(f'drone: {len(trip)} triplets, {trip.n_actions} action ids from {path.name}')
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
    note = notes[-1] if notes else ''
    for task, fit in zip(tasks, runner.map(_drone_fit, tasks, say=progress)):
        what, r = task[3], task[7]
        if what == 'references':
            for name, value in fit.items():
                refs[name].append(value)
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
    references = {}
    for name, vals in refs.items():
        mean, sd = mean_sd(vals)
        references[name] = {'rmse_mean': mean, 'rmse_std': sd, 'rmse_runs': vals}
    settings = {'recording': str(path), 'recording_name': path.name, 'runs': int(runs),
                'seed': int(seed), 'seeds': [int(seed) + r for r in range(int(runs))],
                'sizes': [int(v) for v in sizes], 'n_motors': int(n_motors), 'dt_s': dt_s,
                'n_triplets': len(trip), 'n_actions': int(trip.n_actions),
                'retina_shape': list(shape), 'split': note, 'snet_max_iter': int(max_iter),
                'version': package_version(), **info}
    return {'experiment': 'drone', 'settings': settings, 'sizes': out, 'references': references,
            'summary': {'wall_s': time.perf_counter() - t_start}}
