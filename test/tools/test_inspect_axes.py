# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``snet-inspect`` lays a drone model's MF map out over its quantiser's motion axes."""

import warnings

import cv2
import numpy as np

from snet_ros.core.model import SNet
from snet_ros.io.quantiser import MotionQuantiser
from snet_ros.tools import inspect_model
from snet_ros.viz import maps


def _quantiser():
    levels = [np.linspace(-1, 1, 3), np.linspace(-1, 1, 3), np.array([-1.0, 1.0]), np.zeros(1)]
    grid = np.stack(np.meshgrid(*levels, indexing='ij'), axis=-1).reshape(-1, 4)
    return MotionQuantiser(n_bins=[3, 3, 2, 1]).fit(grid)


def _fitted(n_actions):
    rng = np.random.default_rng(0)
    I0 = rng.uniform(size=(4 * n_actions, 49))
    actions = np.tile(np.arange(n_actions), 4)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')     # two iterations: a picture, not a model
        return SNet(4, 3, n_actions=n_actions, retina_shape=(7, 7), max_iter=2).fit(
            I0, np.roll(I0, 1, axis=1), actions)


def _mf_png(paths):
    path = next(p for p in paths if p.name == 'mf_map.png')
    return cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)


def test_a_model_with_an_embedded_quantiser_gets_the_motion_axes_layout(tmp_path):
    q = _quantiser()
    q.save(tmp_path / 'q.npz')
    model = _fitted(q.n_actions_)
    qbytes = np.frombuffer((tmp_path / 'q.npz').read_bytes(), dtype=np.uint8)
    model.save(tmp_path / 'replay.npz', extra_arrays={'quantiser_npz': qbytes})
    paths = inspect_model.inspect_model(tmp_path / 'replay.npz', tmp_path / 'out')
    np.testing.assert_array_equal(_mf_png(paths),
                                  maps.mf_axes_map(model.M_, q.coder_.table_, q.n_bins_))
    assert 'over the motion axes' in (tmp_path / 'out' / 'index.html').read_text()


def test_the_quantiser_option_lays_out_a_learner_model_and_without_it_ids_are_in_order(
        tmp_path):
    q = _quantiser()
    q.save(tmp_path / 'quantiser.npz')
    model = _fitted(q.n_actions_)
    model.save(tmp_path / 'learner.npz')
    assert inspect_model.main([str(tmp_path / 'learner.npz'), '--out', str(tmp_path / 'a'),
                               '--quantiser', str(tmp_path / 'quantiser.npz')]) == 0
    img = cv2.cvtColor(cv2.imread(str(tmp_path / 'a' / 'mf_map.png')), cv2.COLOR_BGR2RGB)
    np.testing.assert_array_equal(img, maps.mf_axes_map(model.M_, q.coder_.table_, q.n_bins_))
    paths = inspect_model.inspect_model(tmp_path / 'learner.npz', tmp_path / 'b')
    assert 'id order' in (tmp_path / 'b' / 'index.html').read_text()
    assert _mf_png(paths).shape != img.shape
