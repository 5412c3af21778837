# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""ExpSize (IV-E): the empty-RF rule and the experiment on tiny data."""

import json

import numpy as np

from snet_ros.experiments.size import EMPTY_DEFINITION, empty_rfs, run_size
from snet_ros.experiments.tables import size_tables


def test_empty_rfs_counts_zero_weak_and_never_winning_fields():
    S = np.zeros((4, 9))
    S[0, :5] = 1.0
    S[1, 5:] = 1.0
    S[2, :] = 1e-4           # peak below 1e-3 of the largest: empty
    S[3, :5] = 0.5           # strong but beaten everywhere by RF 0: wins no pixel, empty
    assert empty_rfs(S, (3, 3)) == [2, 3]


def test_empty_rfs_of_a_partition_is_empty():
    S = np.kron(np.eye(3), np.ones((1, 3)))
    assert empty_rfs(S, (3, 3)) == []


def test_run_size_reports_rmse_and_empty_rfs_per_size():
    res = run_size('xy', sizes=(4, 9), runs=1, n_per_action=3, max_iter=3, env_size=256)
    json.dumps(res)
    assert [e['n_sensors'] for e in res['sizes']] == [4, 9]
    for e in res['sizes']:
        assert len(e['rmse_runs']) == 1 and len(e['empty_runs']) == 1
        assert e['empty_runs'][0] == len(e['empty_ids_runs'][0])
        assert np.asarray(e['example']['S']).shape == (e['n_sensors'], 225)
    assert res['sizes'][1]['paper_empty'] == 0
    assert res['settings']['empty_definition'] == EMPTY_DEFINITION
    # the trivial predictors on the same test sets, in the JSON and as rows of the table
    refs = res['references']
    assert set(refs) == {'identity', 'patch mean'}
    assert all(len(v['rmse_runs']) == 1 and 0 < v['rmse_mean'] < 1 for v in refs.values())
    rows = size_tables(res)[0].rows
    assert [r[0] for r in rows] == ['4', '9', 'identity', 'patch mean']
