# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Which set-up leaves ExpSize's receptive fields empty: solver, environment, image size.

Usage::

    python bench/expsize_empty.py                       # 25 RFs, seed 0, the variants below
    python bench/expsize_empty.py --seeds 0 1 --sizes 16 25
    python bench/expsize_empty.py --quick               # smoke test: tiny sets

The paper (IV-E, Fig. 11) leaves 1 of 16 and 7 of 25 RFs empty; the 10-run report leaves
almost none (docs/RESULTS.md, docs/DEVIATIONS.md 8). This script fits ExpSize's SNet (ExpXY,
9 MFs, the paper's random start and patience rule, as :func:`snet_ros.experiments._common.
fit_snet`) under one change at a time against the report's set-up (fast solver, built-in
``texture`` at 1024x1024):

- ``solver='alternating'``: Algorithm 1 block by block (docs/DEVIATIONS.md 2);
- the ``texture`` at 2448x2448, the paper's image size, so the training patches cover it about
  0.3 times as in the paper instead of about 1.8 times (docs/DEVIATIONS.md 4);
- the packaged ``gravel`` photograph (512x512, a real texture).

For each fit it prints the test RMSE, the empty RFs (:func:`snet_ros.experiments.size.
empty_rfs`) and, to show how far the least used RF is from empty under any definition, the
fewest argmax pixels an RF wins and the smallest RF peak over the largest.
"""

import argparse
import time
import warnings

import numpy as np

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.experiments._common import load_environment
from snet_ros.experiments.size import empty_rfs
from snet_ros.sim import get_protocol, make_splits

#: (label, solver, environment, side): the report's set-up first, then one change each.
VARIANTS = (('report set-up', 'fast', 'texture', 1024),
            ('Algorithm 1 blocks', 'alternating', 'texture', 1024),
            ("paper's image size", 'fast', 'texture', 2448),
            ('gravel photograph', 'fast', 'gravel', 512))


def fit_one(solver, environment, side, seed, n_sensors, n_per_action, max_iter):
    """Fit one ExpSize SNet; return its figures as a dict."""
    env = load_environment(environment, size=side, seed=0)
    train, val, test = make_splits(env, get_protocol('xy'), n_per_action, random_state=seed)
    model = SNet(n_sensors, 9, n_actions=int(train.n_actions),
                 retina_shape=tuple(int(v) for v in train.retina_shape), max_iter=max_iter,
                 tol=1e-4, patience=10, plateau_tol=None, init='partition',
                 random_state=seed, solver=solver)
    tic = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        model.fit(train.I0, train.I1, train.actions, validation=(val.I0, val.I1, val.actions))
    S = model.S_
    won = np.bincount(S.argmax(axis=0), minlength=S.shape[0])
    peaks = S.max(axis=1) / S.max()
    return {'rmse': model.rmse(test.I0, test.I1, test.actions),
            'empty': len(empty_rfs(S, model.retina_shape_)), 'min_won': int(won.min()),
            'min_peak': float(peaks.min()), 'n_iter': int(model.n_iter_),
            'fit_s': time.perf_counter() - tic}


def main(argv=None):
    """Run the variants and print one row per fit."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, nargs='+', default=[0])
    parser.add_argument('--sizes', type=int, nargs='+', default=[25])
    parser.add_argument('--n-per-action', type=int, default=100)
    parser.add_argument('--max-iter', type=int, default=500)
    parser.add_argument('--quick', action='store_true', help='tiny sets, for the test suite')
    args = parser.parse_args(argv)
    variants = VARIANTS
    if args.quick:
        args.seeds, args.sizes, args.n_per_action, args.max_iter = [0], [9], 3, 3
        variants = tuple((label, solver, env, min(side, 256))
                         for label, solver, env, side in VARIANTS)
    print(f'ExpSize, ExpXY, 9 MFs, {args.n_per_action} triplets per action, random partition '
          f'start, patience rule, max_iter {args.max_iter}')
    print(f"{'set-up':22} {'solver':12} {'environment':14} {'RFs':>3} {'seed':>4} "
          f"{'test RMSE':>9} {'empty':>5} {'fewest px':>9} {'min peak':>8} {'iter':>5} "
          f"{'fit s':>6}")
    for label, solver, environment, side in variants:
        for n_sensors in args.sizes:
            for seed in args.seeds:
                r = fit_one(solver, environment, side, seed, n_sensors, args.n_per_action,
                            args.max_iter)
                print(f"{label:22} {solver:12} {environment + f' {side}':14} {n_sensors:>3} "
                      f"{seed:>4} {r['rmse']:>9.4f} {r['empty']:>5} {r['min_won']:>9} "
                      f"{r['min_peak']:>8.2f} {r['n_iter']:>5} {r['fit_s']:>6.1f}", flush=True)
    print('paper (Fig. 11): 0 of 9, 1 of 16, 7 of 25 RFs empty')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
