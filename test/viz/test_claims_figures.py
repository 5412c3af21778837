# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Figures of the claims and the missing paper panels: start vs final fields, Fig. 13's path."""

import cv2
import numpy as np
import pytest

from snet_ros.viz import figures, maps


def _png(fig, tmp_path, name):
    path = tmp_path / f'{name}.png'
    figures.save_figure(fig, path)
    img = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    assert img.std() > 0
    return img


def test_init_final_rf_figure_shows_both_maps_in_their_rf_colours(tmp_path):
    rng = np.random.default_rng(0)
    S0 = np.zeros((9, 225))
    S0[rng.integers(0, 9, 225), np.arange(225)] = 1.0
    ys, xs = np.divmod(np.arange(225), 15)
    S1 = np.zeros((9, 225))
    S1[(ys // 5) * 3 + xs // 5, np.arange(225)] = 1.0
    S1[4] = 0.0                      # one empty RF at the end
    fig = figures.init_final_figure(S0, S1, 'rf', (15, 15), title='ExpXY: sensor RFs')
    assert len([ax for ax in fig.axes if ax.images]) == 2
    titles = [ax.get_title() for ax in fig.axes if ax.images]
    assert titles[0].startswith('initialisation\n(9 of 9') and \
        titles[1].startswith('final\n(8 of 9')
    img = _png(fig, tmp_path, 'rf_init_final')
    palette = maps.categorical_palette(9)
    # The start uses all 9 colours; RF 4's colour is seen on the left half only.
    left, right = img[:, :img.shape[1] // 2], img[:, img.shape[1] // 2:]
    assert np.count_nonzero(np.all(left == palette[4], axis=2)) > 100
    assert np.count_nonzero(np.all(right == palette[4], axis=2)) == 0


def test_init_final_mf_figure_and_bad_input(tmp_path):
    M0 = np.full((81, 9), 0.01)
    M0[np.arange(81), np.arange(81) % 9] = 1.0
    M1 = np.zeros((81, 9))
    M1[np.arange(81), (np.arange(81) // 9) // 3 * 3 + (np.arange(81) % 9) // 3] = 1.0
    fig = figures.init_final_figure(M0, M1, 'mf', (9, 9), row_values=range(-4, 5),
                                    col_values=range(-4, 5), row_label='dy', col_label='dx')
    axes = [ax for ax in fig.axes if ax.images]
    assert [ax.get_ylabel() for ax in axes] == ['dy', 'dy']
    _png(fig, tmp_path, 'mf_init_final')
    with pytest.raises(ValueError, match=r'init_final_figure \(start, final\): shapes differ'):
        figures.init_final_figure(M0, M1[:, :8], 'mf', (9, 9))
    with pytest.raises(ValueError, match=r'init_final_figure \(kind\)'):
        figures.init_final_figure(M0, M1, 'pf', (9, 9))


def test_rf_size_eccentricity_figure_draws_a_point_per_rf(tmp_path):
    pts = {'ExpXY': ([1.0, 2.0, 3.0], [25.0, 24.0, 26.0]), 'ExpRZ': ([0.5, 4.0], [5.0, 40.0])}
    fig = figures.rf_size_eccentricity_figure(pts)
    ax = fig.axes[0]
    markers = [ln for ln in ax.lines if ln.get_marker() == 'o']
    assert [len(ln.get_xdata()) for ln in markers] == [3, 2]
    assert len(ax.lines) == 4       # points and a fitted line per set
    _png(fig, tmp_path, 'ecc')
    with pytest.raises(ValueError, match='differ in shape'):
        figures.rf_size_eccentricity_figure({'a': ([1.0], [1.0, 2.0])})


def test_flight_path_figure_colours_by_time_with_yaw_arrows(tmp_path):
    t = np.linspace(0.0, 60.0, 121)
    x, y = 10 * np.cos(t / 10), 10 * np.sin(t / 10)
    yaw = t / 10 + np.pi / 2             # heading along the circle
    fig = figures.flight_path_figure(t, x, y, yaw, arrow_every_s=10)
    ax = fig.axes[0]
    lc = ax.collections[0]
    assert len(lc.get_segments()) == 120
    np.testing.assert_allclose(lc.get_array(), (t[:-1] + t[1:]) / 2)
    q = [c for c in ax.collections if c.__class__.__name__ == 'Quiver'][0]
    assert len(q.U) == 7                 # at 0, 10, ..., 60 s
    np.testing.assert_allclose(np.arctan2(q.V, q.U), np.angle(np.exp(1j * yaw[::20])))
    assert ax.get_aspect() == 1.0
    _png(fig, tmp_path, 'flight')
    with pytest.raises(ValueError, match='flight_path_figure: expected t_s, x, y and yaw'):
        figures.flight_path_figure(t, x, y[:-1], yaw)
    with pytest.raises(ValueError, match=r'flight_path_figure \(arrow_every_s\)'):
        figures.flight_path_figure(t, x, y, yaw, arrow_every_s=0)
