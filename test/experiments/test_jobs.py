# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""--jobs and --scheduler: every experiment gives the numbers of --jobs 1, run by run."""

import json
import math

import pytest

from snet_ros.core.parallel import TaskRunner
from snet_ros.experiments import compare, drone, environment, size
from snet_ros.sim import photo_path
from snet_ros.tools import experiment

# Wall times and where the work ran differ between modes by design; nothing else may.
_TIMING_KEYS = {'fit_s', 'fit_s_runs', 'wall_s', 'time_s', 'workers', 'command'}

TINY_COMPARE = dict(runs=2, seed=3, environment='texture', n_per_action=3, max_iter=3,
                    env_size=256, tanh_max_iter=10)


def assert_same_numbers(a, b, path='result', rtol=1e-9):
    """Assert ``a`` and ``b`` agree to ``rtol`` in every number, timings left out."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), path
        for key in a:
            if key not in _TIMING_KEYS:
                assert_same_numbers(a[key], b[key], f'{path}.{key}', rtol)
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), path
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same_numbers(x, y, f'{path}[{k}]', rtol)
    elif isinstance(a, float) and not isinstance(b, str):
        assert math.isclose(a, b, rel_tol=rtol, abs_tol=1e-12) or (
            math.isnan(a) and math.isnan(b)), (path, a, b)
    else:
        assert a == b, (path, a, b)


def _json(result):
    return json.loads(json.dumps(result))


@pytest.fixture(scope='module')
def serial_compare():
    return _json(compare.run_compare('xy', **TINY_COMPARE))


def test_compare_on_two_worker_processes_matches_jobs_1(serial_compare):
    lines = []
    with TaskRunner(2) as runner:
        got = _json(compare.run_compare('xy', progress=lines.append, runner=runner,
                                        **TINY_COMPARE))
    assert_same_numbers(serial_compare, got)
    # the workers' progress lines come back, one per model and run
    assert sum('SNet fitted' in line for line in lines) == 2


def test_size_environment_and_drone_on_worker_processes_match_jobs_1():
    calls = [
        # an image file: the workers get the image, not the path
        (size.run_size, dict(protocol='xy', sizes=(4, 9), runs=1, n_per_action=3, max_iter=2,
                             environment=str(photo_path('grass')))),
        (environment.run_environment, dict(environments=('vstripes',), protocols=('xy', 'rz'),
                                           runs=1, n_per_action=2, max_iter=2, env_size=128)),
        (drone.run_drone, dict(sizes=(4,), runs=2, max_iter=2)),
    ]
    with TaskRunner(2) as runner:
        for fn, kwargs in calls:
            assert_same_numbers(_json(fn(**kwargs)), _json(fn(runner=runner, **kwargs)),
                                fn.__name__)


def test_compare_on_a_dask_local_cluster_matches_jobs_1(serial_compare):
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None, host='127.0.0.1') as cluster:
        with TaskRunner(scheduler=cluster.scheduler_address) as runner:
            got = _json(compare.run_compare('xy', runner=runner, **TINY_COMPARE))
            assert runner.describe()['mode'] == 'dask'
    assert_same_numbers(serial_compare, got)


def test_snet_experiment_jobs_2_prints_the_tables_of_jobs_1(tmp_path, capsys):
    args = ['size', '--quick', '--sizes', '4', '--runs', '2', '--n-per-action', '2']
    outputs = []
    for jobs in ('1', '2'):
        out = tmp_path / f'jobs{jobs}.json'
        assert experiment.main(args + ['--jobs', jobs, '--json', str(out)]) == 0
        text = capsys.readouterr().out
        outputs.append(json.loads(out.read_text()))
        assert 'RFs' in text
    assert outputs[1]['settings']['workers']['jobs'] == 2
    assert_same_numbers(outputs[0], outputs[1])


def test_snet_experiment_refuses_jobs_0(capsys):
    assert experiment.main(['compare', '--quick', '--jobs', '0']) == 2
    err = capsys.readouterr().err
    assert '--jobs: must be >= 1' in err and len(err.strip().splitlines()) == 1, err


def test_report_experiments_on_worker_processes_match_jobs_1():
    from snet_ros.experiments import report
    plan = {'compare': {'runs': 2, 'n_per_action': 2, 'max_iter': 2, 'tanh_max_iter': 5,
                        'env_size': 128},
            'size': {'runs': 1, 'n_per_action': 2, 'max_iter': 2, 'env_size': 128},
            'environment': {'runs': 1, 'n_per_action': 2, 'max_iter': 2, 'env_size': 128},
            'drone': {'runs': 1, 'max_iter': 2}}
    serial = _json(report.run_all(plan=plan, seed=1))
    with TaskRunner(2) as runner:
        parallel = _json(report.run_all(plan=plan, seed=1, runner=runner))
    assert_same_numbers(serial, parallel)
