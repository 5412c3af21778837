# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Triplet sets: checks and file round trips."""

import numpy as np
import pytest

from snet_ros.core.errors import ModelFileError
from snet_ros.core.triplets import Triplets


def _triplets(n=6):
    rng = np.random.default_rng(0)
    return Triplets(rng.random((n, 4)), rng.random((n, 4)), np.arange(n) % 3, (2, 2), 3,
                    motion=rng.random((n, 2)), stamps_ns=np.arange(n) * 500_000_000)


def test_triplets_round_trip_through_a_file(tmp_path):
    t = _triplets()
    t.save(tmp_path / 't.npz')
    back = Triplets.load(tmp_path / 't.npz')
    np.testing.assert_allclose(back.I0, t.I0, rtol=1e-6)
    np.testing.assert_array_equal(back.actions, t.actions)
    np.testing.assert_array_equal(back.stamps_ns, t.stamps_ns)
    assert back.retina_shape == (2, 2) and back.n_actions == 3


def test_subset_keeps_every_field_aligned():
    t = _triplets()
    s = t.subset(t.actions == 1)
    assert len(s) == 2
    np.testing.assert_array_equal(s.stamps_ns, t.stamps_ns[t.actions == 1])


def test_triplets_refuse_a_retina_shape_that_does_not_match_the_images():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match=r'Triplets \(I0\): expected shape \(n, 9\)'):
        Triplets(rng.random((2, 4)), rng.random((2, 4)), [0, 1], (3, 3), 2)


def test_a_model_file_is_not_read_as_triplets(tmp_path):
    from snet_ros.core.persistence import save_npz_atomic
    save_npz_atomic(tmp_path / 'm.npz', {'S': np.ones(2)}, kind='snet_ros.SNet', version=1)
    with pytest.raises(ModelFileError, match="holds a 'snet_ros.SNet', expected"):
        Triplets.load(tmp_path / 'm.npz')
