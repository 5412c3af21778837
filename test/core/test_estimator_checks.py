# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Estimator checks in the spirit of scikit-learn's ``check_estimator``, on the four learners.

SNet, OnlineSNet, LinearNNet and TanhNNet (small sizes, so the whole file stays fast) are
checked for: inputs not mutated by fit or predict; a refit with the same seed giving the same
model; float32 and float64 inputs giving the same model; a permutation of the triplets giving
the same fit (OnlineSNet: only within one ``partial_fit`` call with ``forgetting=1``, as its
docstring says; across calls the order is the data); an unfitted clone made from
``get_params`` fitting to the same model.
"""

import json
import warnings

import numpy as np
import pytest

from snet_ros.core.baselines import LinearNNet, TanhNNet
from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.core.online import OnlineSNet
from snet_ros.sim import ACT_XY, make_environment, make_triplets

SHAPE = (5, 5)
BATCH = 27          # OnlineSNet learns in mini-batches of consecutive triplets


@pytest.fixture(scope='module')
def data():
    """162 triplets of a 5x5 retina whose values are exact in float32 (and so in float64)."""
    env = make_environment('texture', size=64, random_state=0)
    trip = make_triplets(env, ACT_XY, n_per_action=2, retina_shape=SHAPE, random_state=0)
    order = np.random.default_rng(0).permutation(len(trip.actions))   # actions interleaved
    I0 = trip.I0[order].astype(np.float32).astype(np.float64)
    I1 = trip.I1[order].astype(np.float32).astype(np.float64)
    return I0, I1, trip.actions[order].astype(np.int64)


class Learner:
    """How the checks make, fit and read one estimator class."""

    def __init__(self, name, make, arrays, fit=None):
        self.name, self.make, self.arrays = name, make, arrays
        self._fit = fit

    def fit(self, est, I0, I1, actions):
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            if self._fit is not None:
                return self._fit(est, I0, I1, actions)
            return est.fit(I0, I1, actions)

    def __repr__(self):
        return self.name


def _online_fit(est, I0, I1, actions):
    for start in range(0, len(actions), BATCH):
        part = slice(start, start + BATCH)
        est.partial_fit(I0[part], I1[part], actions[part])
    return est


def _snet_arrays(est):
    return {'S': est.S_, 'M': est.M_, 'P': est.P_}


def _net_arrays(est):
    return {'W1': est.W1_, 'W2': est.W2_}


LEARNERS = [
    Learner('SNet', lambda: SNet(3, 3, max_iter=12, random_state=1), _snet_arrays),
    Learner('OnlineSNet', lambda: OnlineSNet(3, 3, warmup=27, s_every=27, s_steps=3,
                                             buffer_size=200, random_state=1),
            _snet_arrays, _online_fit),
    Learner('LinearNNet', lambda: LinearNNet(n_hidden=3), _net_arrays),
    Learner('TanhNNet', lambda: TanhNNet(n_hidden=3, max_iter=40, check_every=10,
                                         random_state=1), _net_arrays),
]


def _assert_same_model(a, b, learner, rtol=0.0, atol=0.0):
    arrays_a, arrays_b = learner.arrays(a), learner.arrays(b)
    for key in arrays_a:
        np.testing.assert_allclose(arrays_b[key], arrays_a[key], rtol=rtol, atol=atol,
                                   err_msg=f'{learner.name}.{key}')


@pytest.mark.parametrize('learner', LEARNERS, ids=repr)
def test_fit_and_predict_do_not_mutate_their_inputs(learner, data):
    I0, I1, actions = (x.copy() for x in data)
    est = learner.fit(learner.make(), I0, I1, actions)
    est.predict(I0, actions)
    est.rmse(I0, I1, actions)
    for before, after in zip(data, (I0, I1, actions)):
        np.testing.assert_array_equal(after, before)
        assert after.dtype == before.dtype
    for arr in (I0, I1, actions):
        assert arr.flags.writeable


@pytest.mark.parametrize('learner', LEARNERS, ids=repr)
def test_refit_with_the_same_seed_gives_the_same_model(learner, data):
    first = learner.fit(learner.make(), *data)
    again = learner.fit(learner.make(), *data)
    _assert_same_model(first, again, learner)
    # Refitting the same instance starts afresh (OnlineSNet: a fresh instance, since
    # partial_fit continues by design).
    if learner.name != 'OnlineSNet':
        snapshot = {k: v.copy() for k, v in learner.arrays(first).items()}
        learner.fit(first, *data)
        for key, value in learner.arrays(first).items():
            np.testing.assert_array_equal(value, snapshot[key], err_msg=key)
    np.testing.assert_array_equal(first.predict(data[0], data[2]),
                                  again.predict(data[0], data[2]))


@pytest.mark.parametrize('learner', LEARNERS, ids=repr)
def test_float32_and_float64_inputs_give_the_same_model(learner, data):
    I0, I1, actions = data
    f64 = learner.fit(learner.make(), I0, I1, actions)
    f32 = learner.fit(learner.make(), I0.astype(np.float32), I1.astype(np.float32),
                      actions.astype(np.int32))
    # The values are the same numbers, so any difference would come from computing in the
    # input's precision.
    _assert_same_model(f64, f32, learner)
    for est in (f64, f32):
        for dtype in (np.float32, np.float64):
            pred = est.predict(I0.astype(dtype), actions)
            assert pred.dtype == np.float64 and pred.shape == I1.shape
            assert np.all(np.isfinite(pred))


@pytest.mark.parametrize('learner', [lr for lr in LEARNERS if lr.name != 'OnlineSNet'],
                         ids=repr)
def test_a_permutation_of_the_triplets_gives_the_same_fit(learner, data):
    I0, I1, actions = data
    perm = np.random.default_rng(7).permutation(len(actions))
    base = learner.fit(learner.make(), I0, I1, actions)
    shuffled = learner.fit(learner.make(), I0[perm], I1[perm], actions[perm])
    if learner.name == 'SNet':
        # SNet sorts the triplets canonically before fitting: the same model, bit for bit
        # (without it L-BFGS-B amplified the float32 rounding of the reordered sums to ~1e-3).
        _assert_same_model(base, shuffled, learner)
    else:
        # The nets' sums in another order: equal up to rounding.
        _assert_same_model(base, shuffled, learner, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(shuffled.predict(I0, actions), base.predict(I0, actions),
                               rtol=1e-6, atol=1e-9)


def test_snet_validation_order_does_not_change_the_fit(data):
    I0, I1, actions = data
    train, val = slice(0, 120), slice(120, None)
    perm = np.random.default_rng(3).permutation(len(actions) - 120)
    fits = []
    for order in (np.arange(len(perm)), perm):
        model = SNet(3, 3, max_iter=12, patience=3, random_state=1)
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            model.fit(I0[train], I1[train], actions[train],
                      validation=(I0[val][order], I1[val][order], actions[val][order]))
        fits.append(model)
    def rmses(model):
        return [(h['train_rmse'], h['val_rmse']) for h in model.history_]

    assert rmses(fits[0]) == rmses(fits[1]) and fits[0].best_iter_ == fits[1].best_iter_
    np.testing.assert_array_equal(fits[0].S_, fits[1].S_)


def test_online_snet_is_order_free_only_within_one_unforgetting_call(data):
    # What holds: with forgetting=1 all buffered triplets weigh the same, so one partial_fit of
    # a permuted batch learns the same model. Across calls the order is the data (forgetting,
    # the warm-up and the S-step schedule follow the stream), so a permutation there changes
    # the model; OnlineSNet's docstring says so.
    I0, I1, actions = data
    perm = np.random.default_rng(7).permutation(len(actions))

    def make(**kw):
        return OnlineSNet(3, 3, warmup=27, s_every=27, s_steps=3, buffer_size=200,
                          random_state=1, **kw)

    one = make(forgetting=1.0).partial_fit(I0, I1, actions)
    one_perm = make(forgetting=1.0).partial_fit(I0[perm], I1[perm], actions[perm])
    for key in ('S_', 'M_', 'P_', 'code_xx_', 'code_xy_', 'action_weight_'):
        np.testing.assert_allclose(getattr(one_perm, key), getattr(one, key), rtol=1e-6,
                                   atol=1e-9, err_msg=key)
    stream = _online_fit(make(), I0, I1, actions)
    stream_perm = _online_fit(make(), I0[perm], I1[perm], actions[perm])
    assert not np.allclose(stream.P_, stream_perm.P_, rtol=1e-3)


@pytest.mark.parametrize('learner', LEARNERS, ids=repr)
def test_a_clone_from_get_params_fits_to_the_same_model(learner, data):
    est = learner.make()
    params = est.get_params()
    assert json.loads(json.dumps(params)) == params            # storable as it is
    clone = type(est)(**params)
    assert clone.get_params() == params
    fitted = learner.fit(est, *data)
    assert fitted.get_params() == params                       # fit leaves the parameters
    _assert_same_model(fitted, learner.fit(clone, *data), learner)
    # A clone of a fitted estimator is unfitted: get_params carries no fitted state.
    fresh = type(fitted)(**fitted.get_params())
    assert not any(hasattr(fresh, name) for name in ('S_', 'W1_'))
