# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: how the SNet solver's cost grows with Ns, n_sensors and the number of triplets.

Usage::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python bench/bench_scaling.py [--quick] [--plateau]
    python bench/bench_scaling.py --threads          # all cores: scipy BLAS pinned or not
    python bench/bench_scaling.py --target 32 [--environment PATH]   # issue 6's targets,
    python bench/bench_scaling.py --target 64 [--environment PATH]   # all cores

For each configuration (ExpXY on the built-in texture, seed 0) it times one loss-and-gradient
evaluation of the joint solver (median of repeats), split into the two image products (codes
``[X; Y] S^T`` and back-projection ``C^T [X; Y]``, ``2 n Ns ns`` multiply-adds each) and the rest
(per-action code products and P/M gradients, ``O(n ns^2 + Nm nm ns^2)``), and the P/M-block
set-up of one outer iteration (Lipschitz constants, M Hessians: ``O(Nm nm ns^3)``). Each sweep
varies one of ``Ns``, ``n_sensors`` and the number of triplets; the fitted growth exponent is
the least-squares slope of log(time) on log(size). ``--plateau`` also fits SNet along the same
three axes and reports the time per iteration and to within 1% of the best validation RMSE,
with their growth exponents (slow).

``--threads`` times a short 32x32 / 36 RF / 16 MF fit twice in one process, with scipy's own
OpenBLAS pinned to one thread during the solves (the default, :mod:`snet_ros.core._threads`) and
without, and prints the ratio; run it without thread limits. ``--target 32`` and ``--target 64``
run issue 6's two problems (32x32 / 36 / 16 with a 60 s budget, 64x64 / 100 / 25 with 600 s) on
ExpXY over ``--environment`` (default: the built-in texture), against the linear NNet with as
many hidden units as RFs and the patch mean, and print the validation curve, the time to within
1% of the run's best validation RMSE, the test RMSEs and the peak resident memory.

