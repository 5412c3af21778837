# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The exafference scorer: the formula, the update rate alpha and the threshold."""

import numpy as np
import pytest

from snet_ros.core import ExafferenceScorer, residual_rmse


def _residual(rmse, n=225, seed=0):
    """Return a residual of ``n`` pixels whose RMSE is exactly ``rmse``."""
    r = np.random.default_rng(seed).standard_normal(n)
    return r * (rmse / np.sqrt(np.mean(r ** 2)))


def test_residual_rmse_is_the_root_mean_square():
    assert residual_rmse([3.0, -4.0]) == pytest.approx(np.sqrt(12.5))
    assert residual_rmse(np.zeros(9)) == 0.0


def test_score_is_the_residual_rmse_over_the_level():
    scorer = ExafferenceScorer(alpha=0.0, threshold=3.0, level=0.05)
    out = scorer.score(_residual(0.1))
    assert out.rmse == pytest.approx(0.1)
    assert out.level == 0.05
    assert out.score == pytest.approx(2.0)


def test_a_frame_below_the_threshold_moves_the_level_by_alpha():
    scorer = ExafferenceScorer(alpha=0.25, threshold=3.0, level=0.04)
    out = scorer.score(_residual(0.08))
    assert out.updated and out.level == 0.04          # scored against the level before it
    assert scorer.level_ == pytest.approx(0.75 * 0.04 + 0.25 * 0.08)
    # the recursion L <- (1 - a) L + a e converges to a constant e geometrically
    for _ in range(200):
        scorer.score(_residual(0.06))
    assert scorer.level_ == pytest.approx(0.06, rel=1e-12)
    assert scorer.n_updates_ == 201


def test_alpha_zero_keeps_the_start_level_and_alpha_one_follows_the_last_frame():
    still = ExafferenceScorer(alpha=0.0, level=0.05)
    follow = ExafferenceScorer(alpha=1.0, level=0.05)
    for e in (0.03, 0.07, 0.06):
        still.score(_residual(e))
        follow.score(_residual(e))
    assert still.level_ == 0.05
    assert follow.level_ == pytest.approx(0.06)


def test_frames_at_or_above_the_threshold_leave_the_level_alone():
    scorer = ExafferenceScorer(alpha=0.5, threshold=3.0, level=0.25)
    high = scorer.score(np.full(4, 2.5))             # score 10: something else moved
    assert high.score == 10.0 and not high.updated
    assert scorer.level_ == 0.25
    edge = scorer.score(np.full(4, 0.75))             # score exactly 3: not below it
    assert edge.score == 3.0 and not edge.updated and scorer.level_ == 0.25
    scorer.configure(alpha=0.5, threshold=3.5)        # a higher threshold lets it update
    assert scorer.score(np.full(4, 0.75)).updated
    assert scorer.level_ == 0.5


def test_without_a_level_the_first_frame_sets_it_and_scores_one():
    scorer = ExafferenceScorer(alpha=0.1)
    first = scorer.score(_residual(0.07))
    assert first.score == pytest.approx(1.0) and first.level == pytest.approx(0.07)
    assert scorer.level_ == pytest.approx(0.07)
    # an all-zero first residual gives level 1, not a division by zero
    zero = ExafferenceScorer()
    assert zero.score(np.zeros(9)).score == 0.0 and zero.level_ == pytest.approx(0.95)


def test_update_false_scores_without_learning_and_set_level_restarts():
    scorer = ExafferenceScorer(alpha=0.5, level=0.05)
    out = scorer.score(_residual(0.05), update=False)
    assert out.score == pytest.approx(1.0) and not out.updated and scorer.level_ == 0.05
    scorer.set_level(0.1)
    assert scorer.level_ == 0.1 and scorer.n_updates_ == 0
    scorer.set_level(0.0)                             # not a level: the next frame sets it
    assert scorer.level_ is None


@pytest.mark.parametrize('kwargs, match', [
    ({'alpha': -0.1}, r'alpha.*\[0, 1\]'),
    ({'alpha': 1.5}, r'alpha.*\[0, 1\]'),
    ({'threshold': 0.0}, r'threshold.*> 0'),
    ({'threshold': float('nan')}, r'threshold.*> 0'),
])
def test_bad_alpha_or_threshold_is_refused_with_its_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ExafferenceScorer(**kwargs)


def test_a_non_finite_or_empty_residual_is_refused():
    scorer = ExafferenceScorer(level=0.05)
    with pytest.raises(ValueError, match='NaN or inf'):
        scorer.score(np.array([0.1, np.nan]))
    with pytest.raises(ValueError, match='empty'):
        scorer.score(np.zeros(0))
    assert scorer.level_ == 0.05
