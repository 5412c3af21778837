# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""TaskRunner: the same results in this process and on worker processes, BLAS on one thread."""

import importlib
import sys

import pytest

from snet_ros.core import _threads
from snet_ros.core.parallel import TaskRunner, WorkerSetupError

# Task functions live in a module of their own: workers import tasks by module name, and this
# file's module name (test.core...) is the standard library's test package there.
_TASKS = '''
import numpy as np

from snet_ros.core import _threads


def _blas_task(seed, say):
    """Report its BLAS thread counts and a seeded product (module level: picklable)."""
    controls = _threads._bundled_openblas_controls()
    rng = np.random.default_rng(seed)
    a = rng.random((300, 200))
    say(f'task {seed} ran')
    return {'threads': [get() for get, _ in controls], 'sum': float((a @ a.T).sum())}


def _failing_task(value, say):
    if value == 1:
        msg = f'task {value}: bad input'
        raise ValueError(msg)
    return value
'''


@pytest.fixture(scope='module')
def tasks(tmp_path_factory):
    folder = tmp_path_factory.mktemp('tasks')
    (folder / 'snet_runner_tasks.py').write_text(_TASKS)
    sys.path.insert(0, str(folder))      # spawned workers get this process's sys.path
    try:
        yield importlib.import_module('snet_runner_tasks')
    finally:
        sys.path.remove(str(folder))
        sys.modules.pop('snet_runner_tasks', None)


def test_local_and_process_runners_give_the_same_results_in_task_order(tasks):
    lines = []
    with TaskRunner(1, say=lines.append) as local:
        expected = local.map(tasks._blas_task, [(k,) for k in range(3)])
    assert lines == ['task 0 ran', 'task 1 ran', 'task 2 ran']
    got_lines = []
    with TaskRunner(2, say=got_lines.append) as pool:
        got = pool.map(tasks._blas_task, [(k,) for k in range(3)])
        again = pool.map(tasks._blas_task, [(5,)])           # the pool serves several maps
    assert [g['sum'] for g in got] == [e['sum'] for e in expected]
    assert sorted(got_lines) == ['task 0 ran', 'task 1 ran', 'task 2 ran', 'task 5 ran']
    assert again[0]['sum'] == tasks._blas_task(5, say=lambda text: None)['sum']
    # every task ran with its BLAS on one thread, in this process and in the workers
    for res in expected + got:
        assert all(n == 1 for n in res['threads']), res['threads']


def test_local_runner_restores_the_blas_thread_counts_afterwards(tasks):
    controls = _threads._bundled_openblas_controls()
    before = [get() for get, _ in controls]
    TaskRunner(1).map(tasks._blas_task, [(0,)])
    assert [get() for get, _ in controls] == before


def test_a_task_error_reaches_the_caller_from_a_worker(tasks):
    with TaskRunner(2) as pool:
        with pytest.raises(ValueError, match='task 1: bad input'):
            pool.map(tasks._failing_task, [(0,), (1,), (2,)])


@pytest.mark.parametrize('jobs', [0, -1, 1.5, '2', True])
def test_jobs_must_be_a_positive_int(jobs):
    with pytest.raises(ValueError, match=r'TaskRunner \(jobs\)'):
        TaskRunner(jobs)


def test_an_unreachable_scheduler_is_a_setup_error_naming_it(tasks):
    pytest.importorskip('distributed')
    runner = TaskRunner(scheduler='tcp://127.0.0.1:1', connect_timeout_s=2)
    with pytest.raises(WorkerSetupError, match='tcp://127.0.0.1:1'):
        runner.map(tasks._failing_task, [(0,)])
    runner.close()
