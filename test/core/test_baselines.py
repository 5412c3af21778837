# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Tests of the baseline predictors: linear and tanh networks of eq. (1), references."""

import warnings

import numpy as np
import pytest
import scipy.optimize

from snet_ros.core.baselines import (
    IdentityPredictor,
    LinearNNet,
    PatchMeanPredictor,
    TanhNNet,
    _forward,
    _tanh_loss_grad,
)
from snet_ros.core.errors import ConvergenceWarning, ModelFileError, NotFittedError


def _shift_data(n_per=6, side=5, n_shifts=3, seed=0):
    """Small smooth patches and their shifted versions; actions are (dx, dy) shifts."""
    rng = np.random.default_rng(seed)
    env_rng = np.random.default_rng(99)
    env = env_rng.random((40, 40))
    env = (env + np.roll(env, 1, 0) + np.roll(env, 1, 1) + np.roll(env, (1, 1), (0, 1))) / 4
    half = n_shifts // 2
    shifts = [(dx, dy) for dy in range(-half, half + 1) for dx in range(-half, half + 1)]
    actions = np.repeat(np.arange(len(shifts)), n_per)
    n = actions.size
    x = rng.integers(half, 40 - side - half, n)
    y = rng.integers(half, 40 - side - half, n)
    dx = np.array([s[0] for s in shifts])[actions]
    dy = np.array([s[1] for s in shifts])[actions]
    r = np.arange(side)
    I0 = env[y[:, None, None] + r[None, :, None], x[:, None, None] + r[None, None, :]]
    I1 = env[(y + dy)[:, None, None] + r[None, :, None],
             (x + dx)[:, None, None] + r[None, None, :]]
    return I0.reshape(n, -1), I1.reshape(n, -1), actions


def _sse(est, I0, I1, actions):
    return float(np.sum((est.predict(I0, actions) - I1) ** 2))


def _linear_net_loss_grad(theta, X1, Y, k):
    n_in = X1.shape[1]
    W1 = theta[:n_in * k].reshape(n_in, k)
    W2 = theta[n_in * k:].reshape(k + 1, Y.shape[1])
    H1 = np.hstack([X1 @ W1, np.ones((X1.shape[0], 1))])
    R = H1 @ W2 - Y
    dH = R @ W2[:-1].T
    return 0.5 * np.sum(R * R), np.concatenate([(X1.T @ dH).ravel(), (H1.T @ R).ravel()])


# --- LinearNNet ------------------------------------------------------------------------------

def test_linear_nnet_has_the_papers_parameter_count():
    rng = np.random.default_rng(0)
    I0, I1 = rng.random((200, 225)), rng.random((200, 225))
    actions = np.arange(200) % 81
    est = LinearNNet(n_hidden=9).fit(I0, I1, actions)
    assert est.W1_.shape == (225 + 81 + 1, 9)
    assert est.W2_.shape == (10, 225)
    counts = est.parameter_counts()
    assert counts['all'] == 5013
    assert counts['nonzero'] <= 5013
    assert est.parameter_counts(threshold=0.0)['ge_1e-3'] == 5013
    w = np.abs(np.concatenate([est.W1_.ravel(), est.W2_.ravel()]))
    assert counts['ge_1e-3'] == np.count_nonzero(w >= 1e-3)
    assert est.n_iter_ == 0


def test_linear_nnet_predict_is_eq1_with_identity():
    I0, I1, actions = _shift_data()
    est = LinearNNet(n_hidden=3).fit(I0, I1, actions)
    Q = np.eye(est.n_actions_)[actions]
    Z = np.hstack([I0, Q, np.ones((len(I0), 1))])
    H1 = np.hstack([Z @ est.W1_, np.ones((len(I0), 1))])
    np.testing.assert_allclose(est.predict(I0, actions), H1 @ est.W2_, atol=1e-12)


