# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: SNet's correlation start against the paper's random partition start.

Usage::

    OMP_NUM_THREADS=1 python bench/bench_init.py [--quick] [--sizes 7,9,15]

For each retina size, scene (texture, dstripes and, when ../shared/data is present, the gravel
photograph), protocol (ExpXY, ExpRZ) and seed (0, 1) it fits ``SNet(init='partition')`` and
``SNet(init='correlation')`` (the default; each with its default alternating start) on the same
splits, to their stopping rule, and prints the test RMSE of both, their ratio, the fit times
and a count of wins. Sizes: 7x7 / 4 RFs and 9x9 / 6 RFs with 20 training triplets per action,
15x15 / 9 RFs with 100 (the paper's setting). ``--quick`` runs 7x7 on texture only. The large
retinas, where the start matters most, are ``bench/bench_scaling.py --target 32|64``.
"""

import argparse
from pathlib import Path
import time
import warnings

import numpy as np

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.sim import get_environment, make_splits

# side: (n_sensors, training triplets per action, environment size)
SIZES = {7: (4, 20, 256), 9: (6, 20, 256), 15: (9, 100, 1024)}


def _scenes(quick):
    names = ['texture'] if quick else ['texture', 'dstripes']
    if not quick:
        names.append('gravel')           # the packaged photograph
    return names


def compare(side, scene, protocol, seed):
    ns, n_per, env_size = SIZES[side]
    env = get_environment(scene, size=env_size, random_state=0)
    train, val, test = make_splits(env, protocol, n_per, retina_shape=(side, side),
                                   random_state=seed)
    row = {'side': side, 'ns': ns, 'scene': Path(scene).stem, 'protocol': protocol,
           'seed': seed}
    for init in ('partition', 'correlation'):
        model = SNet(ns, ns, n_actions=int(train.n_actions), init=init, random_state=seed)
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            model.fit(*train.as_fit_args(), validation=val.as_fit_args())
        row[f'{init}_s'] = time.perf_counter() - start
        row[init] = model.rmse(*test.as_fit_args())
    row['ratio'] = row['correlation'] / row['partition']
    return row


def main(args=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='smoke test: 7x7 on texture')
    parser.add_argument('--sizes', default='7,9,15', help='retina sides, of 7, 9, 15')
    opts = parser.parse_args(args)
    sides = [7] if opts.quick else [int(v) for v in opts.sizes.split(',')]
    seeds = (0,) if opts.quick else (0, 1)
    head = (f'{"retina":<8}{"RFs":>4}  {"scene":<10}{"exp":<6}{"seed":>4}{"partition":>11}'
            f'{"correlation":>13}{"ratio":>8}{"t part s":>10}{"t corr s":>10}')
    print(head)
    print('-' * len(head))
    for side in sides:
        ratios = []
        for scene in _scenes(opts.quick):
            for protocol in ('xy', 'rz'):
                for seed in seeds:
                    r = compare(side, scene, protocol, seed)
                    ratios.append(r['ratio'])
                    exp = 'Exp' + protocol.upper()
                    print(f'{side}x{side:<5}{r["ns"]:>4}  {r["scene"]:<10}{exp:<6}{seed:>4}'
                          f'{r["partition"]:>11.4f}{r["correlation"]:>13.4f}'
                          f'{r["ratio"]:>8.3f}{r["partition_s"]:>10.1f}{r["correlation_s"]:>10.1f}',
                          flush=True)
        ratios = np.array(ratios)
        print(f'{side}x{side}: correlation start lower in {int(np.sum(ratios < 0.999))}, '
              f'higher in {int(np.sum(ratios > 1.001))} of {ratios.size} (within 0.1% otherwise); '
              f'median ratio {np.median(ratios):.4f}, best {ratios.min():.3f}, '
              f'worst {ratios.max():.3f}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
