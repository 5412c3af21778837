# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""ResidualSNet: i1' = i0 + S^T (P^a - Q) S i0, its gradients, fit and model files."""

import numpy as np
import pytest

from snet_ros.core import _residual
from snet_ros.core.errors import ModelFileError
from snet_ros.core.residual import ResidualSNet, action_motion_from
from snet_ros.core.selection import load_model

pytestmark = pytest.mark.filterwarnings('ignore::snet_ros.core.errors.ConvergenceWarning')


def shift_triplets(n=240, side=8, seed=0):
    """Smooth random images moved by -1, 0 or +1 columns (action = shift + 1), wrap-around."""
    rng = np.random.default_rng(seed)
    u = 2 * np.pi * np.arange(side) / side        # periodic low frequencies: smooth images
    img = 0.5 + sum(0.1 * rng.standard_normal((n, 1, 1)) * np.cos(fy * u[:, None] + fx * u
                                                                 + rng.uniform(0, 6.3, (n, 1, 1)))
                    for fy, fx in ((0, 1), (1, 0), (1, 1), (1, -1)))
    actions = rng.integers(0, 3, n)
    moved = np.stack([np.roll(im, a - 1, axis=1) for im, a in zip(img, actions)])
    motion = np.stack([actions - 1.0, np.zeros(n), np.zeros(n), np.zeros(n)], axis=1)
    return img.reshape(n, -1), moved.reshape(n, -1), actions, motion


def fitted(**kw):
    I0, I1, actions, motion = shift_triplets()
    params = dict(n_sensors=9, n_motors=3, max_iter=15, random_state=0)
    params.update(kw)
    model = ResidualSNet(**params)
    am = action_motion_from(motion, actions, 3)
    model.fit(I0[:200], I1[:200], actions[:200],
              validation=(I0[200:], I1[200:], actions[200:]), action_motion=am)
    return model, (I0, I1, actions)


def test_predict_has_the_images_shape_and_beats_identity_on_shifts():
    model, (I0, I1, actions) = fitted()
    pred = model.predict(I0[200:], actions[200:])
    assert pred.shape == I0[200:].shape
    identity = np.sqrt(np.mean((I0[200:] - I1[200:]) ** 2))
    assert model.rmse(I0[200:], I1[200:], actions[200:]) < 0.75 * identity


def test_zero_correction_is_the_identity_exactly():
    model, (I0, _, actions) = fitted(max_iter=2)
    model.P_ = np.zeros_like(model.P_)
    model.Q_ = np.zeros_like(model.Q_)
    np.testing.assert_array_equal(model.predict(I0, actions), I0)


def test_correction_is_s_transpose_times_p_minus_q_times_s():
    model, (I0, _, actions) = fitted(max_iter=2)
    D = model.corrections()
    n = 5
    expected = np.stack([I0[k] + model.S_.T @ D[actions[k]] @ model.S_ @ I0[k]
                         for k in range(n)])
    np.testing.assert_allclose(model.predict(I0[:n], actions[:n]), expected, atol=1e-12)
    np.testing.assert_allclose(D, model.predictors() - model.Q_, atol=1e-12)
    assert np.all(model.predictors() >= 0) and np.all(model.Q_ >= 0)


@pytest.mark.parametrize('alpha', [0.0, 0.3])
def test_gradients_match_finite_differences(alpha):
    rng = np.random.default_rng(1)
    n, n_pixels, ns, nf, nm, n_actions = 12, 10, 3, 4, 2, 5
    X, T = rng.random((n, n_pixels)), rng.standard_normal((n, n_pixels))
    actions = rng.integers(0, n_actions, n)
    F = rng.random((n_actions, nf))
    blocks = [rng.random((ns, n_pixels)), rng.random((nf, nm)), rng.random((nm, ns, ns)),
              rng.random((ns, ns))]

    def loss(bs):
        return _residual.loss_and_grads(*bs, F, X, T, actions, alpha)[0]
    grads = _residual.loss_and_grads(*blocks, F, X, T, actions, alpha)[1:]
    eps = 1e-6
    for k, (block, grad) in enumerate(zip(blocks, grads)):
        for idx in [tuple(rng.integers(0, s) for s in block.shape) for _ in range(6)]:
            up = [b.copy() for b in blocks]
            down = [b.copy() for b in blocks]
            up[k][idx] += eps
            down[k][idx] -= eps
            numeric = (loss(up) - loss(down)) / (2 * eps)
            assert numeric == pytest.approx(grad[idx], rel=1e-5, abs=1e-6), (k, idx)


def test_loss_is_half_the_squared_error_of_predict():
    rng = np.random.default_rng(2)
    X, Y = rng.random((7, 6)), rng.random((7, 6))
    actions = rng.integers(0, 3, 7)
    S, W, P, Q = rng.random((2, 6)), rng.random((3, 2)), rng.random((2, 2, 2)), rng.random((2, 2))
    F = np.eye(3)
    loss = _residual.loss_and_grads(S, W, P, Q, F, X, Y - X, actions)[0]
    pred = _residual.predict(S, _residual.action_matrices(W, P, Q, F), X, actions)
    assert loss == pytest.approx(0.5 * np.sum((pred - Y) ** 2), rel=1e-12)


def test_motion_movement_needs_action_motion():
    I0, I1, actions, _ = shift_triplets(40)
    with pytest.raises(ValueError, match='action_motion'):
        ResidualSNet(max_iter=2).fit(I0, I1, actions)


@pytest.mark.parametrize('movement', ['motion', 'free'])
def test_save_load_round_trip(tmp_path, movement):
    model, (I0, _, actions) = fitted(max_iter=3, movement=movement)
    path = tmp_path / 'r.npz'
    model.save(path, extra_arrays={'blob': np.arange(3, dtype=np.uint8)}, extra={'k': 1})
    back, arrays, user = ResidualSNet.load(path, with_extras=True)
    np.testing.assert_array_equal(back.predict(I0, actions), model.predict(I0, actions))
    assert back.get_params() == model.get_params() and user == {'k': 1}
    np.testing.assert_array_equal(arrays['blob'], np.arange(3))
    assert isinstance(load_model(path), ResidualSNet)
    assert back.best_iter_ == model.best_iter_ and back.history_ == model.history_


def test_corrupt_file_is_a_model_file_error(tmp_path):
    model, _ = fitted(max_iter=2)
    path = tmp_path / 'r.npz'
    model.save(path)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays['Q'] = -np.ones_like(arrays['Q'])
    np.savez(tmp_path / 'bad.npz', **arrays)
    with pytest.raises(ModelFileError, match='Q'):
        ResidualSNet.load(tmp_path / 'bad.npz')


def test_fit_keeps_the_identity_start_when_nothing_is_predictable():
    rng = np.random.default_rng(3)
    I0, I1 = rng.random((120, 16)), rng.random((120, 16))      # i1 unrelated to i0
    I1 = 0.98 * I0 + 0.02 * I1                                 # nearly "nothing moves"
    actions = rng.integers(0, 3, 120)
    model = ResidualSNet(n_sensors=4, n_motors=2, movement='free', max_iter=5)
    model.fit(I0[:80], I1[:80], actions[:80], validation=(I0[80:], I1[80:], actions[80:]))
    val_identity = np.sqrt(np.mean((I0[80:] - I1[80:]) ** 2))
    assert model.rmse(I0[80:], I1[80:], actions[80:]) <= val_identity + 1e-12
    assert model.history_[0]['iter'] == 0