def test_linear_nnet_with_enough_hidden_units_equals_full_ols():
    I0, I1, actions = _shift_data()
    n_pixels = I0.shape[1]
    est = LinearNNet(n_hidden=n_pixels).fit(I0, I1, actions)
    Z = np.hstack([I0, np.eye(9)[actions], np.ones((len(I0), 1))])
    coef = np.linalg.lstsq(Z, I1, rcond=None)[0]
    np.testing.assert_allclose(est.predict(I0, actions), Z @ coef, atol=1e-9)


def test_linear_nnet_matches_alternating_least_squares_optimum():
    I0, I1, actions = _shift_data()
    k = 2
    est = LinearNNet(n_hidden=k).fit(I0, I1, actions)
    # reference: alternate exact solves for the output and the input layer of the linear net
    X1 = np.hstack([I0, np.eye(9)[actions], np.ones((len(I0), 1))])
    rng = np.random.default_rng(1)
    W1 = rng.normal(size=(X1.shape[1], k))
    X1_pinv = np.linalg.pinv(X1)
    for _ in range(3000):
        H1 = np.hstack([X1 @ W1, np.ones((len(I0), 1))])
        W2 = np.linalg.lstsq(H1, I1, rcond=None)[0]
        C, b = W2[:-1], W2[-1]
        W1 = X1_pinv @ (I1 - b) @ np.linalg.pinv(C)
    H1 = np.hstack([X1 @ W1, np.ones((len(I0), 1))])
    W2 = np.linalg.lstsq(H1, I1, rcond=None)[0]
    als_sse = float(np.sum((H1 @ W2 - I1) ** 2))
    assert _sse(est, I0, I1, actions) == pytest.approx(als_sse, rel=1e-6)


def test_linear_nnet_is_no_worse_than_a_gradient_trained_linear_net():
    I0, I1, actions = _shift_data()
    k = 3
    est = LinearNNet(n_hidden=k).fit(I0, I1, actions)
    X1 = np.hstack([I0, np.eye(9)[actions], np.ones((len(I0), 1))])
    rng = np.random.default_rng(2)
    theta0 = rng.normal(scale=0.1, size=X1.shape[1] * k + (k + 1) * I1.shape[1])
    res = scipy.optimize.minimize(_linear_net_loss_grad, theta0, args=(X1, I1, k), jac=True,
                                  method='L-BFGS-B', options={'maxiter': 3000})
    assert 0.5 * _sse(est, I0, I1, actions) <= res.fun * (1 + 1e-9)


def test_linear_nnet_records_validation_rmse():
    I0, I1, actions = _shift_data()
    val = _shift_data(seed=5)
    est = LinearNNet(n_hidden=2).fit(I0, I1, actions, validation=val)
    assert est.history_[0]['val_rmse'] == pytest.approx(est.rmse(*val))
    assert est.history_[0]['train_rmse'] == pytest.approx(est.rmse(I0, I1, actions))


# --- TanhNNet --------------------------------------------------------------------------------

def test_tanh_gradient_matches_central_differences():
    rng = np.random.default_rng(0)
    n, n_pixels, n_actions, k = 12, 4, 3, 2
    I0 = rng.random((n, n_pixels))
    Y = rng.random((n, n_pixels))
    actions = rng.integers(0, n_actions, n)
    theta = rng.normal(scale=0.7, size=(n_pixels + n_actions + 1) * k + (k + 1) * n_pixels)
    _, grad = _tanh_loss_grad(theta, I0, actions, n_actions, Y, k)
    h = 1e-6
    numeric = np.empty_like(theta)
    for i in range(theta.size):
        e = np.zeros_like(theta)
        e[i] = h
        numeric[i] = (_tanh_loss_grad(theta + e, I0, actions, n_actions, Y, k)[0]
                      - _tanh_loss_grad(theta - e, I0, actions, n_actions, Y, k)[0]) / (2 * h)
    np.testing.assert_allclose(grad, numeric, rtol=1e-5, atol=1e-8)