The paper states ``O(nm ns^2 + ns Ns)`` per sample for a prediction; fitting adds the factor
``n`` (samples) and the gradient's back-projection, so the expected per-evaluation cost is
``~4 n Ns ns`` (the image products) plus ``n ns^2`` and ``Nm nm ns^2`` terms.
"""

import argparse
import contextlib
import math
import resource
import time
import warnings

import numpy as np

from snet_ros.core import _solver
from snet_ros.core.baselines import LinearNNet, PatchMeanPredictor
from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.sim import get_environment, make_environment, make_splits


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def measure(env, side, ns, nm, n_per, repeats):
    """Per-evaluation timings (s) for a ``side x side`` retina, ``ns`` RFs, ``nm`` MFs."""
    train, _, _ = make_splits(env, 'xy', n_per, retina_shape=(side, side), random_state=0)
    data = _solver.prepare_data(train.I0, train.I1, train.actions, 81, dtype=np.float32)
    rng = np.random.default_rng(0)
    state = _solver.init_state(side * side, 81, ns, nm, rng, s_norm=np.sqrt(ns), m_norm=9.0)
    state.P = rng.random(state.P.shape) / ns
    S, M, P = state.S, state.M, state.P
    C = rng.random((2 * data.n_samples, ns))
    t_eval = _median_time(lambda: _solver.loss_and_grads(S, M, P, data), repeats)
    t_codes = _median_time(lambda: data.codes(S), repeats)
    t_back = _median_time(lambda: data.back_project(C), repeats)
    t_setup = _median_time(lambda: _solver._block_scales(state, data), 1) - 2 * t_eval
    return {'Ns': side * side, 'ns': ns, 'nm': nm, 'n': data.n_samples, 'eval': t_eval,
            'codes': t_codes, 'back': t_back, 'rest': max(t_eval - t_codes - t_back, 0.0),
            'setup': max(t_setup, 0.0)}


def _slope(x, y):
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def _table(title, columns, rows):
    """Print ``rows`` (dicts) under ``title``; ``columns`` are ``(header, key, width, format)``."""
    print(f'\n{title}')
    head = ''.join(f'{header:>{width}}' for header, _, width, _ in columns)
    print(head)
    print('-' * len(head))
    for r in rows:
        print(''.join(f'{r[key]:>{width}{fmt}}' for _, key, width, fmt in columns))


def sweep(name, key, rows):
    ms = [{**r, **{k: 1e3 * r[k] for k in ('eval', 'codes', 'back', 'rest', 'setup')}}
          for r in rows]
    _table(f'sweep over {name}',
           [('Ns', 'Ns', 6, ''), ('ns', 'ns', 5, ''), ('nm', 'nm', 5, ''), ('n', 'n', 7, ''),
            ('eval ms', 'eval', 10, '.2f'), ('codes', 'codes', 9, '.2f'),
            ('back', 'back', 9, '.2f'), ('rest', 'rest', 9, '.2f'),
            ('P/M setup', 'setup', 11, '.2f')], ms)
    x = [r[key] for r in rows]
    if len(set(x)) < 2:      # one size: no growth to fit
        return
    parts = ', '.join(f'{part} {_slope(x, [max(r[part], 1e-6) for r in rows]):.2f}'
                      for part in ('eval', 'codes', 'back', 'rest', 'setup'))
    print(f'growth exponents in {key}: {parts}')


def _within_1pct(curve):
    """``(best, first time within 1% of it)`` of a ``[(time_s, val_rmse)]`` curve."""
    best = min(v for _, v in curve)
    return best, next(t for t, v in curve if v <= 1.01 * best)


def plateau_row(env, side, ns, n_per):
    """Fit SNet (defaults, 9 MFs) and time it to within 1% of its best validation RMSE."""
    train, val, _ = make_splits(env, 'xy', n_per, retina_shape=(side, side), random_state=0)
    model, curve, total = _fit_curve(train, val, ns, 9, max_iter=150)
    best, hit = _within_1pct(curve)
    return {'Ns': side * side, 'ns': ns, 'n': train.I0.shape[0], 'best': best, 'hit': hit,
            'iters': model.n_iter_, 'total': total, 'per_iter': total / model.n_iter_}


def plateau_sweep(name, key, rows):
    _table(f'time to plateau over {name} (SNet defaults, 9 MFs)',
           [('Ns', 'Ns', 6, ''), ('ns', 'ns', 5, ''), ('n', 'n', 7, ''),
            ('best val', 'best', 10, '.5f'), ('t->1% s', 'hit', 9, '.2f'),
            ('iters', 'iters', 7, ''), ('total s', 'total', 9, '.2f'),
            ('s/iter', 'per_iter', 8, '.3f')], rows)
    x = [r[key] for r in rows]
    if len(set(x)) >= 2:
        print(f'growth exponents in {key}: time to 1% '
              f'{_slope(x, [r["hit"] for r in rows]):.2f}, per iteration '
              f'{_slope(x, [r["per_iter"] for r in rows]):.2f}')


def plateau_times(env, quick):
    """Time to plateau against Ns, n_sensors and the number of triplets."""
    if quick:
        sides, sensors, n_pers, n_base = (9, 15), (4, 9), (10, 20), 20
    else:
        sides, sensors, n_pers, n_base = (9, 15, 23, 32), (4, 9, 16, 36), (25, 50, 100, 200), 100
    plateau_sweep(f'Ns (ns=9, {n_base} per action)', 'Ns',
                  [plateau_row(env, side, 9, n_base) for side in sides])
    plateau_sweep('n_sensors (Ns=225)', 'ns', [plateau_row(env, 15, ns, n_base) for ns in sensors])
    plateau_sweep('triplets (Ns=225, ns=9)', 'n', [plateau_row(env, 15, 9, k) for k in n_pers])


def _fit_curve(train, val, ns, nm, budget_s=None, max_iter=500):
    curve = []
    model = SNet(ns, nm, n_actions=81, random_state=0, max_iter=max_iter, time_budget_s=budget_s)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        start = time.perf_counter()
        # wall time since fit() was called: the start (k-means of the correlation init) counts
        model.fit(*train.as_fit_args(), validation=val.as_fit_args(),
                  callback=lambda r: curve.append((time.perf_counter() - start, r['val_rmse'])))
        total = time.perf_counter() - start
    return model, curve, total


def threads_ratio(env, side=32, ns=36, nm=16, n_iter=3, repeats=2):
    """Time a short fit with scipy's BLAS pinned to one thread (default) against unpinned.

    The two alternate, ``repeats`` times each, and the fastest of each counts, so that neither
    pays alone for the first fit's warm-up.
    """
    train, val, _ = make_splits(env, 'xy', 100, retina_shape=(side, side), random_state=0)
    pinned = _solver.scipy_blas_single_threaded
    times = {'unpinned': math.inf, 'pinned': math.inf}
    try:
        for _ in range(repeats):
            for label, ctx in (('unpinned', contextlib.nullcontext), ('pinned', pinned)):
                _solver.scipy_blas_single_threaded = ctx
                seconds = _fit_curve(train, val, ns, nm, max_iter=n_iter)[2]
                times[label] = min(times[label], seconds)
    finally:
        _solver.scipy_blas_single_threaded = pinned
    print(f'\nscipy BLAS during the solves ({side}x{side}, {ns} RFs, {nm} MFs, '
          f'{n_iter} iterations, best of {repeats})')
    print(f'unpinned {times["unpinned"]:.2f} s, pinned {times["pinned"]:.2f} s, '
          f'ratio {times["unpinned"] / times["pinned"]:.2f}x')


TARGETS = {32: (36, 16, 60.0), 64: (100, 25, 600.0)}


def target_run(env, side, budget=None):
    """Issue 6's scale target for a ``side x side`` retina: curve, time to 1%, memory."""
    ns, nm, default_budget = TARGETS[side]
    budget = budget or default_budget
    train, val, test = make_splits(env, 'xy', 100, retina_shape=(side, side), random_state=0)
    print(f'\n{side}x{side} retina, {ns} RFs, {nm} MFs, {train.I0.shape[0]} training triplets, '
          f'budget {budget:.0f} s')
    start = time.perf_counter()
    linear = LinearNNet(n_hidden=ns).fit(*train.as_fit_args())
    print(f'linear NNet ({ns} hidden): val {linear.rmse(*val.as_fit_args()):.4f}, test '
          f'{linear.rmse(*test.as_fit_args()):.4f} ({time.perf_counter() - start:.1f} s)')
    mean = PatchMeanPredictor().fit(*train.as_fit_args())
    print(f'patch mean: test {mean.rmse(*test.as_fit_args()):.4f}')
    model, curve, total = _fit_curve(train, val, ns, nm, budget_s=budget)
    for t, v in curve:
        print(f'  {t:8.1f} s  val {v:.5f}')
    best, hit = _within_1pct(curve)
    print(f'SNet: best val {best:.5f} at iteration {model.best_iter_}, within 1% of it at '
          f'{hit:.1f} s; test {model.rmse(*test.as_fit_args()):.5f}; {model.n_iter_} '
          f'iterations in {total:.1f} s; stopped by '
          f'{"the budget" if model.history_[-1]["time_s"] >= budget else "the stopping rule"}')
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f'peak resident memory of the process (linear NNet included) {peak_mb:.0f} MB')


