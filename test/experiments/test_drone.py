# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The real-recording experiment (IV-G) on the shipped sample bag and on a missing one."""

import json
from pathlib import Path

import numpy as np
import pytest

from snet_ros.experiments import drone
from snet_ros.experiments.tables import drone_tables

BAG = Path(__file__).resolve().parents[2] / 'bags' / 'ardrone_sim.bag'


def test_default_recording_names_the_folder_when_it_holds_no_bag(tmp_path):
    with pytest.raises(ValueError, match='no sample recording'):
        drone.default_recording(tmp_path)


def test_run_drone_refuses_a_path_that_is_not_a_recording(tmp_path):
    with pytest.raises(ValueError, match='cannot build triplets'):
        drone.run_drone(tmp_path / 'missing.bag', runs=1, max_iter=2)


@pytest.mark.skipif(not BAG.is_file(), reason='sample bag bags/ardrone_sim.bag not present')
def test_run_drone_fits_9_and_16_rfs_on_the_sample_bag():
    res = drone.run_drone(BAG, sizes=(9, 16), runs=1, max_iter=3)
    json.dumps(res)
    assert [e['n_sensors'] for e in res['sizes']] == [9, 16]
    assert res['settings']['n_triplets'] > 10
    for e in res['sizes']:
        assert np.isfinite(e['rmse_mean'])
        assert len(e['per_pixel_rmse']) == 225
    assert set(res['references']) == {'NNet', 'identity', 'patch mean'}


@pytest.mark.skipif(not BAG.is_file(), reason='sample bag bags/ardrone_sim.bag not present')
def test_the_package_choice_beats_nothing_moves_where_the_papers_snet_does_not():
    # The paper's SNet loses to identity on this bag (docs/RESULTS.md); what replay and the
    # learner keep (forms chosen by validation, body-frame moves) must not, on the same block.
    res = drone.run_drone(BAG, sizes=(9,), runs=1, max_iter=100, seed=0)
    sel = res['selected']
    assert sel['chosen_runs'][0] in sel['val_rmse_runs'][0]
    assert set(sel['val_rmse_runs'][0]) == {'snet_9', 'residual_9', 'local'}
    identity = res['references']['identity']['rmse_runs'][0]
    assert sel['rmse_runs'][0] < identity
    assert res['sizes'][0]['rmse_runs'][0] > identity
    rows = {row[0]: row for row in drone_tables(res)[0].rows}
    row = rows['chosen by validation, body-frame moves (replay, learner)']
    assert row[1].startswith(f"{sel['rmse_mean']:.4f}")