def test_tanh_loss_is_the_half_sum_of_squares_of_eq1():
    rng = np.random.default_rng(3)
    I0, Y = rng.random((10, 4)), rng.random((10, 4))
    actions = rng.integers(0, 3, 10)
    W1, W2 = rng.normal(size=(8, 2)), rng.normal(size=(3, 4))
    theta = np.concatenate([W1.ravel(), W2.ravel()])
    loss, _ = _tanh_loss_grad(theta, I0, actions, 3, Y, 2)
    pred = _forward(W1, W2, I0, actions, 'tanh')[1]
    assert loss == pytest.approx(0.5 * np.sum((pred - Y) ** 2))


@pytest.mark.parametrize('init', ['linear', 'random'])
def test_tanh_nnet_training_reduces_the_loss(init):
    I0, I1, actions = _shift_data()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        est = TanhNNet(n_hidden=3, max_iter=200, init=init).fit(I0, I1, actions)
    assert est.history_[-1]['loss'] < est.history_[0]['loss']
    assert est.n_iter_ >= 1
    assert est.stop_reason_ in ('converged', 'max_iter')


def test_tanh_nnet_linear_init_starts_near_the_linear_optimum():
    I0, I1, actions = _shift_data()
    lin = LinearNNet(n_hidden=3).fit(I0, I1, actions)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        est = TanhNNet(n_hidden=3, max_iter=300, init='linear').fit(I0, I1, actions)
    start = est.history_[0]['train_rmse']
    assert start <= lin.history_[0]['train_rmse'] * 1.05
    assert est.rmse(I0, I1, actions) <= lin.rmse(I0, I1, actions) * (1 + 1e-9)


def test_tanh_nnet_same_seed_gives_same_result():
    I0, I1, actions = _shift_data()
    kwargs = {'n_hidden': 2, 'max_iter': 40, 'init': 'random', 'random_state': 7}
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        a = TanhNNet(**kwargs).fit(I0, I1, actions)
        b = TanhNNet(**kwargs).fit(I0, I1, actions)
        c = TanhNNet(**{**kwargs, 'random_state': 8}).fit(I0, I1, actions)
    np.testing.assert_array_equal(a.W1_, b.W1_)
    np.testing.assert_array_equal(a.W2_, b.W2_)
    assert not np.array_equal(a.W1_, c.W1_)


def test_tanh_nnet_fits_data_from_a_tanh_net_of_its_size():
    rng = np.random.default_rng(4)
    n, n_pixels, n_actions, k = 300, 6, 4, 3
    I0 = rng.random((n, n_pixels))
    actions = rng.integers(0, n_actions, n)
    W1 = rng.normal(scale=1.0, size=(n_pixels + n_actions + 1, k))
    W2 = rng.normal(scale=0.5, size=(k + 1, n_pixels))
    I1 = _forward(W1, W2, I0, actions, 'tanh')[1]
    lin = LinearNNet(n_hidden=k).fit(I0, I1, actions)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        est = TanhNNet(n_hidden=k, max_iter=1500, tol=1e-12, init='random',
                       random_state=0).fit(I0, I1, actions)
    assert est.rmse(I0, I1, actions) < 1e-3
    assert est.rmse(I0, I1, actions) < 0.05 * lin.rmse(I0, I1, actions)


def test_tanh_nnet_early_stops_on_validation_and_keeps_the_best():
    I0, I1, actions = _shift_data(n_per=3)
    val = _shift_data(n_per=3, seed=11)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        est = TanhNNet(n_hidden=6, max_iter=600, patience=2, check_every=10, init='random',
                       tol=0).fit(I0, I1, actions, validation=val)
    best = min(h['val_rmse'] for h in est.history_)
    assert est.rmse(*val) == pytest.approx(best)
    if est.stop_reason_ == 'early_stopped':
        assert est.history_[-1]['val_rmse'] >= best


