# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Exafference with the sim's external object: the learned score vs frame differencing."""

import itertools

import numpy as np
import pytest

from snet_ros.experiments import exafference as ex


def _pairwise_auc(scores, labels):
    pos = [s for s, y in zip(scores, labels) if y]
    neg = [s for s, y in zip(scores, labels) if not y]
    wins = sum(1.0 if p > n else 0.5 if p == n else 0.0 for p, n in itertools.product(pos, neg))
    return wins / (len(pos) * len(neg))


def test_roc_auc_is_the_share_of_correctly_ordered_pairs_with_ties_as_half():
    rng = np.random.default_rng(0)
    scores = rng.integers(0, 6, 40).astype(float)        # many ties
    labels = rng.random(40) < 0.4
    assert ex.roc_auc(scores, labels) == pytest.approx(_pairwise_auc(scores, labels))
    assert ex.roc_auc([1, 2, 3, 4], [0, 0, 1, 1]) == 1.0
    assert ex.roc_auc([4, 3, 2, 1], [0, 0, 1, 1]) == 0.0


@pytest.mark.parametrize('scores, labels, match', [
    ([1, 2], [1, 1], 'both classes'),
    ([1, np.nan], [0, 1], 'NaN'),
    ([1, 2, 3], [0, 1], 'labels'),
])
def test_roc_auc_refuses_bad_input(scores, labels, match):
    with pytest.raises(ValueError, match=match):
        ex.roc_auc(scores, labels)


def test_learner_scores_keep_outliers_out_of_the_level():
    # Constant residuals of value v have RMSE |v|.
    residuals = np.array([1.0, -1.0, 10.0, 1.0])[:, None] * np.ones((1, 9))
    scores = ex.learner_scores(residuals, level0=1.0, alpha=0.5, threshold=3.0)
    assert np.allclose(scores, [1.0, 1.0, 10.0, 1.0])    # the 10 did not raise the level
    scores = ex.learner_scores(np.full((2, 4), 2.0), level0=1.0, alpha=0.5, threshold=3.0)
    assert np.allclose(scores, [2.0, 2.0 / 1.5])


def test_the_learned_score_beats_frame_differencing_on_the_down_looking_demo_flight():
    frames, poses, visible, _ = ex.down_object_flight(360.0, 240.0, seed=0)
    res = ex.exafference_auc(frames, poses, visible, 240.0, seed=0)
    assert res['n_exafferent'] > 30 and res['n_scored'] - res['n_exafferent'] > 30
    assert res['auc_learned'] >= 0.95
    assert res['auc_learned'] > res['auc_frame_difference']


@pytest.fixture(scope='module')
def forward_flight():
    # A short forward flight: 160 s to learn from, then 80 s with the object.
    return ex.forward_object_flight(240.0, 160.0, seed=0, oversample=2)


def test_the_oracle_residual_separates_the_object_on_a_forward_flight(forward_flight):
    frames, poses, visible, camera = forward_flight
    res = ex.exafference_auc(frames, poses, visible, 160.0, seed=0, geometry=camera)
    assert res['n_exafferent'] > 15 and res['n_scored'] - res['n_exafferent'] > 15
    # What a forward model as good as the scene's geometry gives: the target is reachable.
    assert res['rmse_clean']['oracle'] < 0.5 * res['rmse_clean']['identity']
    assert res['auc_oracle'] >= 0.95
    assert res['auc_oracle'] > res['auc_frame_difference']


def test_the_learned_score_beats_frame_differencing_on_a_forward_flight(forward_flight):
    # The learner's own choice among its forms (the paper's SNet alone predicts forward
    # flights worse than identity, and its score loses to frame differencing there).
    frames, poses, visible, _ = forward_flight
    res = ex.exafference_auc(frames, poses, visible, 160.0, seed=0)
    assert res['auc_learned'] >= 0.95, res
    assert res['auc_learned'] > res['auc_frame_difference'], res


def test_a_model_that_predicts_no_change_scores_like_frame_differencing():
    from snet_ros.core.baselines import IdentityPredictor
    frames, poses, visible, _ = ex.down_object_flight(120.0, 80.0, seed=1)
    res = ex.exafference_auc(frames, poses, visible, 80.0, seed=1, alpha=0.0,
                             make_model=lambda n, shape: IdentityPredictor(n_actions=n))
    # With a fixed level the score is rmse(i1 - i0) / L: the same ranking.
    assert res['auc_learned'] == pytest.approx(res['auc_frame_difference'])


def test_exafference_auc_refuses_an_object_before_its_start():
    frames, poses, visible, _ = ex.down_object_flight(40.0, 10.0, seed=0)
    with pytest.raises(ValueError, match='before object_start_s'):
        ex.exafference_auc(frames, poses, visible, 30.0)
