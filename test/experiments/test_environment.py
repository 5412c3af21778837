# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Environment type (IV-F) on tiny data."""

import json

import numpy as np
import pytest

from snet_ros.experiments.environment import run_environment
from snet_ros.experiments.tables import environment_tables


def test_run_environment_reports_iterations_and_rf_maps_per_cell():
    res = run_environment(environments=('vstripes', 'dots'), protocols=('xy', 'rz'), runs=1,
                          n_per_action=3, max_iter=3, env_size=256)
    json.dumps(res)
    cells = [(c['environment'], c['protocol']) for c in res['cells']]
    assert cells == [('vstripes', 'xy'), ('vstripes', 'rz'), ('dots', 'xy'), ('dots', 'rz')]
    for c in res['cells']:
        assert 1 <= c['best_iter_runs'][0] <= c['n_iter_runs'][0] <= 3
        assert np.asarray(c['S']).shape == (9, 225)
    assert np.asarray(res['thumbnails']['dots']).shape == (96, 96)
    rows = environment_tables(res)[0].rows
    assert rows[0][:2] == ['vstripes', 'ExpXY']


def test_every_cell_reports_identity_and_patch_mean_on_its_own_test_set():
    from snet_ros.core.baselines import IdentityPredictor
    from snet_ros.sim import ACT_RZ, get_environment, make_splits

    res = run_environment(environments=('dots',), protocols=('rz',), runs=2, n_per_action=3,
                          max_iter=2, env_size=256, seed=4)
    (cell,) = res['cells']
    assert len(cell['identity_runs']) == len(cell['patch_mean_runs']) == 2
    # run 1 uses seed 5: recompute its identity RMSE from the same split
    env = get_environment('dots', size=256, random_state=4)
    train, _, test = make_splits(env, ACT_RZ, 3, random_state=5)
    ident = IdentityPredictor(n_actions=train.n_actions).fit(train.I0, train.I1, train.actions)
    assert cell['identity_runs'][1] == pytest.approx(ident.rmse(test.I0, test.I1,
                                                                test.actions), rel=1e-12)
    row = environment_tables(res)[0].rows[0]
    assert row[5] == f"{cell['identity_mean']:.4f}" and row[6] == f"{cell['patch_mean_mean']:.4f}"
