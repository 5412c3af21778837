# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
import numpy as np
import pytest

from snet_ros.core.errors import ModelFileError, NotFittedError
from snet_ros.io.errors import UnknownActionError
from snet_ros.io.quantiser import ActionCoder, MotionQuantiser, kmeans_1d


def _optimal_inertia(x, k):
    """Exact 1-D k-means by dynamic programming over the sorted data (O(k n^2))."""
    xs = np.sort(x)
    n = xs.size
    cs = np.concatenate(([0.0], np.cumsum(xs)))
    cs2 = np.concatenate(([0.0], np.cumsum(xs ** 2)))

    def cost(i, j):  # points i..j-1 in one cluster
        s = cs[j] - cs[i]
        return cs2[j] - cs2[i] - s * s / (j - i)

    best = np.full((k + 1, n + 1), np.inf)
    best[0, 0] = 0.0
    for m in range(1, k + 1):
        for j in range(m, n + 1):
            best[m, j] = min(best[m - 1, i] + cost(i, j) for i in range(m - 1, j))
    return best[k, n]


def _clusters(seed=0, n=60):
    rng = np.random.default_rng(seed)
    true = np.array([-3.0, -1.0, 0.5, 4.0])
    return true, np.concatenate([c + 0.05 * rng.standard_normal(n // 4) for c in true])


def test_kmeans_1d_recovers_well_separated_clusters():
    true, x = _clusters()
    result = kmeans_1d(x, 4, random_state=0)
    np.testing.assert_allclose(result.centres, true, atol=0.05)
    np.testing.assert_allclose(result.edges, 0.5 * (result.centres[1:] + result.centres[:-1]))
    assert result.converged


@pytest.mark.parametrize('seed', range(5))
def test_kmeans_1d_reaches_the_exact_optimum_on_small_noisy_data(seed):
    x = np.random.default_rng(seed).standard_normal(40)
    result = kmeans_1d(x, 3, random_state=seed, n_init=8)
    assert result.inertia == pytest.approx(_optimal_inertia(x, 3), rel=1e-2)


def test_kmeans_1d_is_deterministic_for_a_seed():
    x = np.random.default_rng(1).standard_normal(500)
    a, b = kmeans_1d(x, 4, random_state=7), kmeans_1d(x, 4, random_state=7)
    np.testing.assert_array_equal(a.centres, b.centres)


def test_kmeans_1d_gives_fewer_clusters_for_few_unique_values():
    assert kmeans_1d(np.zeros(10), 4).centres.tolist() == [0.0]
    assert kmeans_1d([1.0, 2.0, 1.0], 4).centres.tolist() == [1.0, 2.0]


def test_kmeans_1d_quantile_init_also_works():
    true, x = _clusters()
    np.testing.assert_allclose(kmeans_1d(x, 4, init='quantile').centres, true, atol=0.05)


def test_quantiser_handles_a_constant_axis_with_one_bin():
    true, x = _clusters()
    motions = np.stack([x, np.zeros_like(x)], axis=1)
    q = MotionQuantiser(n_bins=4).fit(motions)
    assert q.n_bins_.tolist() == [4, 1]
    bins = q.transform(motions)
    assert set(bins[:, 1].tolist()) == {0} and q.n_actions_ == 4


def test_quantiser_bins_are_nearest_centres_with_ties_going_lower():
    q = MotionQuantiser(n_bins=2).fit([[0.0], [0.0], [2.0], [2.0]])
    assert q.edges_[0].tolist() == [1.0]
    assert q.transform([[0.9], [1.0], [1.1], [-5.0], [9.0]])[:, 0].tolist() == [0, 0, 1, 0, 1]


def test_action_ids_follow_first_appearance_or_sorted_order():
    bins = [[1, 0], [0, 0], [1, 0], [0, 1]]
    assert ActionCoder().fit(bins).encode(bins).tolist() == [0, 1, 0, 2]
    assert ActionCoder(order='sorted').fit(bins).encode(bins).tolist() == [2, 0, 2, 1]


def test_action_coder_unknown_error_names_the_combination():
    coder = ActionCoder(unknown='error').fit([[0, 0]])
    with pytest.raises(UnknownActionError, match=r'1 bin combinations .*\(1, 1\)'):
        coder.encode([[1, 1]])


def test_action_coder_unknown_ignore_returns_minus_one():
    coder = ActionCoder(unknown='ignore').fit([[0, 0]])
    assert coder.encode([[1, 1], [0, 0]]).tolist() == [-1, 0]
    assert coder.n_actions_ == 1


def test_action_coder_unknown_new_grows_in_order_of_appearance():
    coder = ActionCoder(unknown='new').fit([[0, 0]])
    assert coder.encode([[2, 2], [1, 1], [2, 2], [0, 0]]).tolist() == [1, 2, 1, 0]
    assert coder.n_actions_ == 3 and coder.decode([1, 2]).tolist() == [[2, 2], [1, 1]]
    assert coder.encode([[1, 1]]).tolist() == [2]


def test_unfitted_quantiser_raises_not_fitted():
    with pytest.raises(NotFittedError, match='MotionQuantiser.transform'):
        MotionQuantiser().transform([[0.0]])


def test_quantiser_rejects_nan_motions_and_wrong_width():
    with pytest.raises(ValueError, match=r'MotionQuantiser.fit \(motions\): 1 rows'):
        MotionQuantiser().fit([[0.0, np.nan], [1.0, 1.0]])
    q = MotionQuantiser().fit([[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match=r'expected shape \(n, 2\)'):
        q.transform([[0.0, 0.0, 0.0]])


def test_quantiser_save_load_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    motions = np.column_stack([rng.standard_normal(200), rng.standard_normal(200),
                               np.zeros(200), rng.standard_normal(200) * 0.1])
    q = MotionQuantiser(n_bins=4, unknown='new').fit(motions)
    path = tmp_path / 'quantiser.npz'
    q.save(path)
    back = MotionQuantiser.load(path)
    for a, b in zip(q.centres_, back.centres_):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(q.edges_, back.edges_):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(back.encode(motions), q.encode(motions))
    assert back.unknown == 'new' and back.n_actions_ == q.n_actions_
    np.testing.assert_allclose(back.action_motions(), q.action_motions())
    with pytest.raises(ModelFileError, match='expected a'):
        ActionCoder.load(path)


def test_action_coder_save_load_round_trip(tmp_path):
    coder = ActionCoder(order='sorted').fit([[3, 1], [0, 2]])
    coder.save(tmp_path / 'coder.npz')
    back = ActionCoder.load(tmp_path / 'coder.npz')
    assert back.order == 'sorted' and back.table_.tolist() == coder.table_.tolist()


def test_quantiser_on_paper_sized_motions_yields_at_most_256_actions():
    rng = np.random.default_rng(0)
    motions = rng.standard_normal((556, 4)) * [1.0, 1.0, 0.05, 0.2]
    q = MotionQuantiser().fit(motions)
    ids = q.encode(motions)
    assert q.n_bins_.tolist() == [4, 4, 4, 4]
    assert ids.min() == 0 and ids.max() == q.n_actions_ - 1 <= 255
