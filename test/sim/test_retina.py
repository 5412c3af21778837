# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Tests of retina sampling: coordinates, exactness, rotation direction and zoom."""

import numpy as np
import pytest

from snet_ros.sim.retina import sample_retina

RNG = np.random.default_rng(0)
ENV = RNG.random((64, 80))


def test_integer_centres_without_rotation_copy_env_pixels_exactly():
    centres = np.array([[10, 20], [40, 7], [72, 56]])
    patches = sample_retina(ENV, centres)
    for (x, y), patch in zip(centres, patches):
        np.testing.assert_array_equal(patch, ENV[y - 7:y + 8, x - 7:x + 8].ravel())


def test_retina_reaching_the_last_row_and_column_is_exact():
    patch = sample_retina(ENV, [[79 - 7, 63 - 7]], angle=2 * np.pi)
    np.testing.assert_array_equal(patch[0], ENV[49:64, 65:80].ravel())


def test_even_retina_centre_is_pixel_half_the_shape():
    patch = sample_retina(ENV, [[30, 20]], retina_shape=(4, 6)).reshape(4, 6)
    np.testing.assert_array_equal(patch, ENV[18:22, 27:33])


def test_quarter_turn_matches_rot90_clockwise_of_the_content():
    centre = [[40, 30]]
    upright = sample_retina(ENV, centre).reshape(15, 15)
    turned = sample_retina(ENV, centre, angle=np.pi / 2).reshape(15, 15)
    np.testing.assert_array_equal(turned, np.rot90(upright, k=-1))
    back = sample_retina(ENV, centre, angle=-np.pi / 2).reshape(15, 15)
    np.testing.assert_array_equal(back, np.rot90(upright, k=1))


def test_zoom_two_samples_half_pixel_steps_of_a_linear_ramp():
    y, x = np.mgrid[0:50, 0:50].astype(float)
    ramp = 0.01 * x + 0.001 * y
    patch = sample_retina(ramp, [[25, 25]], retina_shape=(5, 5), zoom=2.0).reshape(5, 5)
    xs = 25 + (np.arange(5) - 2) / 2
    ys = 25 + (np.arange(5) - 2) / 2
    np.testing.assert_allclose(patch, 0.01 * xs[None, :] + 0.001 * ys[:, None], atol=1e-12)


def test_bilinear_interpolation_is_exact_on_a_plane_under_any_rotation():
    y, x = np.mgrid[0:60, 0:60].astype(float)
    plane = 0.004 * x + 0.007 * y
    angles = np.array([0.3, -1.1, 2.0])
    zooms = np.array([0.8, 1.0, 1.2])
    centres = np.array([[30.5, 29.25], [31, 30], [28.1, 33.7]])
    patches = sample_retina(plane, centres, angle=angles, zoom=zooms).reshape(3, 15, 15)
    v, u = np.mgrid[0:15, 0:15] - 7.0
    for k in range(3):
        c, s = np.cos(angles[k]) / zooms[k], np.sin(angles[k]) / zooms[k]
        xs = centres[k, 0] + u * c + v * s
        ys = centres[k, 1] - u * s + v * c
        np.testing.assert_allclose(patches[k], 0.004 * xs + 0.007 * ys, atol=1e-12)


def test_sample_retina_raises_when_a_retina_leaves_the_environment():
    with pytest.raises(ValueError, match='1 of 2 retinas reach outside'):
        sample_retina(ENV, [[10, 10], [3, 10]])


def test_wrap_border_tiles_the_environment():
    wrapped = sample_retina(ENV, [[80 + 10, 64 + 20]], border='wrap')
    np.testing.assert_array_equal(wrapped, sample_retina(ENV, [[10, 20]]))


def test_clip_border_repeats_the_edge_pixels():
    patch = sample_retina(ENV, [[0, 20]], border='clip').reshape(15, 15)
    np.testing.assert_array_equal(patch[:, :8], np.repeat(ENV[13:28, :1], 8, axis=1))


def test_sample_retina_rejects_bad_zoom_and_angle_shapes():
    with pytest.raises(ValueError, match='zoom'):
        sample_retina(ENV, [[30, 30]], zoom=0.0)
    with pytest.raises(ValueError, match=r'angle.*\(2,\)'):
        sample_retina(ENV, [[30, 30], [31, 31]], angle=[0.0, 0.1, 0.2])
