# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""ExpSize (paper IV-E, Fig. 11): 9, 16 and 25 receptive fields with nm = 9.

Every size is fitted on the same data in a run (seed ``seed + r``), so sizes are compared on
equal terms. An RF is **empty** when it wins no pixel of the argmax map
(:func:`snet_ros.viz.maps.rf_argmax_labels`) or its peak weight is at most ``1e-3`` times the
largest peak of any RF (:func:`snet_ros.viz.maps.used_rfs`); either way it takes no visible part
in the encoding. The paper found 0 of 9, 1 of 16 and 7 of 25 empty.
"""

import time

import numpy as np

from snet_ros.core.parallel import TaskRunner
from snet_ros.sim import get_protocol, make_splits
from snet_ros.viz import maps

from ._common import (
    FULL,
    Progress,
    environment_label,
    fit_snet,
    load_environment,
    mean_sd,
    package_version,
    rmse_summary,
    task_environment,
    trivial_rmse,
)
from .compare import snet_example

__all__ = ['PAPER_EMPTY', 'EMPTY_DEFINITION', 'empty_rfs', 'run_size']

PAPER_EMPTY = {9: 0, 16: 1, 25: 7}
EMPTY_DEFINITION = ('Empty RF: wins no pixel of the argmax map, or its peak weight is <= 1e-3 '
                    'of the largest RF peak. Paper (ExpXY): 0 of 9, 1 of 16, 7 of 25 empty.')


def empty_rfs(S, retina_shape, rtol=1e-3):
    """Ids of the empty RFs of ``S`` (see the module docstring), sorted.

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    retina_shape : tuple (h, w)
    rtol : float, default=1e-3

    Returns
    -------
    ids : list of int
    """
    S = np.asarray(S, dtype=np.float64)
    used = {int(k) for k in maps.used_rfs(S, rtol=rtol)}
    winners = {int(k) for k in np.unique(maps.rf_argmax_labels(S, retina_shape)) if k >= 0}
    return sorted(set(range(S.shape[0])) - (used & winners))


def _size_fit(environment, env_size, seed, protocol, r, ns, n_motors, n_per_action, max_iter,
              prefix, say):
    """One (run, size) fit of :func:`run_size`, a task of :class:`TaskRunner`."""
    prot = get_protocol(protocol)
    env = load_environment(environment, size=env_size, seed=seed)
    seed_r = int(seed) + r
    train, val, test = make_splits(env, prot, int(n_per_action), random_state=seed_r)
    model, secs = fit_snet(train, val, n_sensors=ns, n_motors=n_motors, seed=seed_r,
                           max_iter=max_iter)
    err = float(model.rmse(test.I0, test.I1, test.actions))
    empty = empty_rfs(model.S_, model.retina_shape_)
    say(f'{prefix}{ns} RFs fitted in {secs:.1f} s ({model.n_iter_} iterations), test RMSE '
        f'{err:.4f}, {len(empty)} empty')
    return {'rmse': err, 'empty': len(empty), 'empty_ids': empty, 'n_iter': int(model.n_iter_),
            'fit_s': secs, 'example': snet_example(model, prot, test) if r == 0 else None,
            'references': trivial_rmse(train, test)}


def run_size(protocol='xy', sizes=(9, 16, 25), runs=FULL['runs'], seed=0,
             environment='texture', n_per_action=FULL['n_per_action'],
             max_iter=FULL['max_iter'], n_motors=9, progress=None, env_size=1024,
             runner=None):
    """Run ExpSize; return a JSON-serialisable dict.

    Every (run, size) fit is a task of ``runner`` (:class:`snet_ros.core.parallel.TaskRunner`;
    default: one after another in this process); each run keeps its seed.

    Returns
    -------
    result : dict
        ``sizes``: per number of RFs ``rmse_mean``, ``rmse_std``, ``rmse_runs``,
        ``empty_runs`` (count per run), ``empty_mean``, ``empty_ids_runs``, ``n_iter_runs``,
        ``fit_s_runs``, ``paper_empty`` and ``example`` (run 0's model for the figures);
        ``references``: identity and patch mean on the same test sets (``rmse_runs``,
        ``rmse_mean``, ``rmse_std``).
    """
    prot = get_protocol(protocol)
    progress = progress if isinstance(progress, Progress) else Progress(progress)
    t_start = time.perf_counter()
    env = load_environment(environment, size=env_size, seed=seed)   # a bad path fails here
    per_size = {int(ns): {'rmse_runs': [], 'empty_runs': [], 'empty_ids_runs': [],
                          'n_iter_runs': [], 'fit_s_runs': []} for ns in sizes}
    runner = runner if runner is not None else TaskRunner()
    keys = [(r, ns) for r in range(int(runs)) for ns in per_size]
    spec = task_environment(environment, env)
    tasks = [(spec, env_size, seed, prot.name, r, ns, n_motors, int(n_per_action),
              max_iter, f'size {prot.name} run {r + 1}/{runs} (seed {int(seed) + r}): ')
             for r, ns in keys]
    ref_runs = {}      # run -> references (every size of a run has the same test set)
    for (r, ns), fit in zip(keys, runner.map(_size_fit, tasks, say=progress)):
        entry = per_size[ns]
        for key in ('rmse', 'empty', 'empty_ids', 'n_iter', 'fit_s'):
            entry[f'{key}_runs'].append(fit[key])
        if r == 0:
            entry['example'] = fit['example']
        ref_runs.setdefault(r, fit['references'])
    out = []
    for ns, entry in per_size.items():
        mean, sd = mean_sd(entry['rmse_runs'])
        entry.update({'n_sensors': ns, 'rmse_mean': mean, 'rmse_std': sd,
                      'empty_mean': float(np.mean(entry['empty_runs'])),
                      'paper_empty': PAPER_EMPTY.get(ns)})
        out.append(entry)
    settings = {'protocol': prot.name, 'runs': int(runs), 'seed': int(seed),
                'seeds': [int(seed) + r for r in range(int(runs))],
                'environment': environment_label(environment), 'n_motors': int(n_motors),
                'sizes': [int(v) for v in sizes],
                'n_per_action': {'train': int(n_per_action), 'val': max(1, int(n_per_action) // 2),
                                 'test': int(n_per_action)},
                'snet_max_iter': int(max_iter), 'empty_definition': EMPTY_DEFINITION,
                'version': package_version()}
    return {'experiment': 'size', 'settings': settings, 'sizes': out,
            'references': rmse_summary({name: [ref_runs[r][name] for r in sorted(ref_runs)]
                                        for name in ('identity', 'patch mean')}),
            'summary': {'wall_s': time.perf_counter() - t_start}}

