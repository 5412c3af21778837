# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""OnlineSNet: learning from a stream, bounded memory, forgetting, new actions, files."""

import warnings

import numpy as np
import pytest

from snet_ros.core import _solver
from snet_ros.core.errors import ConvergenceWarning, ModelFileError, NotFittedError
from snet_ros.core.model import SNet
from snet_ros.core.online import OnlineSNet
from snet_ros.sim import ACT_XY, make_environment, make_triplets

SMALL = {'n_sensors': 4, 'n_motors': 4, 'buffer_size': 300, 'warmup': 50, 's_every': 10,
         's_steps': 3}


@pytest.fixture(scope='module')
def stream():
    env = make_environment('texture', size=128, random_state=0)
    return make_triplets(env, ACT_XY, n_per_action=8, retina_shape=(7, 7), random_state=0)


@pytest.fixture(scope='module')
def test_set():
    env = make_environment('texture', size=128, random_state=0)
    return make_triplets(env, ACT_XY, n_per_action=3, retina_shape=(7, 7), random_state=1)


def feed(model, triplets, start=0, stop=None, batch=1):
    stop = len(triplets.actions) if stop is None else stop
    for lo in range(start, stop, batch):
        hi = min(stop, lo + batch)
        model.partial_fit(triplets.I0[lo:hi], triplets.I1[lo:hi], triplets.actions[lo:hi])
    return model


def test_partial_fit_reduces_the_error_on_a_stream(stream, test_set):
    model = OnlineSNet(**SMALL, n_actions=81, random_state=0)
    args = (test_set.I0, test_set.I1, test_set.actions)
    feed(model, stream, 0, 40)       # before the warmup: the starting point (P = 0)
    start = model.rmse(*args)
    feed(model, stream, 40, 100)
    early = model.rmse(*args)
    feed(model, stream, 100)
    feed(model, stream)              # a second pass
    assert model.rmse(*args) < 0.95 * early < 0.5 * start
    assert model.n_seen_ == 2 * len(stream.actions)
    assert model.n_s_steps_ >= 1 and model.history_[-1]['n_seen'] <= model.n_seen_
    for arr in (model.S_, model.M_, model.P_):
        assert np.all(arr >= 0)


def test_single_triplet_may_be_given_as_one_dimensional_rows(stream):
    a = OnlineSNet(**SMALL).partial_fit(stream.I0[0], stream.I1[0], int(stream.actions[0]))
    b = OnlineSNet(**SMALL).partial_fit(stream.I0[:1], stream.I1[:1], stream.actions[:1])
    np.testing.assert_array_equal(a.code_xx_, b.code_xx_)


def test_memory_is_bounded_by_the_buffer_not_the_stream(stream):
    model = OnlineSNet(**SMALL)
    feed(model, stream, 0, 150, batch=5)
    size_early = model.memory_bytes()
    feed(model, stream, 150, batch=5)
    assert model.memory_bytes() == size_early
    X, _, _, w = model.buffer_data()
    assert X.shape[0] == SMALL['buffer_size'] < model.n_seen_
    assert len(model.history_) <= 1000


def test_statistics_equal_the_weighted_buffer_after_evictions(stream):
    model = OnlineSNet(**{**SMALL, 's_every': 10**6}, forgetting=0.98)
    feed(model, stream, 0, 420, batch=7)   # 120 evictions, no S step since the warmup
    X, Y, acts, w = model.buffer_data()
    root = np.sqrt(w)[:, None]
    data = _solver.prepare_data(X * root, Y * root, acts, model.n_actions_, dtype=np.float64)
    A, B = _solver.code_stats(model.S_, data)
    np.testing.assert_allclose(model.code_xx_, A, atol=1e-9)
    np.testing.assert_allclose(model.code_xy_, B, atol=1e-9)


def test_forgetting_weights_older_triplets_less(stream):
    lam = 0.9
    model = OnlineSNet(**{**SMALL, 'warmup': 10**6}, forgetting=lam, n_actions=81)
    I0, I1 = stream.I0, stream.I1
    model.partial_fit(I0[:1], I1[:1], [0])
    model.partial_fit(I0[1:11], I1[1:11], np.ones(10, dtype=int))
    assert model.action_weight_[0] == pytest.approx(lam ** 10)
    assert model.action_weight_[1] == pytest.approx(sum(lam ** k for k in range(10)))
    _, _, acts, w = model.buffer_data()
    np.testing.assert_allclose(w, lam ** np.arange(10, -1, -1))
    o = model.S_ @ I0[0]
    np.testing.assert_allclose(model.code_xx_[0], lam ** 10 * np.outer(o, o))


def test_forgetting_one_keeps_full_weights(stream):
    model = OnlineSNet(**{**SMALL, 'warmup': 10**6}, forgetting=1.0)
    feed(model, stream, 0, 40, batch=8)
    np.testing.assert_array_equal(model.buffer_data()[3], np.ones(40))


