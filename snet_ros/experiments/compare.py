# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The model comparison of paper section IV-B (Tables I and II, Figs. 4, 5, 6-10).

Per run ``r`` (seed ``seed + r``): fresh train / validation / test sets from
:func:`snet_ros.sim.make_splits` (``n``, ``n // 2`` and ``n`` triplets per action), then SNet
(9 RFs, 9 MFs, early stopping on the validation set), the linear NNet (closed form), the tanh
nNNet (early stopping on the validation set) and three references (identity, patch mean, oracle
warp) are fitted on the training set and scored on the test set by eq. (4). The environment
image is made once (built-in names with ``random_state=seed``), as the paper uses one image.
"""

import time

import numpy as np

from snet_ros.core.baselines import IdentityPredictor, LinearNNet, PatchMeanPredictor, TanhNNet
from snet_ros.core.metrics import rmse_per_pixel
from snet_ros.core.parallel import TaskRunner
from snet_ros.sim import OracleWarpPredictor, get_protocol, make_splits
from snet_ros.viz import maps

from ._common import (
    FULL,
    Progress,
    environment_label,
    fit_snet,
    fit_timed,
    load_environment,
    mean_sd,
    package_version,
    task_environment,
    to_list,
)
from .claims import run_fields

__all__ = ['MODEL_NAMES', 'NET_NAMES', 'REFERENCE_NAMES', 'PAPER', 'PROTOTYPE', 'STRIP_ACTIONS',
           'FLOW_ACTIONS', 'SIGNIFICANCE', 'run_compare', 'action_id', 'paired_tests']

NET_NAMES = ('SNet', 'NNet', 'nNNet')
REFERENCE_NAMES = ('identity', 'patch mean', 'oracle warp')
MODEL_NAMES = NET_NAMES + REFERENCE_NAMES

#: Tables I and II of the paper (averages over 10 runs, on the paper's own environment image).
#: The ExpRZ "Average RMSE" row is missing from our copy of the paper, hence None.
PAPER = {
    'xy': {'SNet': {'all': 3483, 'nonzero': 1140, 'ge_1e-3': 803, 'rmse': 0.1004},
           'NNet': {'all': 5013, 'nonzero': 5013, 'ge_1e-3': 4910, 'rmse': 0.1087},
           'nNNet': {'all': 5013, 'nonzero': 5013, 'ge_1e-3': 4992, 'rmse': 0.1241}},
    'rz': {'SNet': {'all': 3483, 'nonzero': 1053, 'ge_1e-3': 743, 'rmse': None},
           'NNet': {'all': 5013, 'nonzero': 5013, 'ge_1e-3': 4925, 'rmse': None},
           'nNNet': {'all': 5013, 'nonzero': 5013, 'ge_1e-3': 4993, 'rmse': None}},
}
#: Test RMSE of the team's prototype on the CC0 gravel photograph, 3 seeds (issue 2).
PROTOTYPE = {'xy': {'SNet': 0.117, 'NNet': 0.127, 'nNNet': 0.129},
             'rz': {'SNet': 0.099, 'NNet': 0.122, 'nNNet': 0.124}}

#: Actions of the actual-vs-predicted strips (Fig. 10 uses the first of each).
STRIP_ACTIONS = {'xy': [(4, -4), (-2, 3), (0, 0)], 'rz': [(-75, 1.2), (50, 1.0), (0, 0.8)]}
#: Actions of the flow maps (Fig. 8 uses the first of each, Fig. 9 all).
FLOW_ACTIONS = {'xy': [(4, 4), (4, 0), (0, 4), (-4, 0), (0, -4), (-4, -4)],
                'rz': [(50, 1.0), (-50, 1.0), (100, 1.0), (-100, 1.0), (0, 1.2), (0, 0.8)]}


#: Level of the paired tests (Fig. 4's "significant").
SIGNIFICANCE = 0.05


def paired_tests(rmse_runs, nets=('NNet', 'nNNet'), alpha=SIGNIFICANCE):
    """Wilcoxon signed-rank test of SNet against each net over the paired runs (Fig. 4).

    Run ``r`` of every model shares its data, so the test RMSEs pair by run; the test asks
    whether the paired differences ``SNet - net`` are centred on zero (two-sided,
    :func:`scipy.stats.wilcoxon`, exact for small samples without ties). With ``n`` runs the
    smallest two-sided p-value the exact test can give is ``2 / 2**n``: 6 runs or more are
    needed to reach 0.05.

    Parameters
    ----------
    rmse_runs : dict of str to list of float
        Per model the test RMSE of each run (``'SNet'`` and every name in ``nets``).
    nets : tuple of str, default=('NNet', 'nNNet')
    alpha : float, default=0.05

    Returns
    -------
    dict of str to dict
        Per net: ``n_runs``, ``snet_lower`` (runs where SNet's RMSE is lower),
        ``median_diff`` (median of SNet - net), ``statistic``, ``p_value`` (None when every
        difference is zero or there is one run), ``significant`` (``p_value < alpha``),
        ``min_p`` (``2 / 2**n``) and ``note``.
    """
    from scipy.stats import wilcoxon
    snet = np.asarray(rmse_runs['SNet'], dtype=np.float64)
    out = {}
    for net in nets:
        other = np.asarray(rmse_runs[net], dtype=np.float64)
        if other.shape != snet.shape:
            msg = (f'paired_tests (rmse_runs): {net} has {other.size} runs, SNet '
                   f'{snet.size}; the test pairs them by run')
            raise ValueError(msg)
        diff = snet - other
        entry = {'test': 'Wilcoxon signed-rank, two-sided', 'n_runs': int(diff.size),
                 'snet_lower': int(np.sum(diff < 0)),
                 'median_diff': float(np.median(diff)) if diff.size else None,
                 'statistic': None, 'p_value': None, 'significant': False,
                 'min_p': float(2.0 / 2.0 ** diff.size) if diff.size else None, 'note': ''}
        if diff.size < 2:
            entry['note'] = 'a paired test needs at least 2 runs'
        elif not np.any(diff):
            entry['note'] = 'every paired difference is zero'
        else:
            res = wilcoxon(snet, other, alternative='two-sided')
            entry['statistic'] = float(res.statistic)
            entry['p_value'] = float(res.pvalue)
            entry['significant'] = bool(res.pvalue < alpha)
            if entry['min_p'] >= alpha:
                entry['note'] = (f'{diff.size} runs cannot reach p < {alpha:g} '
                                 f'(smallest possible p {entry["min_p"]:.3g})')
        out[net] = entry
    return out


def action_id(protocol, params):
    """Return the action id of parameters ``params`` (e.g. ``(4, 4)`` or ``(50, 1.0)``)."""
    protocol = get_protocol(protocol)
    hit = np.flatnonzero(np.all(np.isclose(protocol.action_params, params), axis=1))
    if hit.size != 1:
        msg = f'action_id (params): protocol {protocol.name!r} has no action {tuple(params)}'
        raise ValueError(msg)
    return int(hit[0])


def _make_models(protocol, train, seed, tanh_max_iter=None):
    n_actions = int(train.n_actions)
    tanh_kw = {} if tanh_max_iter is None else {'max_iter': int(tanh_max_iter)}
    return {
        'NNet': LinearNNet(n_hidden=9, n_actions=n_actions),
        'nNNet': TanhNNet(n_hidden=9, n_actions=n_actions, random_state=seed, **tanh_kw),
        'identity': IdentityPredictor(n_actions=n_actions),
        'patch mean': PatchMeanPredictor(n_actions=n_actions),
        'oracle warp': OracleWarpPredictor(protocol, tuple(train.retina_shape)),
    }


def snet_example(model, protocol, test, extra_models=()):
    """Arrays of one fitted SNet for the figures, as JSON-friendly lists.

    ``extra_models`` (name, fitted model) pairs add their predictions to the strips.
    """
    protocol = get_protocol(protocol)
    strips = {'actions': [], 'labels': [], 'I0': [], 'I1': [], 'pred': {}}
    names = [('SNet', model)] + list(extra_models)
    idx = []
    for params in STRIP_ACTIONS.get(protocol.name, []):
        q = action_id(protocol, params)
        rows = np.flatnonzero(test.actions == q)
        if rows.size:
            idx.append(int(rows[0]))
            strips['actions'].append(q)
            strips['labels'].append(f'u = {_fmt_params(params)}')
    idx = np.array(idx, dtype=np.int64)
    if idx.size:
        strips['I0'] = to_list(test.I0[idx], 4)
        strips['I1'] = to_list(test.I1[idx], 4)
        for name, est in names:
            strips['pred'][name] = to_list(np.clip(est.predict(test.I0[idx], test.actions[idx]),
                                                   0, 1), 4)
    flows = []
    for params in FLOW_ACTIONS.get(protocol.name, []):
        q = action_id(protocol, params)
        flows.append({'action': q, 'params': [float(v) for v in params],
                      'label': f'u = {_fmt_params(params)}',
                      'Pq': to_list(model.predictors([q])[0])})
    return {'S': to_list(model.S_), 'M': to_list(model.M_), 'P': to_list(model.P_),
            'S_init': to_list(model.S_init_, 4), 'M_init': to_list(model.M_init_, 4),
            'retina_shape': [int(v) for v in model.retina_shape_],
            'history': model.history_, 'n_iter': int(model.n_iter_),
            'best_iter': int(model.best_iter_), 'strips': strips, 'flows': flows}


def _fmt_params(params):
    return '(' + ', '.join(f'{float(v):g}' for v in params) + ')'


def _compare_run(environment, env_size, seed, protocol, r, n_per_action, max_iter,
                 tanh_max_iter, prefix, say):
    """One run of :func:`run_compare` (a task of :class:`TaskRunner`: it may run in a worker).

    Returns ``{'record', 'per_pixel', 'example'}``; ``example`` is None except for run 0.
    """
    prot = get_protocol(protocol)
    env = load_environment(environment, size=env_size, seed=seed)
    seed_r = int(seed) + r

    def log(msg):
        say(prefix + msg)
    train, val, test = make_splits(env, prot, int(n_per_action), random_state=seed_r)
    log(f'{len(train)} train / {len(val)} val / {len(test)} test triplets')
    rec = {'run': r, 'seed': seed_r, 'rmse': {}, 'fit_s': {}, 'params': {}}
    snet, secs = fit_snet(train, val, seed=seed_r, max_iter=max_iter)
    fitted = {'SNet': snet}
    rec['fit_s']['SNet'] = secs
    log(f'SNet fitted in {secs:.1f} s ({snet.n_iter_} iterations, best {snet.best_iter_}), '
        f'test RMSE {snet.rmse(test.I0, test.I1, test.actions):.4f}')
    for name, est in _make_models(prot, train, seed_r, tanh_max_iter).items():
        secs = fit_timed(est, train, val)
        fitted[name] = est
        rec['fit_s'][name] = secs
        if name in NET_NAMES:
            log(f'{name} fitted in {secs:.1f} s, test RMSE '
                f'{est.rmse(test.I0, test.I1, test.actions):.4f}')
    per_pixel = {}
    for name, est in fitted.items():
        pred = est.predict(test.I0, test.actions)
        rec['rmse'][name] = float(np.sqrt(np.mean((pred - test.I1) ** 2)))
        rec['params'][name] = est.parameter_counts()
        if name in ('SNet', 'NNet'):
            per_pixel[name] = rmse_per_pixel(pred, test.I1)
    rec['snet_n_iter'] = int(snet.n_iter_)
    rec['snet_best_iter'] = int(snet.best_iter_)
    rec['snet_stopped'] = bool(snet.stopped_)
    rec['snet_beat_both'] = bool(rec['rmse']['SNet'] < min(rec['rmse']['NNet'],
                                                           rec['rmse']['nNNet']))
    comps = maps.rf_components(snet.S_, snet.retina_shape_)
    rec['rf_components'] = {str(k): int(v) for k, v in comps.items()}
    rec['rfs_contiguous'] = bool(maps.contiguous_rfs(snet.S_, snet.retina_shape_))
    rec['n_used_rfs'] = int(len(maps.used_rfs(snet.S_)))
    rec['fields'] = run_fields(snet, fitted['NNet'], test)   # for claims.compare_claims
    example = None
    if r == 0:
        example = snet_example(snet, prot, test, [('NNet', fitted['NNet']),
                                                  ('nNNet', fitted['nNNet'])])
        example['nnet_history'] = fitted['nNNet'].history_
    return {'record': rec, 'per_pixel': per_pixel, 'example': example}


def run_compare(protocol='xy', runs=FULL['runs'], seed=0, environment='texture',
                n_per_action=FULL['n_per_action'], max_iter=FULL['max_iter'], progress=None,
                env_size=1024, tanh_max_iter=None, runner=None):
    """Run the comparison experiment; return a JSON-serialisable dict.

    Parameters
    ----------
    protocol : {'xy', 'rz'}
    runs : int, default=10
    seed : int, default=0
        Run ``r`` uses seed ``seed + r`` for its data and models.
    environment : str or ndarray, default='texture'
        A built-in name (see :data:`snet_ros.sim.ENVIRONMENT_NAMES`) or an image path.
    n_per_action : int, default=100
        Training and test triplets per action (validation: half).
    max_iter : int, default=500
        SNet's iteration cap.
    progress : callable or Progress, optional
        Receives one line per run and model.
    env_size : int, default=1024
        Side of a built-in environment.
    tanh_max_iter : int, optional
        Cap on the nNNet's L-BFGS iterations (default: TanhNNet's own).
    runner : TaskRunner, optional
        Where the runs go (:class:`snet_ros.core.parallel.TaskRunner`: worker processes or a
        Dask cluster); default: one after another in this process. Each run keeps its seed,
        so the results do not depend on it.

    Returns
    -------
    result : dict
        ``settings``; ``models[name]`` with ``rmse_mean``, ``rmse_std`` (sample sd, ddof=1),
        ``rmse_runs``, ``params_all``, ``params_nonzero``, ``params_ge_1e-3`` (means over runs;
        ``*_runs`` lists per run), ``fit_s_runs``; ``runs`` (per run: RMSEs, times, SNet
        iterations, ``snet_beat_both``, ``rf_components``, ``rfs_contiguous``); ``summary``
        counts; ``paired_tests`` (:func:`paired_tests`: SNet against each net over the runs);
        ``per_pixel_rmse`` (mean over runs of each run's per-pixel RMSE) for SNet and
        NNet; ``example`` (run 0's SNet for the figures); ``paper`` and ``prototype`` values.
    """
    prot = get_protocol(protocol)
    if not isinstance(runs, (int, np.integer)) or runs < 1:
        msg = f'run_compare (runs): expected an int >= 1, got {runs!r}'
        raise ValueError(msg)
    progress = progress if isinstance(progress, Progress) else Progress(progress)
    t_start = time.perf_counter()
    env = load_environment(environment, size=env_size, seed=seed)
    runner = runner if runner is not None else TaskRunner()
    spec = task_environment(environment, env)
    tasks = [(spec, env_size, seed, prot.name, r, int(n_per_action), max_iter,
              tanh_max_iter, f'compare {prot.name} run {r + 1}/{runs} (seed {int(seed) + r}): ')
             for r in range(int(runs))]
    outputs = runner.map(_compare_run, tasks, say=progress)
    records = [out['record'] for out in outputs]
    per_pixel = {name: [out['per_pixel'][name] for out in outputs] for name in ('SNet', 'NNet')}
    example = outputs[0]['example']
    models = {}
    for name in MODEL_NAMES:
        vals = [rec['rmse'][name] for rec in records]
        mean, sd = mean_sd(vals)
        entry = {'rmse_mean': mean, 'rmse_std': sd, 'rmse_runs': vals,
                 'fit_s_runs': [rec['fit_s'][name] for rec in records]}
        for key in ('all', 'nonzero', 'ge_1e-3'):
            counts = [rec['params'][name][key] for rec in records]
            entry[f'params_{key}'] = float(np.mean(counts))
            entry[f'params_{key}_runs'] = counts
        models[name] = entry
    summary = {'runs': len(records),
               'snet_beat_both': sum(rec['snet_beat_both'] for rec in records),
               'rfs_contiguous': sum(rec['rfs_contiguous'] for rec in records),
               'wall_s': time.perf_counter() - t_start}
    for rec in records:
        del rec['params']
    settings = {'protocol': prot.name, 'runs': int(runs), 'seed': int(seed),
                'seeds': [rec['seed'] for rec in records],
                'environment': environment_label(environment), 'env_size': int(env.shape[0]),
                'n_per_action': {'train': int(n_per_action), 'val': max(1, int(n_per_action) // 2),
                                 'test': int(n_per_action)},
                'n_sensors': 9, 'n_motors': 9, 'n_hidden': 9, 'snet_max_iter': int(max_iter),
                'tanh_max_iter': tanh_max_iter,
                'version': package_version()}
    tests = paired_tests({name: models[name]['rmse_runs'] for name in NET_NAMES})
    return {'experiment': 'compare', 'settings': settings, 'models': models, 'runs': records,
            'summary': summary, 'paired_tests': tests,
            'per_pixel_rmse': {k: to_list(np.mean(v, axis=0)) for k, v in per_pixel.items()},
            'example': example, 'paper': PAPER[prot.name], 'prototype': PROTOTYPE[prot.name]}
