# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Adaptation to a change of environment: online learning against periodic batch retraining.

Issue 6 ("Online learning"). The simulated agent (ActXY protocol, 81 moves) has an SNet fitted
offline on environment A. It then streams triplets from A and, mid-run, from environment B.
Two learners receive the same stream:

- **online**: :class:`snet_ros.core.online.OnlineSNet` started by ``from_batch`` from the A
  model, its buffer preloaded with A's training triplets; one ``partial_fit`` per triplet.
- **periodic batch**: every ``retrain_every`` triplets an :class:`SNet` is refitted from
  scratch (same seed) on the last ``retrain_window`` triplets; in between the last fit predicts.

Every ``eval_every`` triplets both are scored on a held-out test set of the *current*
environment. The target is a model fitted offline on B (``SNet.fit`` on B's training set with
early stopping on B's validation set): a learner has *recovered* once its test RMSE is within
``tolerance`` (10%) of that model's. Reported per learner: the B triplets until the first
evaluation within the target (``first``) and until the evaluation after which it stays within
(``settled``), the final RMSE and the compute time spent learning.

A second check (``plateau``) keeps the online solver honest: with ``forgetting=1`` and a buffer
holding the whole training set, fed that set several times, the online model should approach
the batch solver's plateau RMSE on the same data; the gap is reported per pass and after
idle-time refinement, for both periodic steps (``s_block`` 'S' and 'joint').

Run: ``python -m snet_ros.experiments.adaptation [--quick] [--json OUT]``. Everything is drawn
from ``--seed``, so a run is reproducible (up to the timings).
"""

import argparse
from collections import deque
import copy
import json
import logging
import math
import sys
import time
import warnings

import numpy as np

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.core.online import OnlineSNet
from snet_ros.sim import get_environment, make_triplets

__all__ = ['FULL', 'QUICK', 'run_adaptation', 'run_plateau_check', 'recovery', 'main']

_LOG = logging.getLogger(__name__)

#: The full experiment (minutes on one core).
FULL = {
    'adaptation': {'n_before': 1000, 'n_after': 4000, 'eval_every': 100,
                   'n_offline_per_action': 37, 'offline_max_iter': 400,
                   'n_test_per_action': 5, 'retrain_every': 500, 'retrain_window': 3000,
                   'retrain_max_iter': 60, 'refine_every': 10},
    'plateau': {'n_per_action': 25, 'passes': 6, 'batch_max_iter': 400, 'refine_rounds': 400},
}
#: ``--quick``: a smoke run of the same pipeline (about a minute).
QUICK = {
    'adaptation': {'n_before': 200, 'n_after': 1200, 'eval_every': 100,
                   'n_offline_per_action': 12, 'offline_max_iter': 60,
                   'n_test_per_action': 3, 'retrain_every': 400, 'retrain_window': 1000,
                   'retrain_max_iter': 15, 'online_params': {'buffer_size': 1000},
                   'refine_every': 10},
    'plateau': {'n_per_action': 8, 'passes': 3, 'batch_max_iter': 60, 'refine_rounds': 10},
}


def _fit_snet(I0, I1, actions, validation=None, **params):
    # the patience rule alone, as its reported runs were measured (see _common.fit_snet)
    params.setdefault('plateau_tol', None)
    model = SNet(**params)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        model.fit(I0, I1, actions, validation=validation)
    return model


def _warm_fit(model, train, val, solver, max_iter):
    """Run the batch solver from ``model``'s parameters (not from scratch) on ``train``.

    It uses the same solver, settings and early stopping, started where the online learner
    starts after the switch.
    """
    warm = copy.deepcopy(model)
    warm.max_iter, warm.solver, warm.warm_start = max_iter, solver, True
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        return warm.fit(train.I0, train.I1, train.actions,
                        validation=(val.I0, val.I1, val.actions))


def _take(triplets, n):
    return triplets.I0[:n], triplets.I1[:n], triplets.actions[:n]


def _draw(env, n, retina_shape, rng):
    """At least ``n`` triplets (whole rounds of the 81 actions, random order)."""
    return make_triplets(env, 'xy', max(1, -(-n // 81)), retina_shape, rng)


def recovery(curve, reference, tolerance=0.10):
    """Triplets after the switch until an RMSE curve is within ``tolerance`` of ``reference``.

    Parameters
    ----------
    curve : list of (int, float)
        ``(triplets since the switch, test RMSE)``, in increasing order.
    reference : float
        The offline model's test RMSE.

    Returns
    -------
    dict
        ``first``: the first ``t`` with ``rmse <= (1 + tolerance) * reference``; ``settled``: the
        first ``t`` from which every later point is within; None when never.
    """
    target = (1.0 + tolerance) * reference
    within = [rmse <= target for _, rmse in curve]
    first = next((t for (t, _), ok in zip(curve, within) if ok), None)
    settled = None
    for k in range(len(curve) - 1, -1, -1):
        if not within[k]:
            break
        settled = curve[k][0]
    return {'target': target, 'first': first, 'settled': settled}


def run_adaptation(env_a='texture', env_b='dstripes', *, env_size=512, retina_shape=(15, 15),
                   n_sensors=9, n_motors=9, n_before=1000, n_after=4000, eval_every=100,
                   n_offline_per_action=37, offline_max_iter=400, n_test_per_action=5,
                   retrain_every=500, retrain_window=3000, retrain_max_iter=60,
                   retrain_solver='fast', offline_solvers=('fast', 'alternating'),
                   warm_max_iter=150, online_params=None, refine_every=0, tolerance=0.10,
                   seed=0, progress=None):
    """Stream A then B to an online and a periodically retrained SNet; see the module docstring.

    Parameters
    ----------
    env_a, env_b : str or ndarray
        Environments (built-in names, image paths or arrays, see
        :func:`snet_ros.sim.get_environment`); built-in ones are generated with seeds
        ``seed`` and ``seed + 1``.
    n_before, n_after : int
        Triplets streamed from A, then from B.
    eval_every : int
        Triplets between evaluations on the current environment's test set.
    n_offline_per_action : int
        Training triplets per action of the offline models (half as many for validation).
    retrain_every, retrain_window, retrain_max_iter : int
        The periodic batch learner's schedule, window and iteration cap.
    retrain_solver : str, default='fast'
        ``SNet(solver=...)`` of the periodic batch learner.
    offline_solvers : tuple of str, default=('fast', 'alternating')
        The offline models of A and B are fitted with each of these ``SNet`` solvers and the one
        with the lowest test RMSE is kept: the target is the best offline model we can fit, not
        a solver's bad day.
    warm_max_iter : int or None, default=150
        Also fit B's training set with each of those solvers started from A's model, not from
        scratch (the basin both learners start in after the switch), with this iteration cap;
        None skips it.
    online_params : dict, optional
        Extra :class:`OnlineSNet` arguments (``buffer_size`` defaults to ``retrain_window``).
    refine_every : int, default=0
        If positive, a third learner is the online one plus one idle-time
        :meth:`OnlineSNet.refine` round after every ``refine_every`` triplets (at 2 Hz the
        learner is idle ~490 ms of every 500).
    progress : callable, optional
        Called with progress strings.

    Returns
    -------
    dict
        JSON-friendly results: ``config``, ``reference``, ``online``, ``online_refine`` (None
        without ``refine_every``) and ``batch`` (each with ``curve``, ``recovery``,
        ``final_rmse``, ``learn_s``), and the update latencies.
    """
    say = progress or (lambda msg: _LOG.info('%s', msg))
    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in retina_shape)
    envs = [get_environment(env_a, size=env_size, random_state=seed),
            get_environment(env_b, size=env_size, random_state=seed + 1)]
    offline, tests, streams = [], [], []
    for env in envs:
        train = _draw(env, 81 * n_offline_per_action, shape, rng)
        val = _draw(env, 81 * max(1, n_offline_per_action // 2), shape, rng)
        offline.append((train, val))
        tests.append(_draw(env, 81 * n_test_per_action, shape, rng))
    streams = [_draw(envs[0], n_before, shape, rng), _draw(envs[1], n_after, shape, rng)]
    snet_params = {'n_sensors': n_sensors, 'n_motors': n_motors, 'n_actions': 81,
                   'retina_shape': shape, 'random_state': seed,
                   # the random start OnlineSNet also uses, and the one the reported runs used
                   'init': 'partition'}

    fitted, ref_rmse, fit_s, offline_runs = [], [], [], []
    for k, (train, val) in enumerate(offline):
        best = None
        for solver in offline_solvers:
            t0 = time.perf_counter()
            model = _fit_snet(train.I0, train.I1, train.actions,
                              validation=(val.I0, val.I1, val.actions),
                              max_iter=offline_max_iter, solver=solver, **snet_params)
            seconds = time.perf_counter() - t0
            err = model.rmse(tests[k].I0, tests[k].I1, tests[k].actions)
            offline_runs.append({'env': 'AB'[k], 'solver': solver, 'test_rmse': float(err),
                                 'n_iter': int(model.n_iter_), 'fit_s': float(seconds)})
            say(f'offline model on {"AB"[k]} (solver {solver!r}): test RMSE {err:.4f} '
                f'({model.n_iter_} iterations, {seconds:.0f} s)')
            if best is None or err < best[1]:
                best = (model, err, seconds)
        fitted.append(best[0])
        ref_rmse.append(best[1])
        fit_s.append(best[2])
    model_a = fitted[0]
    jump = model_a.rmse(tests[1].I0, tests[1].I1, tests[1].actions)
    say(f'model A on B before adapting: {jump:.4f}')
    warm_runs = []
    for solver in (offline_solvers if warm_max_iter else ()):
        t0 = time.perf_counter()
        warm = _warm_fit(model_a, *offline[1], solver, warm_max_iter)
        err = warm.rmse(tests[1].I0, tests[1].I1, tests[1].actions)
        warm_runs.append({'solver': solver, 'test_rmse': float(err), 'n_iter': int(warm.n_iter_),
                          'fit_s': time.perf_counter() - t0})
        say(f"batch solver {solver!r} on B started from A's model: {err:.4f} "
            f'({warm.n_iter_} iterations)')

    X = np.concatenate([_take(streams[0], n_before)[0], _take(streams[1], n_after)[0]])
    Y = np.concatenate([_take(streams[0], n_before)[1], _take(streams[1], n_after)[1]])
    acts = np.concatenate([_take(streams[0], n_before)[2], _take(streams[1], n_after)[2]])
    n_total = n_before + n_after
    eval_at = sorted(set(range(0, n_total + 1, eval_every)) | {n_before, n_total})

    def score(model, t):
        test = tests[0] if t < n_before else tests[1]
        return model.rmse(test.I0, test.I1, test.actions)

    train_a = offline[0][0]
    # -- online (and online with idle-time refinement) ------------------------------------------
    params = {'buffer_size': retrain_window, **(online_params or {})}

    def stream_online(every):
        learner = OnlineSNet.from_batch(model_a, train_a.I0, train_a.I1, train_a.actions,
                                        **params)
        curve, update_ms, refine_ms, t_learn = [], [], [], 0.0
        for t in range(n_total + 1):
            if t in eval_at:
                curve.append((t, score(learner, t)))
            if t == n_total:
                break
            t0 = time.perf_counter()
            learner.partial_fit(X[t], Y[t], int(acts[t]))
            dt = time.perf_counter() - t0
            update_ms.append(1e3 * dt)
            if every and (t + 1) % every == 0:
                t1 = time.perf_counter()
                learner.refine()
                refine_ms.append(1e3 * (time.perf_counter() - t1))
            t_learn += time.perf_counter() - t0
            if (t + 1) % 1000 == 0:
                say(f'online{" + refine" if every else ""}: {t + 1} triplets, test RMSE '
                    f'{score(learner, t + 1):.4f}')
        return learner, curve, update_ms, refine_ms, t_learn

    online, curve_on, update_ms, _, online_s = stream_online(0)
    refined = stream_online(refine_every) if refine_every else None

    # -- periodic batch retraining ----------------------------------------------------------------
    window = deque(zip(train_a.I0, train_a.I1, train_a.actions), maxlen=retrain_window)
    model, curve_b, retrain_s = model_a, [], []
    for t in range(n_total + 1):
        if t > 0 and t % retrain_every == 0:
            wx, wy, wa = (np.array(v) for v in zip(*window))
            t0 = time.perf_counter()
            model = _fit_snet(wx, wy, wa, max_iter=retrain_max_iter, solver=retrain_solver,
                              **snet_params)
            retrain_s.append(time.perf_counter() - t0)
            say(f'batch: retrained at {t} triplets in {retrain_s[-1]:.1f} s, '
                f'test RMSE {score(model, t):.4f}')
        if t in eval_at:
            curve_b.append((t, score(model, t)))
        if t == n_total:
            break
        window.append((X[t], Y[t], acts[t]))

    def summary(curve, learn_s):
        after = [(t - n_before, r) for t, r in curve if t >= n_before]
        before = [r for t, r in curve if t < n_before] or [curve[0][1]]
        return {'curve': [[int(t), float(r)] for t, r in curve],
                'recovery': recovery(after, ref_rmse[1], tolerance),
                'recovery_at': {f'{tol:g}': recovery(after, ref_rmse[1], tol)
                                for tol in sorted({tolerance, 0.25, 0.5})},
                'rmse_before_switch': float(before[-1]),
                'final_rmse': float(curve[-1][1]), 'learn_s': float(learn_s)}

    ms = np.asarray(update_ms)
    return {
        'config': {'env_a': _label(env_a), 'env_b': _label(env_b), 'env_size': env_size,
                   'retina_shape': list(shape), 'n_sensors': n_sensors, 'n_motors': n_motors,
                   'n_before': n_before, 'n_after': n_after, 'eval_every': eval_every,
                   'n_offline_per_action': n_offline_per_action,
                   'offline_max_iter': offline_max_iter, 'n_test_per_action': n_test_per_action,
                   'retrain_every': retrain_every, 'retrain_window': retrain_window,
                   'retrain_max_iter': retrain_max_iter, 'retrain_solver': retrain_solver,
                   'offline_solvers': list(offline_solvers),
                   'online_params': online.get_params(),
                   'refine_every': refine_every, 'tolerance': tolerance, 'seed': seed},
        'reference': {'offline_a_rmse': float(ref_rmse[0]), 'offline_b_rmse': float(ref_rmse[1]),
                      'offline_fit_s': [float(v) for v in fit_s], 'offline_runs': offline_runs,
                      'warm_runs': warm_runs,
                      'model_a_on_b_rmse': float(jump)},
        'online': {**summary(curve_on, online_s),
                   'update_ms': {'p50': float(np.percentile(ms, 50)),
                                 'p99': float(np.percentile(ms, 99)), 'max': float(ms.max())},
                   'memory_bytes': online.memory_bytes()},
        'online_refine': None if refined is None else {
            **summary(refined[1], refined[4]),
            'refine_ms': {'p50': float(np.percentile(refined[3], 50)),
                          'p99': float(np.percentile(refined[3], 99))} if refined[3] else None},
        'batch': {**summary(curve_b, sum(retrain_s)),
                  'retrain_s': [float(v) for v in retrain_s]},
    }


def run_plateau_check(env='texture', *, env_size=512, retina_shape=(15, 15), n_sensors=9,
                      n_motors=9, n_per_action=25, passes=6, batch_max_iter=400, batch_size=20,
                      batch_solvers=('fast', 'alternating'), online_params=None,
                      s_blocks=('S', 'joint'), refine_rounds=0, refine_tol=1e-4,
                      refine_patience=5, seed=0, progress=None):
    """Compare the online learner, fed ``passes`` times, with the batch solver's plateau.

    The online learner runs with ``forgetting=1`` and an all-holding buffer and is fed the
    training set ``passes`` times; the batch plateau is on the same data.

    The batch model is fitted with early stopping on a validation set, once per solver in
    ``batch_solvers``, and the lowest test RMSE is the plateau; all are scored on a test set.
    The online model starts from scratch (same seed) and gets the training set in mini-batches
    of ``batch_size`` (one P/M step per call, an S step every ``s_every`` triplets). Then it
    spends up to ``refine_rounds`` idle-time rounds (:meth:`OnlineSNet.refine`) on its buffer,
    stopping once ``refine_patience`` rounds in a row have not improved the best buffer RMSE by
    a relative ``refine_tol`` (the batch solver's stopping rule, on the training loss).

    Returns
    -------
    dict
        ``batch_rmse`` and ``online_runs``, one per ``s_blocks`` entry (the online learner's
        periodic step, :class:`OnlineSNet` ``s_block``): ``online_rmse`` (per pass), ``gap``
        (``online / batch - 1`` per pass), ``refined_rmse`` and ``refined_gap`` after the
        refinement rounds (None without any), ``n_refine_rounds``.
    """
    say = progress or (lambda msg: _LOG.info('%s', msg))
    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in retina_shape)
    scene = get_environment(env, size=env_size, random_state=seed)
    train = make_triplets(scene, 'xy', n_per_action, shape, rng)
    val = make_triplets(scene, 'xy', max(1, n_per_action // 2), shape, rng)
    test = make_triplets(scene, 'xy', n_per_action, shape, rng)
    args = (test.I0, test.I1, test.actions)
    batch_runs = []
    for solver in batch_solvers:
        t0 = time.perf_counter()
        batch = _fit_snet(train.I0, train.I1, train.actions,
                          validation=(val.I0, val.I1, val.actions), n_sensors=n_sensors,
                          n_motors=n_motors, n_actions=81, max_iter=batch_max_iter,
                          solver=solver, init='partition', random_state=seed)
        batch_runs.append({'solver': solver, 'test_rmse': float(batch.rmse(*args)),
                           'n_iter': int(batch.n_iter_), 'fit_s': time.perf_counter() - t0})
        say(f"plateau: batch SNet ({solver!r}) {batch_runs[-1]['test_rmse']:.4f} "
            f"({batch.n_iter_} iterations, {batch_runs[-1]['fit_s']:.0f} s)")
    batch_rmse = min(r['test_rmse'] for r in batch_runs)
    n = train.actions.shape[0]
    runs = []
    for block in s_blocks:
        params = {'forgetting': 1.0, 'buffer_size': n, 'warmup': 0, **(online_params or {}),
                  's_block': block}
        online = OnlineSNet(n_sensors, n_motors, n_actions=81, retina_shape=shape,
                            random_state=seed, **params)
        per_pass = []
        t0 = time.perf_counter()
        for k in range(passes):
            for lo in range(0, n, batch_size):
                online.partial_fit(train.I0[lo:lo + batch_size], train.I1[lo:lo + batch_size],
                                   train.actions[lo:lo + batch_size])
            per_pass.append(online.rmse(*args))
            say(f'plateau: online (s_block {block!r}) pass {k + 1}: {per_pass[-1]:.4f} '
                f'({per_pass[-1] / batch_rmse - 1:+.1%} vs batch)')
        online_s = time.perf_counter() - t0
        rounds, best, stale = 0, math.inf, 0
        while rounds < refine_rounds and stale < refine_patience:
            online.refine()
            rounds += 1
            current = online.history_[-1]['buffer_rmse']
            if current < best * (1.0 - refine_tol):
                best, stale = current, 0
            else:
                stale += 1
        refined = float(online.rmse(*args)) if rounds else None
        if rounds:
            say(f'plateau: online (s_block {block!r}) after {rounds} idle-time refinement '
                f'rounds: {refined:.4f} ({refined / batch_rmse - 1:+.1%} vs batch)')
        runs.append({'s_block': block, 'online_params': online.get_params(),
                     'online_rmse': [float(v) for v in per_pass],
                     'gap': [float(v / batch_rmse - 1.0) for v in per_pass],
                     'online_s': float(online_s), 'refined_rmse': refined,
                     'n_refine_rounds': rounds,
                     'refine_s': float(time.perf_counter() - t0 - online_s),
                     'refined_gap': None if refined is None else float(refined / batch_rmse - 1)})
    return {'config': {'env': _label(env), 'n_per_action': n_per_action, 'passes': passes,
                       'batch_size': batch_size, 'seed': seed},
            'batch_rmse': float(batch_rmse), 'batch_runs': batch_runs, 'online_runs': runs}


def _label(spec):
    return f'array {spec.shape}' if isinstance(spec, np.ndarray) else str(spec)


def _fmt_t(value, n_after):
    return f'{value}' if value is not None else f'> {n_after}'


def format_report(res, plateau=None):
    """Format the printed summary of :func:`run_adaptation` (and :func:`run_plateau_check`)."""
    c, ref = res['config'], res['reference']
    rows = [f"Adaptation {c['env_a']} -> {c['env_b']} ({c['retina_shape'][0]}x"
            f"{c['retina_shape'][1]}, {c['n_sensors']} RFs, {c['n_motors']} MFs, ActXY, "
            f"seed {c['seed']}): {c['n_before']} triplets from A, then {c['n_after']} from B",
            f"offline SNet on A: {ref['offline_a_rmse']:.4f}; on B: {ref['offline_b_rmse']:.4f}"
            f" (target within {c['tolerance']:.0%}: "
            f"{res['online']['recovery']['target']:.4f}); A's model on B: "
            f"{ref['model_a_on_b_rmse']:.4f}",
            'offline fits (the best per environment is kept): ' + '; '.join(
                f"{r['env']} {r['solver']} {r['test_rmse']:.4f} ({r['n_iter']} it, "
                f"{r['fit_s']:.0f} s)" for r in ref['offline_runs']),
            ]
    if ref['warm_runs']:
        rows.append("the batch solver on B's training set started from A's model (where both "
                    'learners start): ' + '; '.join(
                        f"{r['solver']} {r['test_rmse']:.4f} ({r['n_iter']} it)"
                        for r in ref['warm_runs']))
    rows.append(f"{'learner':<16}{'first':>8}{'settled':>9}{'before':>9}{'final':>9}"
                f"{'learn s':>9}")
    learners = [('online', 'online', 'online'), ('batch', 'periodic batch', 'batch')]
    if res.get('online_refine'):
        learners.insert(1, ('online_refine', 'online + refine', 'online + refine'))
    for name, label, _ in learners:
        r = res[name]
        rows.append(f"{label:<16}{_fmt_t(r['recovery']['first'], c['n_after']):>8}"
                    f"{_fmt_t(r['recovery']['settled'], c['n_after']):>9}"
                    f"{r['rmse_before_switch']:>9.4f}{r['final_rmse']:>9.4f}"
                    f"{r['learn_s']:>9.1f}")
    for name, label, _ in learners:
        rows.append(f'{label} within ' + ', '.join(
            f"{float(tol):.0%}: first {_fmt_t(r['first'], c['n_after'])}, settled "
            f"{_fmt_t(r['settled'], c['n_after'])}"
            for tol, r in res[name]['recovery_at'].items()))
    u = res['online']['update_ms']
    p = c['online_params']
    rows.append(f"(first/settled: B triplets until within the target; online: forgetting "
                f"{p['forgetting']}, buffer {p['buffer_size']}, S every {p['s_every']} x "
                f"{p['s_steps']}; update p50 {u['p50']:.1f} ms, p99 {u['p99']:.1f} ms; batch: "
                f"refit every {c['retrain_every']} on the last {c['retrain_window']}, "
                f"{c['retrain_max_iter']} iterations, solver {c['retrain_solver']!r})")
    curves = [res[name]['curve'] for name, _, _ in learners]
    rows.append(f"{'t':>6}" + ''.join(f'{column:>17}' for _, _, column in learners))
    for points in zip(*curves):
        t = points[0][0]
        mark = ' <- switch' if t == c['n_before'] else ''
        rows.append(f'{t:>6}' + ''.join(f'{r:>17.4f}' for _, r in points) + mark)
    if res.get('online_refine'):
        r = res['online_refine']
        timing = (f"; a round p50 {r['refine_ms']['p50']:.0f} ms, p99 "
                  f"{r['refine_ms']['p99']:.0f} ms" if r['refine_ms'] else '')
        rows.append(f"(online + refine: one OnlineSNet.refine round after every "
                    f"{c['refine_every']} triplets{timing})")
    if plateau is not None:
        pc = plateau['config']
        for run in plateau['online_runs']:
            rows.append(f"honesty (s_block {run['s_block']!r}): online (forgetting 1, buffer = "
                        f"all {pc['n_per_action']}x81 triplets) after {pc['passes']} passes: "
                        f"{run['online_rmse'][-1]:.4f} vs best batch plateau "
                        f"{plateau['batch_rmse']:.4f} ({run['gap'][-1]:+.1%}); per pass: "
                        + ', '.join(f'{g:+.1%}' for g in run['gap']))
            if run['refined_rmse'] is not None:
                rows.append(f"  then {run['n_refine_rounds']} idle-time refinement rounds on "
                            f"the buffer ({run['refine_s']:.0f} s): {run['refined_rmse']:.4f} "
                            f"({run['refined_gap']:+.1%})")
    return '\n'.join(rows)


def main(args=None):
    parser = argparse.ArgumentParser(
        prog='python -m snet_ros.experiments.adaptation',
        description='Online SNet vs periodic batch retraining after a change of environment.')
    parser.add_argument('--quick', action='store_true', help='small smoke-run settings')
    parser.add_argument('--json', default=None, help='write the results to this JSON file')
    parser.add_argument('--env-a', default='texture')
    parser.add_argument('--env-b', default='dstripes')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--retrain-solver', default='fast',
                        help="SNet solver of the periodic batch learner (default 'fast')")
    parser.add_argument('--refine-every', type=int, default=None,
                        help='triplets between idle-time refine rounds of the third learner '
                             '(0: no third learner; default 10)')
    parser.add_argument('--s-block', choices=('S', 'joint'), default=None,
                        help="the online learners' periodic step (OnlineSNet s_block; default: "
                             "the OnlineSNet default)")
    parser.add_argument('--no-plateau', action='store_true', help='skip the honesty check')
    opts = parser.parse_args(args)
    settings = QUICK if opts.quick else FULL
    adaptation_settings = dict(settings['adaptation'])
    plateau_settings = dict(settings['plateau'])
    if opts.refine_every is not None:
        adaptation_settings['refine_every'] = opts.refine_every
    if opts.s_block is not None:
        adaptation_settings['online_params'] = {**adaptation_settings.get('online_params', {}),
                                                's_block': opts.s_block}
        plateau_settings['s_blocks'] = (opts.s_block,)

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    res = run_adaptation(opts.env_a, opts.env_b, seed=opts.seed, progress=progress,
                         retrain_solver=opts.retrain_solver, **adaptation_settings)
    plateau = None
    if not opts.no_plateau:
        plateau = run_plateau_check(opts.env_a, seed=opts.seed, progress=progress,
                                    **plateau_settings)
    print(format_report(res, plateau))
    if opts.json:
        with open(opts.json, 'w') as f:
            json.dump({'adaptation': res, 'plateau': plateau}, f, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
