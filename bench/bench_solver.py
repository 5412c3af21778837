# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: SNet solver time to plateau on ExpXY and ExpRZ, against plain Algorithm 1.

Usage::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python bench/bench_solver.py [--quick]

For each experiment (15x15 retina, 9 RFs, 9 MFs, 100 train / 50 val triplets per action, seed 0,
on the gravel photograph when /work/shared/data is present, else the built-in texture) it fits

* ``fast``: ``SNet(init='partition')`` (joint L-BFGS-B, the default solver) until its stopping
  rule;
* ``alternating``: the previous fast scheme (exact P and M solves, 10 L-BFGS-B steps on S);
* ``plain``: ``SNet(solver='plain')``, Algorithm 1 with one projected gradient step per block,
  given a wall-time budget of ``--plain-factor`` times the fast run's time to plateau;
* ``default``: ``SNet()``, the default solver from the default correlation start,

all in this process on the same data. The first three start from the paper's random partition,
the same start, so that they compare solvers only. The plateau is the fast run's best validation
RMSE;
time to plateau is the first time the validation RMSE is within 1% of it. Since the machine is
shared, the table also gives evaluation counts (image-product passes) and the ratio
``plain time / fast time`` to reach the best RMSE plain reached (a lower bound on the speed-up at
the plateau when plain never gets there). Peak memory is tracemalloc's peak during a separate
5-iteration fit of each solver (tracing slows a fit, so the timed fit runs untraced).
"""

import argparse
import time
import tracemalloc
import warnings

from snet_ros.core import _solver
from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.sim import get_environment, make_environment, make_splits


class _Counter:
    """Count passes over the training images (one per loss-and-gradient evaluation)."""

    def __init__(self):
        self.n = 0
        self._orig = {}

    def __enter__(self):
        for name in ('loss_and_grads', 'loss_and_grad_S'):
            orig = getattr(_solver, name)
            self._orig[name] = orig

            def counted(*args, _orig=orig, **kwargs):
                self.n += 1
                return _orig(*args, **kwargs)
            setattr(_solver, name, counted)
        return self

    def __exit__(self, *exc):
        for name, orig in self._orig.items():
            setattr(_solver, name, orig)


def _environment():
    return 'gravel', get_environment('gravel')      # the packaged photograph


def _peak_mb(make_model, train, val, n_iter=5):
    """Tracemalloc's peak over a short fit of the same model (all arrays exist by then).

    Kept apart from the timed fit: tracing every allocation slowed the timed fit 2.4x.
    """
    model = make_model()
    model.max_iter = n_iter
    tracemalloc.start()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            model.fit(*train.as_fit_args(), validation=val.as_fit_args())
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def _fit(label, make_model, train, val):
    """Fit, returning a dict with the per-iteration curve (time, evals, val RMSE)."""
    curve = []
    with _Counter() as counter:
        def callback(record):
            curve.append((record['time_s'], counter.n, record['val_rmse']))
        model = make_model()
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            model.fit(*train.as_fit_args(), validation=val.as_fit_args(), callback=callback)
        total = time.perf_counter() - start
    return {'label': label, 'curve': curve, 'total_s': total,
            'peak_mb': _peak_mb(make_model, train, val),
            'n_iter': model.n_iter_, 'best': min(c[2] for c in curve), 'evals': counter.n}


def _first_below(curve, level):
    """(time, evals) at which the curve first reaches ``level``, or None."""
    for t, n, v in curve:
        if v <= level:
            return t, n
    return None


def bench(protocol, n_per_action, retina, max_iter, plain_factor, env_name, env):
    train, val, _ = make_splits(env, protocol, n_per_action, retina_shape=retina, random_state=0)
    common = dict(n_sensors=9, n_motors=9, random_state=0, max_iter=max_iter, init='partition')
    fast = _fit('fast', lambda: SNet(**common), train, val)
    plateau = fast['best']
    reach = _first_below(fast['curve'], 1.01 * plateau)
    alt = _fit('alternating', lambda: SNet(solver='alternating', **common), train, val)
    budget = plain_factor * (reach[0] if reach else fast['total_s'])
    plain = _fit('plain', lambda: SNet(solver='plain', time_budget_s=budget, patience=10**6,
                                       **dict(common, max_iter=10**6)), train, val)
    default = _fit('default', lambda: SNet(**dict(common, init='correlation')), train, val)
    print(f'\nExp{protocol.upper()} on {env_name}: {train.I0.shape[0]} train / '
          f'{val.I0.shape[0]} val triplets, retina {retina[0]}x{retina[1]}, 9 RFs, 9 MFs')
    print(f'plateau (fast best val RMSE) {plateau:.5f}; 1% level {1.01 * plateau:.5f}')
    head = (f'{"solver":<12}{"best val":>10}{"t->1%":>9}{"evals->1%":>11}{"iters":>7}'
            f'{"evals":>7}{"total s":>9}{"peak MB":>9}')
    print(head)
    print('-' * len(head))
    for run in (fast, alt, plain, default):
        hit = _first_below(run['curve'], 1.01 * plateau)
        t_hit = f'{hit[0]:.2f}' if hit else 'never'
        n_hit = f'{hit[1]}' if hit else '-'
        print(f'{run["label"]:<12}{run["best"]:>10.5f}{t_hit:>9}{n_hit:>11}{run["n_iter"]:>7}'
              f'{run["evals"]:>7}{run["total_s"]:>9.2f}{run["peak_mb"]:>9.1f}')
    for other in (alt, plain, default):
        level = max(other['best'], plateau)
        t_other = _first_below(other['curve'], level)
        t_fast = _first_below(fast['curve'], level)
        if t_other and t_fast:
            bound = '' if other['best'] <= 1.01 * plateau else ' (lower bound: never at plateau)'
            print(f'{other["label"]} / fast time to val RMSE {level:.5f}: '
                  f'{t_other[0] / max(t_fast[0], 1e-9):.1f}x{bound}; evaluations '
                  f'{t_other[1]} / {t_fast[1]}')
    rel = abs(alt['best'] - plateau) / plateau
    print(f'fast vs alternating best val RMSE: {plateau:.5f} vs {alt["best"]:.5f} '
          f'({100 * rel:.2f}% apart)')
    rel = (default['best'] - plateau) / plateau
    print(f'default (correlation start) vs fast (random start) best val RMSE: '
          f'{default["best"]:.5f} vs {plateau:.5f} ({100 * rel:+.2f}%)')
    return fast, alt, plain, default


def main(args=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true',
                        help='smoke test: 9x9 retina, 12 triplets per action, few iterations')
    parser.add_argument('--plain-factor', type=float, default=3.0,
                        help="plain's time budget as a multiple of fast's time to plateau")
    parser.add_argument('--protocols', default='xy,rz')
    opts = parser.parse_args(args)
    env_name, env = _environment()
    if opts.quick:
        env_name, env = 'texture (256 px)', make_environment('texture', size=256, random_state=0)
        n_per, retina, max_iter = 12, (9, 9), 6
    else:
        n_per, retina, max_iter = 100, (15, 15), 500
    for protocol in opts.protocols.split(','):
        bench(protocol, n_per, retina, max_iter, opts.plain_factor, env_name, env)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