def main(args=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='smoke test: small sizes')
    parser.add_argument('--plateau', action='store_true', help='also fit to the plateau')
    parser.add_argument('--plateau-only', action='store_true',
                        help='only the time-to-plateau sweeps')
    parser.add_argument('--threads', action='store_true',
                        help='only time scipy BLAS pinned against unpinned')
    parser.add_argument('--target', type=int, choices=sorted(TARGETS),
                        help="only run one of issue 6's scale targets")
    parser.add_argument('--budget', type=float,
                        help="--target's time budget in s (default: the issue's)")
    parser.add_argument('--environment', default='texture',
                        help='environment name or image path for --target')
    opts = parser.parse_args(args)
    if opts.threads:
        threads_ratio(make_environment('texture', random_state=0))
        return 0
    if opts.target:
        env = get_environment(opts.environment, random_state=0)
        target_run(env, opts.target, opts.budget)
        return 0
    env = make_environment('texture', random_state=0)
    if opts.plateau_only:
        plateau_times(env, opts.quick)
        return 0
    if opts.quick:
        sides, sensors, n_pers, repeats = (9, 15), (4, 9), (10, 20), 3
    else:
        sides, sensors, n_pers, repeats = (9, 15, 23, 32, 45, 64), (4, 9, 16, 36, 64, 100), \
            (25, 50, 100, 200), 5
    sweep('Ns (ns=9, nm=9, 100 per action)', 'Ns',
          [measure(env, s, 9, 9, 20 if opts.quick else 100, repeats) for s in sides])
    sweep('n_sensors (Ns=225, nm=9)', 'ns',
          [measure(env, 15, ns, 9, 20 if opts.quick else 100, repeats) for ns in sensors])
    sweep('triplets (Ns=225, ns=9, nm=9)', 'n',
          [measure(env, 15, 9, 9, k, repeats) for k in n_pers])
    if not opts.quick:
        big = measure(env, 64, 100, 25, 100, 2)
        sweep('the 64x64 / 100 RF / 25 MF problem', 'Ns', [big])
    if opts.plateau:
        plateau_times(env, opts.quick)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
