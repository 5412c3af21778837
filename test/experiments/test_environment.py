# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Environment type (IV-F) on tiny data."""

import json

import numpy as np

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
