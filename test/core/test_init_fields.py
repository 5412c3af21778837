# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The correlation start of the receptive fields, and how SNet picks its start."""

import numpy as np
import pytest

from snet_ros.core import _solver
from snet_ros.core._init_fields import correlation_partition
from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.experiments._common import fit_snet
from snet_ros.sim import get_environment, make_splits


def _quadrant_images(n=300, side=8, seed=0):
    """Images whose four quadrants each carry their own random intensity, plus pixel noise."""
    rng = np.random.default_rng(seed)
    half = side // 2
    quadrant = np.zeros((side, side), dtype=int)
    quadrant[:half, half:], quadrant[half:, :half], quadrant[half:, half:] = 1, 2, 3
    levels = rng.random((n, 4))
    images = levels[:, quadrant.ravel()] + 0.05 * rng.standard_normal((n, side * side))
    return images, quadrant.ravel()


def test_pixels_that_co_vary_share_a_group():
    images, truth = _quadrant_images()
    labels = correlation_partition(images, 4, np.random.default_rng(0))
    # the same partition as the quadrants, whatever the group numbers
    assert len({(t, lab) for t, lab in zip(truth, labels)}) == 4
    assert np.array_equal(np.bincount(labels, minlength=4), [16, 16, 16, 16])


def test_the_partition_is_reproducible_and_every_group_has_a_pixel():
    images, _ = _quadrant_images(n=50, side=4)
    a = correlation_partition(images, 16, np.random.default_rng(3))
    b = correlation_partition(images, 16, np.random.default_rng(3))
    assert np.array_equal(a, b)
    # 16 groups for 16 pixels in 4 tight clusters: k-means alone leaves groups empty
    assert np.array_equal(np.sort(a), np.arange(16))


def test_bad_group_counts_and_missing_images_are_refused():
    images, _ = _quadrant_images(n=20, side=4)
    with pytest.raises(ValueError, match='n_clusters must be in'):
        correlation_partition(images, 17, np.random.default_rng(0))
    with pytest.raises(ValueError, match='needs the training images'):
        _solver.init_state(16, 3, 2, 2, np.random.default_rng(0), init='correlation')


def test_correlation_start_puts_each_pixel_in_its_group():
    images, truth = _quadrant_images()
    st = _solver.init_state(64, 5, 4, 2, np.random.default_rng(0), noise=0.0,
                            init='correlation', images=images)
    owner = np.argmax(st.S, axis=0)
    assert np.all(np.count_nonzero(st.S, axis=0) == 1)
    assert len({(t, o) for t, o in zip(truth, owner)}) == 4


def test_snet_starts_from_correlation_without_an_alternating_start_by_default():
    assert SNet().init == 'correlation'
    assert SNet()._settings(81, 225).alternating_start == 0
    assert SNet(init='partition')._settings(81, 225).alternating_start == 10
    assert SNet(init='partition', alternating_start=3)._settings(81, 225).alternating_start == 3
    with pytest.raises(ValueError, match="n_sensors=10 fields its own pixels, but the images "
                                         "have 9; use init='partition'"):
        SNet(n_sensors=10).fit(np.ones((4, 9)), np.ones((4, 9)), np.zeros(4, int))
    with pytest.raises(ValueError, match='alternating_start'):
        SNet(alternating_start=-1).fit(np.ones((4, 9)), np.ones((4, 9)), np.zeros(4, int))


def test_the_paper_experiments_keep_the_paper_random_start():
    env = get_environment('texture', size=128, random_state=0)
    train, val, _ = make_splits(env, 'xy', 2, retina_shape=(9, 9), random_state=0)
    model, _ = fit_snet(train, val, n_sensors=4, n_motors=4, max_iter=2)
    assert model.init == 'partition'
    # the start the experiments always had: the same fields as the former default
    former = SNet(4, 4, n_actions=int(train.n_actions), retina_shape=(9, 9), max_iter=2,
                  init='partition', alternating_start=10, random_state=0)
    with pytest.warns(ConvergenceWarning):
        former.fit(train.I0, train.I1, train.actions, validation=(val.I0, val.I1, val.actions))
    np.testing.assert_array_equal(model.S_, former.S_)
