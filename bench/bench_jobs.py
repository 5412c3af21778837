# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: ``compare --runs 4`` with ``--jobs 2`` against ``--jobs 1``, in one process.

Usage::

    python bench/bench_jobs.py [--runs 4] [--jobs 2] [--protocol xy] [--n-per-action 100]
    python bench/bench_jobs.py --quick        # smoke test: tiny sets

Runs :func:`snet_ros.experiments.compare.run_compare` twice on the same settings, first with
the runs one after another in this process (``--jobs 1``: BLAS pinned to one thread, as in the
workers), then on ``--jobs`` worker processes (:class:`snet_ros.core.parallel.TaskRunner`), and
prints both wall times, their ratio (the speed-up), the largest relative difference between
the two results' numbers (0 expected: each run keeps its seed) and the machine's load average
before and after, since the ratio can only be read against what else was running. On a
2-core machine with nothing else running, 2 workers should approach 2x; the spawn start-up of
the workers (numpy, scipy) and the unequal lengths of the runs take some of it.
"""

import argparse
import json
import math
import os
import time

from snet_ros.core.parallel import TaskRunner
from snet_ros.experiments import compare

_TIMING_KEYS = {'fit_s', 'fit_s_runs', 'wall_s', 'time_s'}


def max_rel_diff(a, b):
    """Largest relative difference between the numbers of two results (timings left out)."""
    if isinstance(a, dict):
        return max((max_rel_diff(a[k], b[k]) for k in a if k not in _TIMING_KEYS), default=0.0)
    if isinstance(a, list):
        return max((max_rel_diff(x, y) for x, y in zip(a, b)), default=0.0)
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return 0.0
        return abs(a - b) / max(abs(a), abs(b), 1e-300)
    return 0.0 if a == b else math.inf


def main(args=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=4)
    parser.add_argument('--jobs', type=int, default=2)
    parser.add_argument('--protocol', default='xy', choices=('xy', 'rz'))
    parser.add_argument('--n-per-action', type=int, default=100)
    parser.add_argument('--environment', default='texture')
    parser.add_argument('--quick', action='store_true', help='smoke test: tiny sets')
    opts = parser.parse_args(args)
    kwargs = dict(runs=opts.runs, environment=opts.environment, n_per_action=opts.n_per_action)
    if opts.quick:
        kwargs.update(runs=2, n_per_action=3, max_iter=3, env_size=256, tanh_max_iter=10)
    print(f'compare --protocol {opts.protocol} --runs {kwargs["runs"]} '
          f'(n_per_action {kwargs["n_per_action"]}, {opts.environment}), '
          f'{os.cpu_count()} CPUs, load average before {os.getloadavg()[0]:.2f}')
    walls, results = {}, {}
    for jobs in (1, opts.jobs):
        start = time.perf_counter()
        with TaskRunner(jobs) as runner:
            results[jobs] = json.loads(json.dumps(
                compare.run_compare(opts.protocol, runner=runner, **kwargs)))
        walls[jobs] = time.perf_counter() - start
        fits = sum(sum(r['fit_s'].values()) for r in results[jobs]['runs'])
        print(f'--jobs {jobs}: {walls[jobs]:.1f} s wall ({fits:.1f} s of fits), load average '
              f'{os.getloadavg()[0]:.2f}')
    print(f'speed-up --jobs {opts.jobs} / --jobs 1: {walls[1] / walls[opts.jobs]:.2f}x')
    print(f'largest relative difference of the results: '
          f'{max_rel_diff(results[1], results[opts.jobs]):.3g}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
