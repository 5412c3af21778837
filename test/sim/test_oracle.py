# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Tests of the oracle warp predictor."""

import numpy as np
import pytest

from snet_ros.core.errors import NotFittedError
from snet_ros.sim.environments import make_environment
from snet_ros.sim.oracle import OracleWarpPredictor
from snet_ros.sim.protocols import ACT_XY, make_splits

ENV = make_environment('texture', size=128, random_state=0)


def _interior_mask(dx, dy):
    mask = np.zeros((15, 15), bool)
    mask[max(-dy, 0):15 + min(-dy, 0), max(-dx, 0):15 + min(-dx, 0)] = True
    return mask.ravel()


def test_oracle_is_exact_on_interior_pixels_of_xy_triplets():
    train, _, test = make_splits(ENV, 'xy', n_per_action=2, random_state=0)
    oracle = OracleWarpPredictor('xy').fit(*train.as_fit_args())
    pred = oracle.predict(test.I0, test.actions)
    for k in range(len(test)):
        dx, dy = ACT_XY.action_params[test.actions[k]].astype(int)
        inside = _interior_mask(dx, dy)
        np.testing.assert_array_equal(pred[k, inside], test.I1[k, inside])
        np.testing.assert_allclose(pred[k, ~inside], test.I0[k].mean())


@pytest.mark.parametrize('protocol', ['xy', 'rz'])
def test_oracle_beats_the_identity_prediction_on_test_data(protocol):
    train, val, test = make_splits(ENV, protocol, n_per_action=3, random_state=1)
    oracle = OracleWarpPredictor(protocol).fit(*train.as_fit_args(),
                                               validation=val.as_fit_args())
    identity_rmse = np.sqrt(np.mean((test.I1 - test.I0) ** 2))
    assert oracle.rmse(*test.as_fit_args()) < 0.7 * identity_rmse
    assert oracle.score(*test.as_fit_args()) > 0


def test_oracle_stores_sizes_and_counts_no_parameters():
    train, _, _ = make_splits(ENV, 'rz', n_per_action=1, random_state=0)
    oracle = OracleWarpPredictor('rz').fit(*train.as_fit_args())
    assert (oracle.n_pixels_, oracle.n_actions_) == (225, 81)
    assert oracle.parameter_counts() == {'all': 0, 'nonzero': 0, 'ge_1e-3': 0}


def test_oracle_raises_before_fit_and_on_wrong_shapes():
    oracle = OracleWarpPredictor('xy')
    with pytest.raises(NotFittedError, match='not fitted'):
        oracle.predict(np.zeros((1, 225)), [0])
    with pytest.raises(ValueError, match=r'OracleWarpPredictor.fit \(I0\)'):
        oracle.fit(np.zeros((2, 224)), np.zeros((2, 224)), [0, 1])
    with pytest.raises(ValueError, match='out of range'):
        oracle.fit(np.zeros((1, 225)), np.zeros((1, 225)), [81])
