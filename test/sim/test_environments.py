# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Tests of the built-in and file environments."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from snet_ros.sim.environments import (
    ENVIRONMENT_NAMES,
    GENERATED_NAMES,
    PHOTO_NAMES,
    get_environment,
    load_environment,
    make_environment,
    photo_path,
)

SETUP = Path(__file__).resolve().parents[2] / 'setup.py'


@pytest.mark.parametrize('name', GENERATED_NAMES)
def test_environments_are_square_in_unit_range_and_deterministic(name):
    env = make_environment(name, size=96, random_state=3)
    assert env.shape == (96, 96)
    assert env.dtype == np.float64
    assert env.min() >= 0 and env.max() <= 1
    assert env.std() > 0.05
    np.testing.assert_array_equal(env, make_environment(name, size=96, random_state=3))


@pytest.mark.parametrize('name', ['texture', 'dots'])
def test_random_environments_differ_between_seeds(name):
    assert not np.array_equal(make_environment(name, 64, 0), make_environment(name, 64, 1))


def test_vertical_stripes_are_constant_down_each_column():
    env = make_environment('vstripes', 64)
    np.testing.assert_array_equal(env, np.broadcast_to(env[0], env.shape))


def test_diagonal_stripes_are_constant_along_the_anti_diagonal():
    env = make_environment('dstripes', 64)
    np.testing.assert_allclose(env[1:, :-1], env[:-1, 1:], atol=1e-12)


def test_make_environment_rejects_an_unknown_name():
    with pytest.raises(ValueError, match="'marble'"):
        make_environment('marble')


def test_get_environment_accepts_a_name_a_path_and_an_array(tmp_path):
    path = tmp_path / 'env.png'
    img = (np.arange(64 * 48) % 256).reshape(48, 64).astype(np.uint8)
    cv2.imwrite(str(path), img)
    np.testing.assert_array_equal(get_environment('dots', size=64), make_environment('dots', 64))
    np.testing.assert_allclose(get_environment(str(path)), img / 255.0)
    np.testing.assert_allclose(get_environment(path), img / 255.0)
    arr = np.full((40, 40), 0.5)
    assert get_environment(arr) is not None
    with pytest.raises(ValueError, match='neither a built-in'):
        get_environment('marble')


def test_load_environment_raises_naming_a_missing_path(tmp_path):
    path = tmp_path / 'nope.png'
    with pytest.raises(ValueError, match='nope.png'):
        load_environment(path)


def test_load_environment_raises_on_a_file_that_is_not_an_image(tmp_path):
    path = tmp_path / 'notes.png'
    path.write_text('not an image')
    with pytest.raises(ValueError, match='notes.png'):
        load_environment(path)


def test_load_environment_raises_on_a_tiny_image(tmp_path):
    path = tmp_path / 'tiny.png'
    cv2.imwrite(str(path), np.zeros((8, 8), np.uint8))
    with pytest.raises(ValueError, match='tiny.png.*smaller'):
        load_environment(path)


def test_load_environment_reads_16_bit_images_to_unit_range(tmp_path):
    path = tmp_path / 'deep.png'
    img = np.full((40, 40), 65535, np.uint16)
    img[0, 0] = 0
    cv2.imwrite(str(path), img)
    env = load_environment(path)
    assert env[0, 0] == 0 and env[1, 1] == 1


@pytest.mark.parametrize('name', PHOTO_NAMES)
def test_packaged_photographs_are_built_in_environments(name):
    assert name in ENVIRONMENT_NAMES
    env = get_environment(name, size=96, random_state=5)      # own size, no seed needed
    assert env.shape == (512, 512)
    assert env.dtype == np.float64
    assert 0 <= env.min() < env.max() <= 1
    assert env.std() > 0.05
    np.testing.assert_array_equal(env, load_environment(photo_path(name)))


def test_packaged_photographs_carry_their_licence_and_are_installed_by_setup():
    source = (photo_path('gravel').parent / 'SOURCE.md').read_text()
    assert 'CC0' in source and all(f'{name}.png' in source for name in PHOTO_NAMES)
    setup = SETUP.read_text()
    assert "'textures/*.png'" in setup and "'textures/SOURCE.md'" in setup


def test_make_environment_points_a_photograph_name_to_get_environment():
    with pytest.raises(ValueError, match='get_environment'):
        make_environment('gravel', 64)
    with pytest.raises(ValueError, match='not one of the packaged photographs'):
        photo_path('texture')
