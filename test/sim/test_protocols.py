# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Tests of the ActXY / ActRZ protocols and triplet sampling."""

import numpy as np
import pytest

from snet_ros.core.triplets import Triplets
from snet_ros.sim.environments import make_environment
from snet_ros.sim.protocols import ACT_RZ, ACT_XY, get_protocol, make_splits, make_triplets
from snet_ros.sim.retina import sample_retina

ENV = make_environment('texture', size=128, random_state=0)


def test_protocols_have_the_papers_81_actions_on_a_row_major_grid():
    assert ACT_XY.n_actions == ACT_RZ.n_actions == 81
    assert ACT_XY.grid_shape == ACT_RZ.grid_shape == (9, 9)
    grid = ACT_XY.action_params.reshape(9, 9, 2)
    np.testing.assert_array_equal(grid[0, :, 0], np.arange(-4, 5))
    np.testing.assert_array_equal(grid[:, 0, 1], np.arange(-4, 5))
    assert tuple(ACT_XY.action_params[9 * (2 + 4) + (-3 + 4)]) == (-3, 2)
    rz = ACT_RZ.action_params.reshape(9, 9, 2)
    np.testing.assert_array_equal(rz[0, :, 0], np.arange(-100, 101, 25))
    np.testing.assert_allclose(rz[:, 0, 1], np.linspace(0.8, 1.2, 9))


def test_get_protocol_accepts_short_and_paper_names():
    assert get_protocol('xy') is ACT_XY
    assert get_protocol('ActRZ') is ACT_RZ
    assert get_protocol(ACT_RZ) is ACT_RZ
    with pytest.raises(ValueError, match="'zz'"):
        get_protocol('zz')


def test_xy_triplets_are_exact_shifts_of_each_other():
    t = make_triplets(ENV, 'xy', n_per_action=3, random_state=1)
    assert isinstance(t, Triplets) and len(t) == 243
    I0 = t.I0.reshape(-1, 15, 15)
    I1 = t.I1.reshape(-1, 15, 15)
    for k in range(len(t)):
        dx, dy = t.motion[k].astype(int)
        # i1[r, c] = env[cy + dy + r - 7, cx + dx + c - 7] = i0[r + dy, c + dx]
        a = I0[k, max(dy, 0):15 + min(dy, 0), max(dx, 0):15 + min(dx, 0)]
        b = I1[k, max(-dy, 0):15 + min(-dy, 0), max(-dx, 0):15 + min(-dx, 0)]
        np.testing.assert_array_equal(a, b)


def test_every_action_appears_n_per_action_times_with_its_params_as_motion():
    t = make_triplets(ENV, 'rz', n_per_action=2, random_state=0)
    np.testing.assert_array_equal(np.bincount(t.actions, minlength=81), np.full(81, 2))
    np.testing.assert_array_equal(t.motion, ACT_RZ.action_params[t.actions])


def test_rz_action_with_angle_zero_and_zoom_one_is_the_identity():
    identity = int(np.flatnonzero((ACT_RZ.action_params[:, 0] == 0)
                                  & np.isclose(ACT_RZ.action_params[:, 1], 1.0))[0])
    assert identity == 40
    t = make_triplets(ENV, 'rz', n_per_action=2, random_state=0)
    same = t.actions == identity
    np.testing.assert_array_equal(t.I1[same], t.I0[same])
    assert not np.allclose(t.I1[~same], t.I0[~same])


def test_rz_apply_rotates_and_zooms_about_the_retina_centre():
    centres = np.array([[60.0, 64.0], [70.0, 50.0]])
    ids = np.array([0, 80])
    i1 = ACT_RZ.apply(ENV, centres, ids)
    expected = sample_retina(ENV, centres, angle=np.deg2rad([-100, 100]), zoom=[0.8, 1.2])
    np.testing.assert_array_equal(i1, expected)
    # The centre pixel never moves under rotation and zoom.
    np.testing.assert_array_equal(i1[:, 112], ENV[[64, 50], [60, 70]])


def test_same_seed_gives_identical_splits_and_another_seed_differs():
    a = make_splits(ENV, 'xy', n_per_action=2, random_state=5)
    b = make_splits(ENV, 'xy', n_per_action=2, random_state=5)
    c = make_splits(ENV, 'xy', n_per_action=2, random_state=6)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.I0, y.I0)
        np.testing.assert_array_equal(x.I1, y.I1)
        np.testing.assert_array_equal(x.actions, y.actions)
    assert not np.array_equal(a[0].I0, c[0].I0)


def test_splits_have_half_as_many_validation_triplets_and_are_independent():
    train, val, test = make_splits(ENV, 'rz', n_per_action=4, random_state=0)
    assert (len(train), len(val), len(test)) == (324, 162, 324)
    assert not np.array_equal(train.I0, test.I0)


def test_make_triplets_rejects_an_environment_too_small_for_the_protocol():
    with pytest.raises(ValueError, match='too small'):
        make_triplets(np.zeros((24, 24)), 'rz', n_per_action=1)


def test_margin_keeps_every_action_inside_the_environment():
    for protocol in (ACT_XY, ACT_RZ):
        m = protocol.margin()
        env = np.zeros((2 * m + 1, 2 * m + 1))
        ids = np.arange(81)
        protocol.apply(env, np.full((81, 2), float(m)), ids)


def test_protocol_transforms_reject_out_of_range_and_scalar_ids():
    with pytest.raises(ValueError, match='out of range'):
        ACT_XY.transforms([81])
    with pytest.raises(ValueError, match=r'action_ids.*shape \(n,\)'):
        ACT_XY.transforms(3)
