# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""SNet keeps the fields it started from (S_init_, M_init_: Figs. 6 and 7's initialisation)."""

import warnings

import numpy as np
import pytest

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.sim import ACT_XY, make_environment, make_splits


@pytest.fixture(scope='module')
def two_sets():
    env = make_environment('texture', size=256, random_state=0)
    a = make_splits(env, ACT_XY, n_per_action=4, retina_shape=(9, 9), random_state=0)[0]
    b = make_splits(env, ACT_XY, n_per_action=4, retina_shape=(9, 9), random_state=1)[0]
    return a, b


def _fit(train, **kw):
    model = SNet(n_sensors=4, n_motors=4, max_iter=3, init='partition', random_state=5, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        return model.fit(*train.as_fit_args())


def test_partition_start_is_kept_under_the_norm_constraint(two_sets):
    model = _fit(two_sets[0])
    S0, M0 = model.S_init_, model.M_init_
    assert S0.shape == model.S_.shape and M0.shape == model.M_.shape
    assert np.linalg.norm(S0) == pytest.approx(np.sqrt(4))
    assert np.linalg.norm(M0) == pytest.approx(np.sqrt(81))
    # A random partition plus 1% noise: one field per pixel and per action stands out.
    for F in (S0, M0.T):
        top2 = np.sort(F, axis=0)[-2:]
        assert np.all(top2[1] > 50 * top2[0])
    assert not np.allclose(S0, model.S_)


def test_partition_start_depends_on_the_seed_not_the_data(two_sets):
    a, b = (_fit(t) for t in two_sets)
    np.testing.assert_array_equal(a.S_init_, b.S_init_)
    np.testing.assert_array_equal(a.M_init_, b.M_init_)
    assert not np.allclose(a.S_, b.S_)


def test_warm_start_starts_from_the_previous_fields(two_sets):
    model = _fit(two_sets[0], warm_start=True)
    S1, M1 = model.S_.copy(), model.M_.copy()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        model.fit(*two_sets[1].as_fit_args())
    np.testing.assert_array_equal(model.S_init_, S1)
    np.testing.assert_array_equal(model.M_init_, M1)