def test_a_new_action_grows_m_and_predicts(stream):
    keep = stream.actions < 40
    model = OnlineSNet(**SMALL, n_actions=40)
    model.partial_fit(stream.I0[keep][:200], stream.I1[keep][:200], stream.actions[keep][:200])
    P_before = model.predict(stream.I0[:5], np.zeros(5, dtype=int))
    new = np.flatnonzero(stream.actions == 60)[:3]
    model.partial_fit(stream.I0[new], stream.I1[new], stream.actions[new])
    assert model.n_actions_ == 61 and model.M_.shape == (61, 4)
    assert [g['action'] for g in model.grown_actions_] == list(range(40, 61))
    assert all(g['init'] == 'mean' for g in model.grown_actions_)
    pred = model.predict(stream.I0[new], stream.actions[new])
    assert pred.shape == (3, 49) and np.all(np.isfinite(pred))
    with pytest.raises(ValueError, match=r'actions.*out of range \[0, 61\)'):
        model.predict(stream.I0[:1], [61])
    # the gauge rescaling for the new action count leaves known predictions as they were,
    # up to the P/M steps taken on the three new triplets
    assert np.abs(model.predict(stream.I0[:5], np.zeros(5, dtype=int)) - P_before).max() < 0.2


def test_a_new_action_starts_from_the_nearest_known_motion(stream):
    model = OnlineSNet(**{**SMALL, 'warmup': 10**6}, n_actions=3)
    motion = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]])
    model.partial_fit(stream.I0[:3], stream.I1[:3], [0, 1, 2], motion=motion)
    M_before = model.M_.copy()
    model.partial_fit(stream.I0[3], stream.I1[3], 3, motion=[3.5, 0.5])
    assert model.grown_actions_ == [{'action': 3, 'at_triplet': 3, 'init': 'nearest:1'}]
    ratio = model.M_[3] / M_before[1]
    np.testing.assert_allclose(ratio, ratio[0])   # same row, up to the gauge rescaling


def test_new_actions_error_mode_raises_naming_actions(stream):
    model = OnlineSNet(**SMALL, n_actions=5, new_actions='error')
    with pytest.raises(ValueError, match=r'partial_fit \(actions\).*out of range \[0, 5\)'):
        model.partial_fit(stream.I0[:2], stream.I1[:2], [1, 7])


def test_same_seed_gives_the_same_model(stream):
    a = feed(OnlineSNet(**SMALL, random_state=3), stream, 0, 200, batch=4)
    b = feed(OnlineSNet(**SMALL, random_state=3), stream, 0, 200, batch=4)
    c = feed(OnlineSNet(**SMALL, random_state=4), stream, 0, 200, batch=4)
    np.testing.assert_array_equal(a.S_, b.S_)
    np.testing.assert_array_equal(a.P_, b.P_)
    assert not np.array_equal(a.S_, c.S_)


@pytest.mark.parametrize('args, match', [
    (lambda s: (s.I0[:3, :48], s.I1[:3], s.actions[:3]), r'partial_fit \(I1\)'),
    (lambda s: (s.I0[:3], s.I1[:2], s.actions[:3]), r'partial_fit \(I1\): expected 3 rows'),
    (lambda s: (s.I0[:3], s.I1[:3], s.actions[:2]), r'partial_fit \(actions\)'),
    (lambda s: (s.I0[:3], s.I1[:3], [0, -1, 2]), r'partial_fit \(actions\).*negative'),
    (lambda s: (np.full((3, 49), np.nan), s.I1[:3], s.actions[:3]), r'partial_fit \(I0\).*NaN'),
])
def test_bad_input_raises_value_error_naming_the_argument(stream, args, match):
    with pytest.raises(ValueError, match=match):
        OnlineSNet(**SMALL).partial_fit(*args(stream))


def test_bad_input_after_the_first_batch_names_the_pixel_count(stream):
    model = OnlineSNet(**SMALL).partial_fit(stream.I0[:3], stream.I1[:3], stream.actions[:3])
    with pytest.raises(ValueError, match=r'partial_fit \(I0\): expected shape \(n, 49\)'):
        model.partial_fit(stream.I0[:3, :25], stream.I1[:3, :25], stream.actions[:3])
    with pytest.raises(ValueError, match=r'partial_fit \(motion\)'):
        model.partial_fit(stream.I0[:3], stream.I1[:3], stream.actions[:3],
                          motion=np.zeros((2, 2)))


@pytest.mark.parametrize('params, match', [
    ({'forgetting': 0.0}, 'forgetting'), ({'forgetting': 1.5}, 'forgetting'),
    ({'buffer_size': 0}, 'buffer_size'), ({'new_actions': 'reuse'}, 'new_actions'),
    ({'warmup': -1}, 'warmup'), ({'s_block': 'P'}, 's_block'),
])
def test_bad_parameters_raise_value_error_naming_them(stream, params, match):
    with pytest.raises(ValueError, match=match):
        OnlineSNet(**{**SMALL, **params}).partial_fit(stream.I0[:2], stream.I1[:2], [0, 1])