def test_tanh_nnet_warns_when_max_iter_ends_it():
    I0, I1, actions = _shift_data()
    with pytest.warns(ConvergenceWarning, match='max_iter=3'):
        est = TanhNNet(n_hidden=2, max_iter=3, tol=0, init='random').fit(I0, I1, actions)
    assert est.n_iter_ == 3
    assert est.stop_reason_ == 'max_iter'


# --- references ------------------------------------------------------------------------------

def test_identity_predictor_returns_i0():
    I0, I1, actions = _shift_data()
    est = IdentityPredictor().fit(I0, I1, actions)
    np.testing.assert_array_equal(est.predict(I0, actions), I0)
    assert est.parameter_counts() == {'all': 0, 'nonzero': 0, 'ge_1e-3': 0}


def test_patch_mean_predictor_broadcasts_the_mean():
    I0, I1, actions = _shift_data()
    pred = PatchMeanPredictor().fit(I0, I1, actions).predict(I0, actions)
    np.testing.assert_allclose(pred, np.repeat(I0.mean(axis=1)[:, None], I0.shape[1], 1))


def test_linear_nnet_beats_the_references_on_shifts():
    I0, I1, actions = _shift_data(n_per=20)
    test = _shift_data(n_per=20, seed=3)
    lin = LinearNNet(n_hidden=9).fit(I0, I1, actions).rmse(*test)
    ident = IdentityPredictor().fit(I0, I1, actions).rmse(*test)
    mean = PatchMeanPredictor().fit(I0, I1, actions).rmse(*test)
    assert lin < min(ident, mean)


# --- bad input and lifecycle -----------------------------------------------------------------

ALL = [LinearNNet(n_hidden=2), TanhNNet(n_hidden=2, max_iter=2), IdentityPredictor(),
       PatchMeanPredictor()]


@pytest.mark.parametrize('est', ALL, ids=lambda e: type(e).__name__)
def test_predict_before_fit_raises_not_fitted(est):
    I0, _, actions = _shift_data()
    with pytest.raises(NotFittedError, match='not fitted'):
        type(est)().predict(I0, actions)


@pytest.mark.parametrize('est', ALL, ids=lambda e: type(e).__name__)
def test_fit_raises_on_bad_input_naming_the_argument(est):
    I0, I1, actions = _shift_data()
    name = type(est).__name__
    with pytest.raises(ValueError, match=rf'{name}.fit \(I1\)'):
        est.fit(I0, I1[:, :-1], actions)
    bad = I0.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match=rf'{name}.fit \(I0\).*NaN'):
        est.fit(bad, I1, actions)
    with pytest.raises(ValueError, match=rf'{name}.fit \(actions\)'):
        est.fit(I0, I1, actions[:-1])
    with pytest.raises(ValueError, match=rf'{name}.fit \(I0\).*no samples'):
        est.fit(I0[:0], I1[:0], actions[:0])
    est.n_actions = 4
    with pytest.raises(ValueError, match=rf'{name}.fit \(actions\).*out of range'):
        est.fit(I0, I1, actions)
    est.n_actions = None


@pytest.mark.parametrize('est', ALL, ids=lambda e: type(e).__name__)
def test_predict_raises_on_bad_input_naming_the_argument(est):
    I0, I1, actions = _shift_data()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        est.fit(I0, I1, actions)
    name = type(est).__name__
    with pytest.raises(ValueError, match=rf'{name}.predict \(I0\).*expected shape'):
        est.predict(I0[:, :-1], actions)
    bad = I0.copy()
    bad[1, 2] = np.inf
    with pytest.raises(ValueError, match=rf'{name}.predict \(I0\).*NaN'):
        est.predict(bad, actions)
    with pytest.raises(ValueError, match=rf'{name}.predict \(actions\).*out of range'):
        est.predict(I0, np.full(len(I0), 9))
    with pytest.raises(ValueError, match=rf'{name}.predict \(I0\).*no samples'):
        est.predict(I0[:0], actions[:0])


