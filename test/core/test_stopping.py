# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""SNet's stopping rules: the plateau rule (default) and the patience rule it keeps reachable."""

import warnings

import numpy as np
import pytest

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.experiments._common import fit_snet
from snet_ros.sim import ACT_XY, make_environment, make_splits


@pytest.fixture(scope='module')
def splits():
    env = make_environment('texture', size=256, random_state=0)
    return make_splits(env, ACT_XY, n_per_action=12, retina_shape=(9, 9), random_state=0)


def _fit(splits, **params):
    train, val, _ = splits
    model = SNet(n_sensors=4, n_motors=4, max_iter=200, random_state=0, **params)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        return model.fit(*train.as_fit_args(), validation=val.as_fit_args())


def _best_curve(model):
    return np.minimum.accumulate([h['val_rmse'] for h in model.history_])


def test_plateau_rule_stops_at_the_first_window_whose_gain_is_within_tol(splits):
    model = _fit(splits, plateau_window=3, plateau_tol=2e-3, patience=1000)
    assert model.stop_reason_ == 'plateau' and model.stopped_
    b, w, k = _best_curve(model), 3, model.n_iter_
    gains = [(b[j - w - 1] - b[j - 1]) / b[j - 1] for j in range(w + 1, k + 1)]
    assert gains[-1] <= 2e-3                       # the window that stopped it
    assert all(g > 2e-3 for g in gains[:-1])       # and no window before it
    assert model.best_iter_ == int(np.argmin([h['val_rmse'] for h in model.history_])) + 1


def test_plateau_tol_none_gives_back_the_patience_rule_on_the_same_trajectory(splits):
    plateau = _fit(splits)                                      # the defaults
    old = _fit(splits, plateau_tol=None)
    assert plateau.stop_reason_ == 'plateau'
    assert old.stop_reason_ in ('patience', 'max_iter') and old.n_iter_ > plateau.n_iter_
    # the rule only decides where to stop: the iterations before are the same
    for a, b in zip(plateau.history_, old.history_):
        assert a['val_rmse'] == b['val_rmse']
    # the patience rule: the last `patience` iterations did not beat r (1 - tol)
    if old.stop_reason_ == 'patience':
        vals = [h['val_rmse'] for h in old.history_]
        ref = np.inf
        for v in vals[:-old.patience]:
            ref = v if v < ref * (1 - old.tol) else ref
        assert all(v >= ref * (1 - old.tol) for v in vals[-old.patience:])


def test_the_alternating_start_is_not_counted_in_the_window(splits):
    model = _fit(splits, init='partition', plateau_window=2, plateau_tol=1.0)
    # tol 1.0 stops at the first window allowed: k - w >= alternating_start (10)
    assert model.stop_reason_ == 'plateau' and model.n_iter_ == 12


@pytest.mark.parametrize('params, match', [
    (dict(plateau_tol=-1e-3), 'plateau_tol must be None or a number >= 0'),
    (dict(plateau_tol='auto'), 'plateau_tol must be None or a number >= 0'),
    (dict(plateau_window=0), 'plateau_window must be a positive integer'),
])
def test_bad_stopping_parameters_are_named(splits, params, match):
    train, _, _ = splits
    with pytest.raises(ValueError, match=match):
        SNet(n_sensors=4, n_motors=4, **params).fit(*train.as_fit_args())


def test_stop_reason_survives_save_and_load(splits, tmp_path):
    model = _fit(splits)
    model.save(tmp_path / 'm.npz')
    assert SNet.load(tmp_path / 'm.npz').stop_reason_ == model.stop_reason_ == 'plateau'


def test_paper_experiments_pin_the_patience_rule(splits):
    train, val, _ = splits
    model, _ = fit_snet(train, val, n_sensors=4, n_motors=4, seed=0, max_iter=3)
    assert model.plateau_tol is None and model.tol == 1e-4 and model.patience == 10


def test_plateau_tolerance_scales_with_the_iterations_cost_above_the_paper_problem():
    # the paper's problem: 8100 triplets, 15x15, 9 RFs, 40 joint steps per iteration
    assert SNet(9, 9)._settings(81, 225, 8100).plateau_tol == pytest.approx(5e-5)
    # smaller problems keep plateau_tol itself
    assert SNet(4, 4)._settings(81, 81, 972).plateau_tol == pytest.approx(5e-5)
    # 32x32 / 36 RFs: 1024 * 36 * 100 steps against 225 * 9 * 40 -> 45.5 times the work
    big = SNet(36, 16)._settings(81, 1024, 8100)
    assert big.s_steps == 100
    assert big.plateau_tol == pytest.approx(5e-5 * 1024 * 36 * 100 / (225 * 9 * 40))
    # capped at 0.5% per window (64x64 / 100 RFs would be 505 times)
    assert SNet(100, 25)._settings(81, 4096, 8100).plateau_tol == pytest.approx(5e-3)
    assert SNet(9, 9, plateau_tol=None)._settings(81, 225).plateau_window == 0
