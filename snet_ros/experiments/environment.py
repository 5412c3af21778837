# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Influence of the environment type (paper IV-F, Fig. 12).

SNet (9 RFs, 9 MFs) is fitted under ActXY and ActRZ in three synthetic environments (vertical
stripes, diagonal stripes, dots) and a natural texture. Reported per environment and protocol:
the RF maps (run 0), the iterations to convergence (the iteration with the best validation RMSE,
whose parameters are kept; ``best_iter_``), the iterations run (``n_iter_``, which include the
patience window) and the test RMSE.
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
    task_environment,
    to_list,
    trivial_rmse,
)

__all__ = ['DEFAULT_ENVIRONMENTS', 'run_environment']

DEFAULT_ENVIRONMENTS = ('vstripes', 'dstripes', 'dots', 'texture')


def _environment_fit(spec, label, env_size, seed, protocol, r, runs, n_per_action, max_iter,
                     say):
    """One (environment, protocol, run) fit of :func:`run_environment` (a TaskRunner task)."""
    prot = get_protocol(protocol)
    env = load_environment(spec, size=env_size, seed=seed)
    seed_r = int(seed) + r
    train, val, test = make_splits(env, prot, int(n_per_action), random_state=seed_r)
    model, secs = fit_snet(train, val, seed=seed_r, max_iter=max_iter)
    err = float(model.rmse(test.I0, test.I1, test.actions))
    say(f'environment {label} {prot.name} run {r + 1}/{runs} (seed {seed_r}): '
        f'SNet fitted in {secs:.1f} s, converged at iteration {model.best_iter_} of '
        f'{model.n_iter_}, test RMSE {err:.4f}')
    out = {'best_iter': int(model.best_iter_), 'n_iter': int(model.n_iter_), 'rmse': err,
           'fit_s': secs, 'contiguous': bool(maps.contiguous_rfs(model.S_, model.retina_shape_))}
    refs = trivial_rmse(train, test)
    out['identity'], out['patch_mean'] = refs['identity'], refs['patch mean']
    if r == 0:
        out['S'] = to_list(model.S_)
        out['retina_shape'] = [int(v) for v in model.retina_shape_]
    return out


def run_environment(environments=DEFAULT_ENVIRONMENTS, protocols=('xy', 'rz'),
                    runs=FULL['runs'], seed=0, n_per_action=FULL['n_per_action'],
                    max_iter=FULL['max_iter'], progress=None, env_size=1024, runner=None):
    """Run the environment-type experiment; return a JSON-serialisable dict.

    Every (environment, protocol, run) fit is a task of ``runner``
    (:class:`snet_ros.core.parallel.TaskRunner`; default: in this process, one after another).

    Returns
    -------
    result : dict
        ``cells``: one per (environment, protocol) with ``best_iter_runs``, ``n_iter_runs``,
        ``rmse_runs`` and their means, ``identity_runs`` and ``patch_mean_runs`` (the trivial
        predictors on the same test sets) and their means, ``contiguous`` (runs with
        contiguous RFs), ``S`` and
        ``retina_shape`` of run 0; ``thumbnails``: a 96x96 crop of each environment (0..1).
    """
    progress = progress if isinstance(progress, Progress) else Progress(progress)
    t_start = time.perf_counter()
    runner = runner if runner is not None else TaskRunner()
    cells = []
    thumbs = {}
    keys, specs = [], {}
    for spec in environments:
        env = load_environment(spec, size=env_size, seed=seed)
        thumbs[environment_label(spec)] = to_list(env[:96, :96], 3)
        specs[environment_label(spec)] = task_environment(spec, env)
        keys += [(spec, get_protocol(p).name, r) for p in protocols for r in range(int(runs))]
    tasks = [(specs[environment_label(spec)], environment_label(spec), env_size, seed, pname, r,
              int(runs), int(n_per_action), max_iter) for spec, pname, r in keys]
    fits = runner.map(_environment_fit, tasks, say=progress)
    for spec in environments:
        label = environment_label(spec)
        for pname in protocols:
            prot = get_protocol(pname)
            cell = {'environment': label, 'protocol': prot.name, 'best_iter_runs': [],
                    'n_iter_runs': [], 'rmse_runs': [], 'fit_s_runs': [], 'identity_runs': [],
                    'patch_mean_runs': [], 'contiguous': 0}
            for (k_spec, k_prot, r), fit in zip(keys, fits):
                if environment_label(k_spec) != label or k_prot != prot.name:
                    continue
                for key in ('best_iter', 'n_iter', 'rmse', 'fit_s', 'identity', 'patch_mean'):
                    cell[f'{key}_runs'].append(fit[key])
                cell['contiguous'] += int(fit['contiguous'])
                if r == 0:
                    cell['S'] = fit['S']
                    cell['retina_shape'] = fit['retina_shape']
            mean, sd = mean_sd(cell['rmse_runs'])
            cell.update({'rmse_mean': mean, 'rmse_std': sd,
                         'identity_mean': float(np.mean(cell['identity_runs'])),
                         'patch_mean_mean': float(np.mean(cell['patch_mean_runs'])),
                         'best_iter_mean': float(np.mean(cell['best_iter_runs'])),
                         'n_iter_mean': float(np.mean(cell['n_iter_runs']))})
            cells.append(cell)
    settings = {'environments': [environment_label(e) for e in environments],
                'protocols': list(protocols), 'runs': int(runs), 'seed': int(seed),
                'seeds': [int(seed) + r for r in range(int(runs))],
                'n_per_action': {'train': int(n_per_action), 'val': max(1, int(n_per_action) // 2),
                                 'test': int(n_per_action)},
                'n_sensors': 9, 'n_motors': 9, 'snet_max_iter': int(max_iter),
                'version': package_version()}
    return {'experiment': 'environment', 'settings': settings, 'cells': cells,
            'thumbnails': thumbs, 'summary': {'wall_s': time.perf_counter() - t_start}}
