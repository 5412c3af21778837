# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The shared candidate selection of replay and the learner."""

import numpy as np
import pytest

from snet_ros.core.errors import ModelFileError
from snet_ros.core.local import LocalResidual
from snet_ros.core.model import SNet
from snet_ros.core.persistence import save_npz_atomic
from snet_ros.core.residual import ResidualSNet
from snet_ros.core.selection import (
    fit_and_select,
    load_model,
    make_candidates,
    select_best,
)


def test_select_best_takes_the_lowest_validation_rmse():
    results = {'a': {'val_rmse': 0.3, 'train_rmse': 0.1},
               'b': {'val_rmse': 0.2, 'train_rmse': 0.5},
               'c': {'error': 'boom'}}
    assert select_best(results) == ('b', 'val_rmse')
    assert select_best(results, names=['a', 'c']) == ('a', 'val_rmse')


def test_select_best_falls_back_to_training_rmse_and_breaks_ties_by_order():
    results = {'a': {'val_rmse': None, 'train_rmse': 0.4}, 'b': {'train_rmse': 0.4}}
    assert select_best(results) == ('a', 'train_rmse')
    assert select_best({'x': {'error': 'e'}}) == (None, None)
    assert select_best({'x': {'val_rmse': float('nan'), 'train_rmse': 0.2}}) == ('x', 'train_rmse')


def test_make_candidates_keeps_the_paper_snet_at_its_defaults():
    cands = make_candidates((9, 16), 9, n_actions=5, retina_shape=(4, 4))
    assert list(cands) == ['snet_9', 'snet_16', 'residual_9', 'residual_16', 'local']
    default = SNet(n_sensors=9, n_motors=9, n_actions=5, retina_shape=(4, 4)).get_params()
    assert cands['snet_9'].get_params() == default
    with pytest.raises(ValueError, match='forms'):
        make_candidates(forms=('paper', 'cnn'))


def _triplets(n=90, side=4, seed=0):
    rng = np.random.default_rng(seed)
    I0 = rng.random((n, side * side))
    actions = rng.integers(0, 3, n)
    I1 = I0 + 0.01 * rng.standard_normal(I0.shape)     # almost nothing moves
    return I0, I1, actions


@pytest.mark.filterwarnings('ignore::snet_ros.core.errors.ConvergenceWarning')
def test_fit_and_select_returns_the_candidate_with_the_lowest_validation_rmse():
    I0, I1, actions = _triplets()
    cands = make_candidates((4,), 2, n_actions=3, retina_shape=(4, 4), max_iter=5,
                            motion=False)
    train, val = (I0[:60], I1[:60], actions[:60]), (I0[60:], I1[60:], actions[60:])
    name, fitted, results = fit_and_select(cands, train, val)
    vals = {k: v['val_rmse'] for k, v in results.items()}
    assert name == min(vals, key=vals.get)
    assert results[name]['val_rmse'] == pytest.approx(fitted[name].rmse(*val))
    # the paper's form cannot say "nothing moved"; the residual forms start there
    assert results['snet_4']['val_rmse'] > results[name]['val_rmse']
    assert {v['form'] for v in results.values()} == {'paper', 'residual', 'local'}


@pytest.mark.filterwarnings('ignore::snet_ros.core.errors.ConvergenceWarning')
def test_load_model_reads_every_kind_and_names_a_foreign_one(tmp_path):
    I0, I1, actions = _triplets(40)
    models = [SNet(4, 2, max_iter=2), ResidualSNet(4, 2, movement='free', max_iter=2),
              LocalResidual(retina_shape=(4, 4))]
    for k, model in enumerate(models):
        model.fit(I0, I1, actions)
        model.save(tmp_path / f'{k}.npz')
        back = load_model(tmp_path / f'{k}.npz')
        assert type(back) is type(model)
        np.testing.assert_allclose(back.predict(I0, actions), model.predict(I0, actions))
    save_npz_atomic(tmp_path / 'other.npz', {'x': np.zeros(2)}, kind='snet_ros.Other', version=1)
    with pytest.raises(ModelFileError, match='snet_ros.Other'):
        load_model(tmp_path / 'other.npz')
    with pytest.raises(ModelFileError, match='no such file'):
        load_model(tmp_path / 'missing.npz')
