# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The benchmark scripts still run: their quick modes end cleanly and print their tables.

They are not timed here (timings belong to the scripts, run on a quiet machine); this only
keeps them working as the code under them changes.
"""

import os
from pathlib import Path
import subprocess
import sys

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def _run(script, *args):
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT), OMP_NUM_THREADS='1',
               OPENBLAS_NUM_THREADS='1')
    proc = subprocess.run([sys.executable, str(REPO_ROOT / 'bench' / script), *args],
                          capture_output=True, text=True, timeout=300, env=env, cwd=REPO_ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


@pytest.mark.parametrize('script, args, expected', [
    ('bench_scaling.py', ['--quick'], ['sweep over Ns', 'growth exponents in ns']),
    ('bench_solver.py', ['--quick'], ['plateau (fast best val RMSE)', 'plain / fast',
                                        'default (correlation start) vs fast']),
    ('bench_init.py', ['--quick'], ['correlation start lower in']),
    ('bench_online.py', ['--triplets', '60', '--buffer-size', '300'], ['p50', 'memory:']),
    ('bench_stopping.py', ['--quick'], ['patience (old)', 'default (new)', 'new / old: time']),
    ('bench_jobs.py', ['--quick'], ['speed-up --jobs 2 / --jobs 1',
                                    'largest relative difference of the results: 0']),
    ('expsize_empty.py', ['--quick'], ['Algorithm 1 blocks', "paper's image size",
                                       'gravel photograph', 'paper (Fig. 11)']),
])
def test_quick_benchmark_runs_and_prints_its_table(script, args, expected):
    out = _run(script, *args)
    for text in expected:
        assert text in out