def test_fit_raises_on_bad_validation_naming_the_argument():
    I0, I1, actions = _shift_data()
    with pytest.raises(ValueError, match=r'TanhNNet.fit \(I0_val\)'):
        TanhNNet(n_hidden=2).fit(I0, I1, actions, validation=(I0[:, :-1], I1, actions))
    with pytest.raises(ValueError, match=r'LinearNNet.fit \(actions_val\).*out of range'):
        LinearNNet(n_hidden=2).fit(I0, I1, actions,
                                   validation=(I0, I1, np.full(len(I0), 12)))


def test_tanh_nnet_rejects_bad_settings():
    I0, I1, actions = _shift_data()
    with pytest.raises(ValueError, match="init must be 'linear' or 'random'"):
        TanhNNet(init='zeros').fit(I0, I1, actions)
    with pytest.raises(ValueError, match='n_hidden must be a positive int'):
        TanhNNet(n_hidden=0).fit(I0, I1, actions)


@pytest.mark.parametrize('cls', [LinearNNet, TanhNNet])
def test_save_load_round_trip_predicts_the_same(cls, tmp_path):
    I0, I1, actions = _shift_data()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        est = cls(n_hidden=2).fit(I0, I1, actions)
    path = tmp_path / 'net.npz'
    est.save(path)
    back = cls.load(path)
    np.testing.assert_array_equal(back.predict(I0, actions), est.predict(I0, actions))
    assert back.n_hidden == 2
    assert back.history_ == est.history_
    assert back.n_iter_ == est.n_iter_


def test_load_raises_on_the_other_kind(tmp_path):
    I0, I1, actions = _shift_data()
    LinearNNet(n_hidden=2).fit(I0, I1, actions).save(tmp_path / 'lin.npz')
    with pytest.raises(ModelFileError, match='snet_ros.LinearNNet'):
        TanhNNet.load(tmp_path / 'lin.npz')


def test_linear_nnet_beats_the_references_on_simulated_xy_splits():
    # Our own modules: a broken import must fail here, not turn into a skip.
    from snet_ros.sim import environments, protocols
    env = environments.make_environment('texture', size=256, random_state=0)
    train, val, test = protocols.make_splits(env, 'xy', n_per_action=30, random_state=0)
    data = (train.I0, train.I1, train.actions)
    held_out = (test.I0, test.I1, test.actions)
    lin = LinearNNet().fit(*data, validation=(val.I0, val.I1, val.actions))
    assert lin.W1_.shape == (225 + 81 + 1, 9)
    assert lin.rmse(*held_out) < IdentityPredictor().fit(*data).rmse(*held_out)
    assert lin.rmse(*held_out) < PatchMeanPredictor().fit(*data).rmse(*held_out)


def test_linear_nnet_handles_collinear_pixels_like_lstsq():
    I0, I1, actions = _shift_data()
    I0 = np.hstack([I0[:, :-1], I0[:, :1]])  # last pixel duplicates the first
    est = LinearNNet(n_hidden=I0.shape[1]).fit(I0, I1, actions)
    Z = np.hstack([I0, np.eye(9)[actions], np.ones((len(I0), 1))])
    coef = np.linalg.lstsq(Z, I1, rcond=None)[0]
    np.testing.assert_allclose(est.predict(I0, actions), Z @ coef, atol=1e-9)


def test_linear_nnet_predicts_finite_images_for_actions_absent_from_training():
    I0, I1, actions = _shift_data()
    est = LinearNNet(n_hidden=3, n_actions=12).fit(I0, I1, actions)
    assert est.W1_.shape == (I0.shape[1] + 12 + 1, 3)
    assert np.all(np.isfinite(est.predict(I0, np.full(len(I0), 11))))
