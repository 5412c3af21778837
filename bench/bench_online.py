# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: per-triplet latency of OnlineSNet.partial_fit against batch retraining.

Setting of issue 6: 15x15 retina, 9 RFs, 9 MFs, the 81 ActXY actions. An OnlineSNet starts from
a (briefly) batch-fitted SNet with its buffer preloaded to ``--buffer-size`` triplets, so every
timed call is in steady state: the buffer is full and each triplet evicts one. Then
``--triplets`` single triplets are fed one ``partial_fit`` call each, and the script prints

- p50 / p90 / p99 / max latency over all calls, and separately over the calls that only step P
  and M and the calls that also take an S step (every ``s_every`` triplets);
- the ratio of p50 and p99 to the 2 Hz budget (500 ms) and to the issue's 20 ms target;
- the baseline, run in this process: one batch ``SNet.fit`` on the same buffer for
  ``--retrain-iter`` iterations (what periodic retraining pays per retrain), and its ratio to the
  online p50;
- the model's memory before and after the stream (bounded: it must not change).

Run: ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 PYTHONPATH=. python bench/bench_online.py
[--triplets 2000] [--buffer-size 3000] [--json OUT]``.
"""

import argparse
import json
import time
import warnings

import numpy as np

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.core.online import OnlineSNet
from snet_ros.sim import make_environment, make_triplets

BUDGET_2HZ_MS = 500.0
TARGET_MS = 20.0


def percentiles(ms):
    ms = np.asarray(ms, dtype=np.float64)
    if ms.size == 0:
        return {'n': 0}
    return {'n': int(ms.size), 'p50': float(np.percentile(ms, 50)),
            'p90': float(np.percentile(ms, 90)), 'p99': float(np.percentile(ms, 99)),
            'max': float(ms.max()), 'mean': float(ms.mean())}


def run(n_triplets=2000, buffer_size=3000, retrain_iter=20, seed=0, s_every=None):
    env = make_environment('texture', size=512, random_state=seed)
    n_pre = -(-buffer_size // 81)
    pre = make_triplets(env, 'xy', n_pre, random_state=seed + 1)
    stream = make_triplets(env, 'xy', -(-n_triplets // 81), random_state=seed + 2)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        batch = SNet(9, 9, n_actions=81, max_iter=10, random_state=seed).fit(
            pre.I0, pre.I1, pre.actions)
    params = {'buffer_size': buffer_size}
    if s_every is not None:
        params['s_every'] = s_every
    online = OnlineSNet.from_batch(batch, pre.I0, pre.I1, pre.actions, **params)
    memory_before = online.memory_bytes()
    all_ms, pm_ms, s_ms = [], [], []
    for i in range(n_triplets):
        n_s = online.n_s_steps_
        t0 = time.perf_counter()
        online.partial_fit(stream.I0[i], stream.I1[i], int(stream.actions[i]))
        ms = 1e3 * (time.perf_counter() - t0)
        all_ms.append(ms)
        (s_ms if online.n_s_steps_ > n_s else pm_ms).append(ms)
    memory_after = online.memory_bytes()

    X, Y, acts, _ = online.buffer_data()
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        SNet(9, 9, n_actions=81, max_iter=retrain_iter, random_state=seed).fit(X, Y, acts)
    retrain_ms = 1e3 * (time.perf_counter() - t0)

    stats = percentiles(all_ms)
    return {'setting': {'retina': [15, 15], 'n_sensors': 9, 'n_motors': 9, 'n_actions': 81,
                        'n_triplets': n_triplets, 'params': online.get_params()},
            'all': stats, 'pm_only': percentiles(pm_ms), 'with_s_step': percentiles(s_ms),
            'memory_bytes': {'before': memory_before, 'after': memory_after},
            'baseline_retrain': {'iterations': retrain_iter, 'ms': retrain_ms,
                                 'buffer_triplets': int(X.shape[0])},
            'ratios': {'p50_over_20ms': stats['p50'] / TARGET_MS,
                       'p99_over_2hz_budget': stats['p99'] / BUDGET_2HZ_MS,
                       'retrain_over_p50': retrain_ms / stats['p50']}}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--triplets', type=int, default=2000)
    parser.add_argument('--buffer-size', type=int, default=3000)
    parser.add_argument('--retrain-iter', type=int, default=20)
    parser.add_argument('--s-every', type=int, default=None)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--json', default=None, help='also write the results here')
    args = parser.parse_args(argv)
    res = run(args.triplets, args.buffer_size, args.retrain_iter, args.seed, args.s_every)
    p = res['setting']['params']
    print(f"OnlineSNet.partial_fit, 15x15 / 9 RFs / 9 MFs / 81 actions, buffer {p['buffer_size']}"
          f", forgetting {p['forgetting']}, S step every {p['s_every']} triplets "
          f"({p['s_steps']} L-BFGS-B iterations), {args.triplets} single-triplet calls")
    print(f"{'calls':<14}{'n':>6}{'p50 ms':>9}{'p90 ms':>9}{'p99 ms':>9}{'max ms':>9}")
    for name in ('all', 'pm_only', 'with_s_step'):
        s = res[name]
        if s['n']:
            print(f"{name:<14}{s['n']:>6}{s['p50']:>9.2f}{s['p90']:>9.2f}{s['p99']:>9.2f}"
                  f"{s['max']:>9.2f}")
    r, b = res['ratios'], res['baseline_retrain']
    print(f"p50 / 20 ms target: {r['p50_over_20ms']:.2f}   "
          f"p99 / 500 ms (2 Hz): {r['p99_over_2hz_budget']:.2f}")
    print(f"baseline: SNet.fit on the {b['buffer_triplets']}-triplet buffer, "
          f"{b['iterations']} iterations: {b['ms']:.0f} ms = {r['retrain_over_p50']:.0f} x p50")
    m = res['memory_bytes']
    print(f"memory: {m['before'] / 1e6:.2f} MB before, {m['after'] / 1e6:.2f} MB after")
    if args.json:
        with open(args.json, 'w') as f:
            json.dump(res, f, indent=1)


if __name__ == '__main__':
    main()
