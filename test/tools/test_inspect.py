# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``snet-inspect``: draws the maps of a saved SNet, with or without an action grid."""

import cv2
import numpy as np
import pytest

from snet_ros.core.model import SNet
from snet_ros.tools import inspect_model


def _fitted(n_actions, n_sensors=4, n_motors=3, seed=0):
    rng = np.random.default_rng(seed)
    I0 = rng.uniform(size=(4 * n_actions, 225))
    I1 = np.roll(I0, 1, axis=1)
    actions = np.tile(np.arange(n_actions), 4)
    with pytest.warns(Warning):
        return SNet(n_sensors, n_motors, n_actions=n_actions, max_iter=2).fit(I0, I1, actions)


def _check_pngs(paths):
    pngs = [p for p in paths if p.suffix == '.png']
    for p in pngs:
        img = cv2.imread(str(p))
        assert img is not None and img.std() > 1.0, p
    return {p.name for p in pngs}


def test_inspect_draws_grid_maps_of_an_81_action_model_with_extras(tmp_path):
    model = _fitted(81)
    path = tmp_path / 'model.npz'
    model.save(path, extra_arrays={'quantiser_edges': np.zeros((4, 3))},
               extra={'protocol': 'xy', 'node': 'learner'})
    assert inspect_model.main([str(path), '--out', str(tmp_path / 'out')]) == 0
    names = {p.name for p in (tmp_path / 'out').iterdir()}
    assert {'rf_map.png', 'rf_overlap.png', 'mf_map.png', 'index.html',
            'flow_action80.png', 'predictor_action80.png'} <= names
    _check_pngs(list((tmp_path / 'out').iterdir()))
    assert 'u = (4, 4)' in (tmp_path / 'out' / 'index.html').read_text()


def test_inspect_lays_out_a_gridless_replay_model_and_chosen_actions(tmp_path):
    path = tmp_path / 'replay.npz'
    _fitted(7).save(path)
    paths = inspect_model.inspect_model(path, tmp_path / 'out', actions=[2, 5])
    names = _check_pngs(paths)
    assert {'flow_action2.png', 'flow_action5.png', 'predictor_action5.png'} <= names


def test_inspect_refuses_a_missing_file_and_out_of_range_actions(tmp_path, capsys):
    assert inspect_model.main([str(tmp_path / 'none.npz'), '--out', str(tmp_path)]) == 2
    assert 'snet-inspect: error' in capsys.readouterr().err
    path = tmp_path / 'm.npz'
    _fitted(7).save(path)
    assert inspect_model.main([str(path), '--out', str(tmp_path / 'o'), '--actions', '9']) == 2
    assert 'out of range' in capsys.readouterr().err


def test_pick_actions_uses_grid_corners_or_spread_ids():
    assert inspect_model.pick_actions(81, (9, 9))[0] == 80
    assert inspect_model.pick_actions(7) == [0, 2, 4, 6]


def test_inspect_reads_an_online_learner_checkpoint_too(tmp_path):
    from snet_ros.core.online import OnlineSNet
    online = OnlineSNet.from_batch(_fitted(9))
    path = tmp_path / 'online.npz'
    online.save(path)
    assert inspect_model.main([str(path), '--out', str(tmp_path / 'out')]) == 0
    assert 'rf_map.png' in _check_pngs(list((tmp_path / 'out').iterdir()))
