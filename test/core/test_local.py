# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""LocalResidual: move-weighted local filters of i0, ridge with the penalty chosen on val."""

import numpy as np
import pytest

from snet_ros.core.errors import ModelFileError
from snet_ros.core.local import LocalResidual
from snet_ros.core.selection import load_model


def shift_data(n=200, shape=(9, 11), seed=0):
    """Random images moved by -1, 0 or +1 columns (action id = shift + 1), edges repeated."""
    rng = np.random.default_rng(seed)
    img = rng.random((n,) + shape)
    actions = rng.integers(0, 3, n)
    moved = []
    for im, a in zip(img, actions):
        s = a - 1
        pad = np.pad(im, ((0, 0), (1, 1)), mode='edge')
        moved.append(pad[:, 1 - s:1 - s + shape[1]])
    motion = np.zeros((3, 4))
    motion[:, 0] = [-1.0, 0.0, 1.0]
    return img.reshape(n, -1), np.stack(moved).reshape(n, -1), actions, motion


def fit(**kw):
    I0, I1, actions, motion = shift_data()
    model = LocalResidual(retina_shape=(9, 11), **kw)
    model.fit(I0[:150], I1[:150], actions[:150], validation=(I0[150:], I1[150:], actions[150:]),
              action_motion=motion)
    return model, (I0[150:], I1[150:], actions[150:])


def test_learns_a_shift_far_below_identity():
    model, (I0, I1, actions) = fit()
    pred = model.predict(I0, actions)
    assert pred.shape == I0.shape
    identity = np.sqrt(np.mean((I0 - I1) ** 2))
    assert model.rmse(I0, I1, actions) < 0.05 * identity


def test_zero_kernels_are_the_identity_exactly():
    model, (I0, _, actions) = fit()
    model.kernels_ = np.zeros_like(model.kernels_)
    np.testing.assert_array_equal(model.predict(I0, actions), I0)


def test_penalty_is_the_one_with_the_lowest_validation_rmse():
    model, _ = fit(alphas=(1e-6, 1e-2, 10.0))
    vals = [h['val_rmse'] for h in model.history_]
    assert model.alpha_ == (1e-6, 1e-2, 10.0)[int(np.argmin(vals))]
    assert model.best_iter_ == int(np.argmin(vals)) + 1


def test_operators_are_the_linear_map_of_predict():
    model, (I0, _, actions) = fit()
    ops = model.operators(actions[:4])
    np.testing.assert_allclose(np.einsum('npq,nq->np', ops, I0[:4]),
                               model.predict(I0[:4], actions[:4]), atol=1e-10)


def test_save_load_round_trip(tmp_path):
    model, (I0, _, actions) = fit()
    path = tmp_path / 'l.npz'
    model.save(path, extra_arrays={'q': np.arange(4, dtype=np.uint8)}, extra={'a': 2})
    back, arrays, user = load_model(path, with_extras=True)
    assert isinstance(back, LocalResidual) and user == {'a': 2}
    np.testing.assert_array_equal(back.predict(I0, actions), model.predict(I0, actions))
    assert back.get_params() == model.get_params() and back.retina_shape_ == (9, 11)
    np.testing.assert_array_equal(arrays['q'], np.arange(4))


def test_truncated_kernels_are_a_model_file_error(tmp_path):
    model, _ = fit()
    path = tmp_path / 'l.npz'
    model.save(path)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays['kernels'] = arrays['kernels'][:, :, :3]
    np.savez(tmp_path / 'bad.npz', **arrays)
    with pytest.raises(ModelFileError, match='kernels'):
        LocalResidual.load(tmp_path / 'bad.npz')


def test_bad_retina_shape_names_it():
    I0, I1, actions, motion = shift_data(20)
    with pytest.raises(ValueError, match='retina_shape'):
        LocalResidual(retina_shape=(10, 10)).fit(I0, I1, actions, action_motion=motion)
