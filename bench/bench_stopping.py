# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: SNet's default stopping rule (plateau + patience) against the patience rule alone.

Usage::

    python bench/bench_stopping.py              # 15x15 ExpXY / ExpRZ and 32x32 / 36 / 16
    python bench/bench_stopping.py --only 15    # (or --only 32) one part
    python bench/bench_stopping.py --quick      # smoke test: tiny sets

For every problem it fits SNet twice in this process on the same data and seed: once with the
old rule, ``SNet(plateau_tol=None)`` (``tol=1e-4``, ``patience=10``: the patience rule alone,
what the paper experiments keep), once with the defaults (the plateau rule added, its
tolerance scaled with the iteration's cost), and prints per rule the wall time of ``fit``, the
iterations, the rule that stopped it, the best validation RMSE and the test RMSE, then the
ratios new / old. The two fits follow the same trajectory (the rule only decides where to
stop), so the old rule's best validation RMSE is the long run's the new one is compared with.

The problems: 15x15 retinas, 9 RFs, 9 MFs, 100 triplets per action on the built-in texture,
ExpXY and ExpRZ, from SNet's default correlation start and from the paper's random partition
(``init='partition'``); and 32x32 / 36 RFs / 16 MFs on ExpXY (81 actions x 100 triplets) on
the packaged gravel photograph, issue 14's problem. Targets: the 15x15 fits end within 0.3%
of the old rule's plateau, the 32x32 fit within 0.5% of it in under 60 s.
"""

import argparse
import time
import warnings

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.sim import get_environment, make_splits

RULES = (('patience (old)', {'plateau_tol': None}), ('default (new)', {}))


def fit_pair(train, val, test, n_sensors, n_motors, **params):
    """Fit with both rules; return ``{rule: row}``."""
    rows = {}
    for label, rule in RULES:
        model = SNet(n_sensors, n_motors, n_actions=int(train.n_actions), random_state=0,
                     **params, **rule)
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            model.fit(*train.as_fit_args(), validation=val.as_fit_args())
        wall = time.perf_counter() - start
        rows[label] = {'wall': wall, 'iters': model.n_iter_, 'reason': model.stop_reason_,
                       'val': min(h['val_rmse'] for h in model.history_),
                       'test': model.rmse(*test.as_fit_args()),
                       'tol': model.plateau_tol_used_}
    return rows


def print_pair(title, rows):
    old, new = (rows[label] for label, _ in RULES)
    print(f'\n{title}')
    print(f'{"rule":16s} {"fit s":>8s} {"iters":>6s} {"stopped by":>11s} {"best val":>9s} '
          f'{"test":>9s}')
    for label, _ in RULES:
        r = rows[label]
        print(f'{label:16s} {r["wall"]:8.1f} {r["iters"]:6d} {r["reason"]:>11s} '
              f'{r["val"]:9.5f} {r["test"]:9.5f}')
    tol = new['tol']
    print(f'new / old: time {new["wall"] / old["wall"]:.3f}, best val '
          f'{new["val"] / old["val"]:.5f} ({(new["val"] / old["val"] - 1) * 100:+.3f}%), test '
          f'{new["test"] / old["test"]:.5f} ({(new["test"] / old["test"] - 1) * 100:+.3f}%); '
          f'plateau tolerance used {tol:.3g}')


def main(args=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='smoke test: tiny sets')
    parser.add_argument('--only', choices=('15', '32'), help='run one part')
    parser.add_argument('--seed', type=int, default=0, help='data seed (0)')
    opts = parser.parse_args(args)
    if opts.quick:
        env = get_environment('texture', size=256, random_state=0)
        for prot in ('xy', 'rz'):
            train, val, test = make_splits(env, prot, 6, retina_shape=(9, 9), random_state=0)
            print_pair(f'9x9 Exp{prot.upper()}, 4 RFs, 6 per action (quick)',
                       fit_pair(train, val, test, 4, 4, max_iter=40))
        return 0
    if opts.only in (None, '15'):
        env = get_environment('texture', size=1024, random_state=0)
        for prot in ('xy', 'rz'):
            train, val, test = make_splits(env, prot, 100, random_state=opts.seed)
            for init in ('correlation', 'partition'):
                print_pair(f'15x15 Exp{prot.upper()}, 9 RFs, 9 MFs, texture, init={init!r}, '
                           f'seed {opts.seed}', fit_pair(train, val, test, 9, 9, init=init))
    if opts.only in (None, '32'):
        env = get_environment('gravel')
        train, val, test = make_splits(env, 'xy', 100, retina_shape=(32, 32),
                                       random_state=opts.seed)
        print_pair(f'32x32 ExpXY, 36 RFs, 16 MFs, gravel, seed {opts.seed}',
                   fit_pair(train, val, test, 36, 16))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
