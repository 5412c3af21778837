# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The debug image: size, panel layout, pixel content and the score text."""

import numpy as np
import pytest

from snet_ros.viz.debug import BAR, GAP, PANELS, debug_image, debug_layout


def _crop(img, box):
    r0, c0, h, w = box
    return img[r0:r0 + h, c0:c0 + w]


def _frame(shape, seed=0):
    rng = np.random.default_rng(seed)
    i1 = rng.uniform(0, 1, shape[0] * shape[1])
    pred = np.clip(i1 + rng.normal(0, 0.1, i1.size), 0, 1)
    return i1, pred, i1 - pred


def test_default_scale_makes_a_15x15_retina_large_enough_to_look_at():
    layout = debug_layout((15, 15))
    assert layout.scale == 16
    assert layout.shape == (2 * BAR + 240, 4 * GAP + 3 * 240)
    assert list(layout.panels) == list(PANELS)
    # panels sit side by side, left to right, without overlapping
    cols = [layout.panels[name][1] for name in PANELS]
    assert cols == sorted(cols) and cols[1] - cols[0] == 240 + GAP
    assert debug_layout((64, 48)).scale == 4          # never below 4x
    assert debug_layout((3, 2), scale=5).shape == (2 * BAR + 15, 4 * GAP + 3 * 10)


def test_panels_hold_the_upscaled_retina_prediction_and_residual():
    shape = (7, 5)
    i1, pred, res = _frame(shape)
    res[0], res[1], res[2] = 0.0, 0.25, -1.0   # white, half red, full blue
    img = debug_image(i1, pred, res, shape, score=1.3, rmse=0.05, level=0.04, scale=6)
    layout = debug_layout(shape, 6)
    assert img.dtype == np.uint8 and img.shape == layout.shape + (3,)
    gray = np.round(np.clip(i1, 0, 1) * 255).astype(np.uint8).reshape(shape)
    panel = _crop(img, layout.panels['i1'])
    np.testing.assert_array_equal(panel[::6, ::6, 0], gray)
    np.testing.assert_array_equal(panel[5::6, 5::6, 2], gray)     # every pixel of the block
    assert np.all(panel[..., 0] == panel[..., 1])
    pgray = np.round(np.clip(pred, 0, 1) * 255).astype(np.uint8).reshape(shape)
    np.testing.assert_array_equal(_crop(img, layout.panels['prediction'])[::6, ::6, 1], pgray)
    residual = _crop(img, layout.panels['residual'])[::6, ::6]
    assert tuple(residual[0, 0]) == (255, 255, 255)
    assert tuple(residual[0, 1]) == (255, 127, 127)   # 255 - round(0.5 * 255)
    assert tuple(residual[0, 2]) == (0, 0, 255)


def test_the_score_is_written_below_the_panels():
    shape = (9, 9)
    i1, pred, res = _frame(shape)
    layout = debug_layout(shape)
    scored = debug_image(i1, pred, res, shape, score=2.5, rmse=0.1, level=0.04)
    other = debug_image(i1, pred, res, shape, score=7.5, rmse=0.3, level=0.04)
    unscored = debug_image(i1, pred, res, shape)
    bars = [_crop(im, layout.score_box) for im in (scored, other, unscored)]
    assert all((b == 255).any() for b in bars)           # white text on the dark bar
    assert not np.array_equal(bars[0], bars[1])          # the text follows the score
    assert not np.array_equal(bars[0], bars[2])
    # the panels do not depend on the score
    for name in PANELS:
        np.testing.assert_array_equal(_crop(scored, layout.panels[name]),
                                      _crop(unscored, layout.panels[name]))


@pytest.mark.parametrize('kwargs, match', [
    ({'retina_shape': (0, 5)}, 'positive sizes'),
    ({'scale': 3}, r'scale.*>= 4'),
    ({'residual_range': 0.0}, 'residual_range'),
])
def test_bad_arguments_are_refused_with_their_name(kwargs, match):
    args = {'retina_shape': (3, 3), **kwargs}
    with pytest.raises(ValueError, match=match):
        debug_image(np.zeros(9), np.zeros(9), np.zeros(9), **args)


def test_a_wrong_sized_panel_is_refused_with_its_name():
    with pytest.raises(ValueError, match=r'prediction.*9 values'):
        debug_image(np.zeros(9), np.zeros(8), np.zeros(9), (3, 3))
