# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Tests of the matplotlib figures (snet_ros.viz.figures): each one saves a valid PNG."""

import cv2
import numpy as np
import pytest

from snet_ros.viz import figures

H = W = 15


def grid_S(gh=3, gw=3, h=H, w=W):
    ys, xs = np.divmod(np.arange(h * w), w)
    S = np.zeros((gh * gw, h * w))
    S[(ys * gh // h) * gw + xs * gw // w, np.arange(h * w)] = 1.0
    return S


def xy_M():
    a = np.arange(81)
    r, c = np.divmod(a, 9)
    M = np.zeros((81, 9))
    M[a, (r // 3) * 3 + c // 3] = 1.0
    return M


def shift_right_P():
    P = np.zeros((9, 9))
    for t in range(9):
        if t % 3 < 2:
            P[t + 1, t] = 1.0
    return P


def assert_saves_png(fig, path, min_side=150, max_side=2500):
    figures.save_figure(fig, path)
    img = cv2.imread(str(path))
    assert img is not None
    h, w = img.shape[:2]
    assert min_side <= h <= max_side and min_side <= w <= max_side, (h, w)
    assert img.std() > 0                     # not a blank canvas
    return img


RNG = np.random.default_rng(0)


FIGURES = {
    'rf': lambda: figures.rf_map_figure(grid_S(), (H, W)),
    'rf_voronoi': lambda: figures.rf_map_figure(grid_S(), (H, W), voronoi=True),
    'mf_xy': lambda: figures.mf_map_figure(xy_M(), row_values=range(-4, 5),
                                           col_values=range(-4, 5), row_label='dy (px)',
                                           col_label='dx (px)'),
    'mf_rz_action': lambda: figures.mf_map_figure(
        xy_M(), row_values=range(-100, 101, 25), col_values=np.arange(0.8, 1.21, 0.05),
        row_label='rotation (deg)', col_label='zoom', action=40),
    'mf_no_grid': lambda: figures.mf_map_figure(np.vstack([xy_M(), xy_M()[:14]]),
                                                grid_shape=None),
    'flow': lambda: figures.flow_map_figure(grid_S(), shift_right_P(), (H, W),
                                            action_name='u = (0, 1)', voronoi=True,
                                            action_vector=(1, 0)),
    'predictor': lambda: figures.predictor_matrix_figure(shift_right_P()),
    'rmse_maps': lambda: figures.rmse_maps_figure(
        {'SNet': RNG.random(H * W), 'NNet': RNG.random((H, W))}, (H, W)),
    'boxplot': lambda: figures.rmse_boxplot_figure(
        {'SNet': RNG.normal(0.10, 0.01, 10), 'NNet': RNG.normal(0.11, 0.01, 10)}),
    'strip': lambda: figures.prediction_strip_figure(
        RNG.random((2, H * W)), RNG.random((2, H * W)),
        {'SNet': RNG.random((2, H * W)), 'NNet': RNG.random((2, H * W))}, (H, W),
        row_labels=['u = (4, -4)', 'u = (0, 1)']),
    'curves': lambda: figures.training_curves_figure(
        [{'iter': i, 'train_rmse': 1.0 / (i + 1), 'val_rmse': 1.1 / (i + 1), 'time_s': 0.1 * i}
         for i in range(20)]),
    'curves_no_val_no_time': lambda: figures.training_curves_figure(
        [{'iter': i, 'train_rmse': 1.0 / (i + 1), 'val_rmse': None} for i in range(5)]),
}


@pytest.mark.parametrize('name', sorted(FIGURES))
def test_every_figure_function_returns_a_figure_that_saves_a_valid_png(name, tmp_path):
    fig = FIGURES[name]()
    assert_saves_png(fig, tmp_path / f'{name}.png')


def test_figures_can_share_one_figure_through_ax(tmp_path):
    fig = figures._new_figure((12, 4))
    axes = fig.subplots(1, 3)
    figures.predictor_matrix_figure(shift_right_P(), ax=axes[0])
    figures.mf_map_figure(xy_M(), action=80, ax=axes[1])
    out = figures.flow_map_figure(grid_S(), shift_right_P(), (H, W), ax=axes[2])
    assert out is fig
    img = assert_saves_png(fig, tmp_path / 'fig8.png')
    assert img.shape[1] > img.shape[0]


def test_save_figure_leaves_no_temporary_file(tmp_path):
    figures.save_figure(figures.predictor_matrix_figure(np.eye(4)), tmp_path / 'p.png')
    assert [p.name for p in tmp_path.iterdir()] == ['p.png']


def test_voronoi_segments_split_two_points_on_their_bisector():
    segs = figures.voronoi_segments(np.array([[2.0, 7.0], [12.0, 7.0]]), (-0.5, 14.5, -0.5, 14.5))
    central = [s for s in segs if np.allclose(s[:, 0], 7.0)]
    assert len(central) == 1
    lo, hi = sorted(central[0][:, 1])
    assert lo < -0.5 and hi > 14.5          # crosses the whole retina; the axes clip it


def test_rmse_maps_figure_raises_on_wrong_map_size():
    with pytest.raises(ValueError, match=r"rmse_maps_figure \(per_pixel_by_model\['SNet'\]\)"):
        figures.rmse_maps_figure({'SNet': np.zeros(10)}, (H, W))


def test_training_curves_figure_raises_on_empty_history():
    with pytest.raises(ValueError, match=r'training_curves_figure \(history\)'):
        figures.training_curves_figure([])


def test_importing_viz_does_not_import_matplotlib():
    from pathlib import Path
    import subprocess
    import sys
    code = ('import sys; import snet_ros.viz.maps, snet_ros.viz.figures; '
            'assert "matplotlib" not in sys.modules, "matplotlib imported"')
    repo = Path(__file__).resolve().parents[2]
    subprocess.run([sys.executable, '-c', code], check=True, cwd=repo)