def test_predict_before_any_triplet_raises_not_fitted():
    with pytest.raises(NotFittedError, match='OnlineSNet.predict'):
        OnlineSNet().predict(np.zeros((1, 49)), [0])


def test_save_load_round_trip_continues_identically(stream, tmp_path):
    model = feed(OnlineSNet(**SMALL, forgetting=0.99), stream, 0, 330, batch=3)
    path = tmp_path / 'online.npz'
    model.save(path)
    loaded = OnlineSNet.load(path)
    assert loaded.get_params() == model.get_params()
    for name in ('S_', 'M_', 'P_', 'code_xx_', 'code_xy_', 'action_weight_'):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(model, name))
    feed(model, stream, 330, 400, batch=3)
    feed(loaded, stream, 330, 400, batch=3)
    np.testing.assert_array_equal(loaded.S_, model.S_)
    np.testing.assert_array_equal(loaded.P_, model.P_)
    assert loaded.n_seen_ == model.n_seen_ == 400


def test_load_rejects_another_kind_of_file(stream, tmp_path):
    path = tmp_path / 'batch.npz'
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        SNet(4, 4, max_iter=2).fit(stream.I0[:200], stream.I1[:200], stream.actions[:200]).save(
            path)
    with pytest.raises(ModelFileError, match='expected a .snet_ros.OnlineSNet'):
        OnlineSNet.load(path)


def test_from_batch_starts_at_the_batch_model_and_keeps_it_through_warmup(stream, test_set):
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        # the random start, OnlineSNet's own, which the 5% margin below was set for
        batch = SNet(4, 4, max_iter=15, init='partition', random_state=0).fit(
            stream.I0, stream.I1, stream.actions)
    online = OnlineSNet.from_batch(batch, buffer_size=300, warmup=100)
    args = (test_set.I0, test_set.I1, test_set.actions)
    assert online.rmse(*args) == pytest.approx(batch.rmse(*args))
    feed(online, stream, 0, 99)
    np.testing.assert_array_equal(online.P_, batch.P_)    # no update before the warmup
    preloaded = OnlineSNet.from_batch(batch, stream.I0, stream.I1, stream.actions,
                                      buffer_size=300)
    assert preloaded.buffer_data()[0].shape[0] == 300
    feed(preloaded, stream, 0, 100)
    assert preloaded.rmse(*args) < 1.05 * batch.rmse(*args)
    np.testing.assert_allclose(online.to_snet().predict(test_set.I0, test_set.actions),
                               online.predict(test_set.I0, test_set.actions), atol=1e-12)


def test_prequential_error_is_scored_before_learning(stream):
    model = OnlineSNet(**{**SMALL, 'warmup': 10**6}, forgetting=0.5, n_actions=81)
    model.partial_fit(stream.I0[:1], stream.I1[:1], stream.actions[:1])
    # P starts at 0, so the first prediction is all zeros
    assert model.prequential_rmse_ == pytest.approx(float(np.sqrt(np.mean(stream.I1[0] ** 2))))
    model.partial_fit(stream.I0[1:2], stream.I1[1:2], stream.actions[1:2])
    mse = np.mean(stream.I1[:2] ** 2, axis=1)
    expected = np.sqrt((0.5 * mse[0] + mse[1]) / 1.5)
    assert model.prequential_rmse_ == pytest.approx(float(expected))


def test_joint_periodic_step_also_moves_m_and_p_and_keeps_the_gauge(stream, test_set):
    model = OnlineSNet(**SMALL, n_actions=81, s_block='joint')
    feed(model, stream, 0, 200, batch=10)
    assert model.n_s_steps_ >= 10
    assert np.linalg.norm(model.S_) == pytest.approx(np.sqrt(4))
    assert np.linalg.norm(model.M_) == pytest.approx(np.sqrt(81))
    assert model.rmse(test_set.I0, test_set.I1, test_set.actions) < 0.25


def test_refine_descends_the_buffer_loss_without_taking_data():
    rng = np.random.default_rng(0)
    env = make_environment('texture', size=128, random_state=0)
    data = make_triplets(env, 'xy', 4, (7, 7), rng)
    online = OnlineSNet(4, 4, n_actions=81, forgetting=1.0, buffer_size=400, warmup=0,
                        s_steps=5)
    online.partial_fit(data.I0, data.I1, data.actions)
    seen, before = online.n_seen_, online.rmse(data.I0, data.I1, data.actions)
    online.refine(3)
    after = online.rmse(data.I0, data.I1, data.actions)
    assert online.n_seen_ == seen and after < before
    rmses = [h['buffer_rmse'] for h in online.history_[-3:]]
    assert rmses == sorted(rmses, reverse=True)
    with pytest.raises(ValueError, match='n_rounds'):
        online.refine(-1)
