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
    to_list,
)

__all__ = ['DEFAULT_ENVIRONMENTS', 'run_environment']

DEFAULT_ENVIRONMENTS = ('vstripes', 'dstripes', 'dots', 'texture')


def run_environment(environments=DEFAULT_ENVIRONMENTS, protocols=('xy', 'rz'),
                    runs=FULL['runs'], seed=0, n_per_action=FULL['n_per_action'],
                    max_iter=FULL['max_iter'], progress=None, env_size=1024):
    """Run the environment-type experiment; return a JSON-serialisable dict.

    Returns
    -------
    result : dict
        ``cells``: one per (environment, protocol) with ``best_iter_runs``, ``n_iter_runs``,
        ``rmse_runs`` and their means, ``contiguous`` (runs with contiguous RFs), ``S`` and
        ``retina_shape`` of run 0; ``thumbnails``: a 96x96 crop of each environment (0..1).
    """
    progress = progress if isinstance(progress, Progress) else Progress(progress)
    t_start = time.perf_counter()
    cells = []
    thumbs = {}
    for spec in environments:
        env = load_environment(spec, size=env_size, seed=seed)
        label = environment_label(spec)
        thumbs[label] = to_list(env[:96, :96], 3)
        for pname in protocols:
            prot = get_protocol(pname)
            cell = {'environment': label, 'protocol': prot.name, 'best_iter_runs': [],
                    'n_iter_runs': [], 'rmse_runs': [], 'fit_s_runs': [], 'contiguous': 0}
            for r in range(int(runs)):
                seed_r = int(seed) + r
                train, val, test = make_splits(env, prot, int(n_per_action), random_state=seed_r)
                model, secs = fit_snet(train, val, seed=seed_r, max_iter=max_iter)
                err = model.rmse(test.I0, test.I1, test.actions)
                cell['best_iter_runs'].append(int(model.best_iter_))
                cell['n_iter_runs'].append(int(model.n_iter_))
                cell['rmse_runs'].append(float(err))
                cell['fit_s_runs'].append(secs)
                cell['contiguous'] += int(maps.contiguous_rfs(model.S_, model.retina_shape_))
                if r == 0:
                    cell['S'] = to_list(model.S_)
                    cell['retina_shape'] = [int(v) for v in model.retina_shape_]
                progress(f'environment {label} {prot.name} run {r + 1}/{runs} (seed {seed_r}): '
                         f'SNet fitted in {secs:.1f} s, converged at iteration '
                         f'{model.best_iter_} of {model.n_iter_}, test RMSE {err:.4f}')
            mean, sd = mean_sd(cell['rmse_runs'])
            cell.update({'rmse_mean': mean, 'rmse_std': sd,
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
