# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The forward-looking camera: how each of the 4 DoF moves the view, and its oracle warp."""

import math

import cv2
import numpy as np
import pytest

from snet_ros.io.images import to_retina
from snet_ros.sim.forward_camera import ForwardCamera, ForwardGeometry

SHAPE = (48, 80)


def _blob_ground(x_m, y_m, mpp=0.1, size=256, sigma_px=3.0):
    """Make a dark ground with one bright blob at world point (x_m, y_m) (origin at the centre)."""
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float64)
    px, py = size / 2 + x_m / mpp, size / 2 - y_m / mpp
    return 0.1 + 0.8 * np.exp(-((xx - px) ** 2 + (yy - py) ** 2) / (2 * sigma_px ** 2))


@pytest.fixture(scope='module')
def blob_camera():
    # A uniform far field: only the blob on the ground moves.
    return ForwardCamera(_blob_ground(8.0, -1.0), SHAPE, haze_m=1e6,
                         panorama=np.full((64, 256), 0.1), random_state=0)


@pytest.fixture(scope='module')
def textured_camera():
    return ForwardCamera('texture', SHAPE, env_size=256, random_state=1)


def _centroid(img, background=0.1):
    w = np.clip(img - background - 0.02, 0, None)
    rows, cols = np.indices(img.shape)
    return float((w * cols).sum() / w.sum()), float((w * rows).sum() / w.sum())


def test_flying_forward_moves_a_ground_feature_away_from_the_focus_of_expansion(blob_camera):
    cam = blob_camera
    foe = np.array([cam.cx, cam.horizon_row()])
    before = np.array(_centroid(cam.render((0.0, 0.0, 3.0, 0.0))))
    after = np.array(_centroid(cam.render((1.0, 0.0, 3.0, 0.0))))
    assert np.linalg.norm(after - foe) > np.linalg.norm(before - foe) + 2.0
    # Radially: the move is along the ray from the focus of expansion.
    radial = (before - foe) / np.linalg.norm(before - foe)
    move = (after - before) / np.linalg.norm(after - before)
    assert radial @ move > 0.95


def test_flying_left_shifts_the_ground_right_and_climbing_moves_it_down(blob_camera):
    cam = blob_camera
    x0, y0 = _centroid(cam.render((0.0, 0.0, 3.0, 0.0)))
    x1, y1 = _centroid(cam.render((0.0, 0.5, 3.0, 0.0)))     # 0.5 m to the left (ENU +y)
    assert x1 - x0 > 2.0 and abs(y1 - y0) < 0.5
    x2, y2 = _centroid(cam.render((0.0, 0.0, 3.5, 0.0)))     # 0.5 m higher
    assert y2 - y0 > 1.5
    # Climbing leaves the horizon where it is: the far-field rows do not change.
    far = cam.far_field_mask()
    a, b = cam.render((0.0, 0.0, 3.0, 0.0)), cam.render((0.0, 0.0, 3.5, 0.0))
    assert np.abs(a - b)[far][:-SHAPE[1]].max() < 1e-6   # all but the boundary row


def test_yaw_shifts_the_image_sideways_by_the_turned_angle(textured_camera):
    cam = textured_camera
    dyaw = 0.1
    a = cam.render((0.0, 0.0, 3.0, 0.0)).astype(np.float32)
    b = cam.render((0.0, 0.0, 3.0, dyaw)).astype(np.float32)
    rows = slice(0, int(cam.horizon_row()))        # the far field: a pure rotation
    (dx, dy), _ = cv2.phaseCorrelate(a[rows], b[rows])
    # Turning left (counter-clockwise) moves the scene right, by about fx * dyaw pixels.
    assert dx == pytest.approx(cam.fx * dyaw, rel=0.2)
    assert abs(dy) < 0.5


def test_the_far_field_ignores_translation(textured_camera):
    cam = textured_camera
    far = cam.far_field_mask()
    a = cam.render((0.0, 0.0, 3.0, 0.3))
    b = cam.render((5.0, -3.0, 3.0, 0.3))
    # Only sub-pixels on the boundary row see the ground in one view and the sky in another.
    assert np.abs(a - b)[far][:-SHAPE[1]].max() < 1e-6


def test_oracle_warp_beats_identity_on_held_out_moves(textured_camera):
    cam = textured_camera
    rng = np.random.default_rng(5)
    err_oracle, err_identity = [], []
    for _ in range(16):
        p0 = np.array([rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(2.5, 3.5),
                       rng.uniform(-math.pi, math.pi)])
        move = np.array([*rng.normal(0, 0.6, 2), rng.normal(0, 0.1), rng.normal(0, 0.15)])
        p1 = p0 + move
        f0, f1 = cam.render(p0), cam.render(p1)
        pred, valid = cam.oracle_warp(f0, p0, p1)
        assert valid.mean() > 0.5
        r1 = to_retina(f1)
        err_oracle.append(np.mean((to_retina(pred) - r1) ** 2))
        err_identity.append(np.mean((to_retina(f0) - r1) ** 2))
    oracle, identity = math.sqrt(np.mean(err_oracle)), math.sqrt(np.mean(err_identity))
    assert oracle < 0.6 * identity


def test_oracle_warp_is_the_identity_for_no_move(textured_camera):
    cam = textured_camera
    pose = (1.0, 2.0, 3.0, 0.5)
    f0 = cam.render(pose)
    pred, valid = cam.oracle_warp(f0, pose, pose)
    assert valid.all() and np.allclose(pred, f0, atol=1e-5)


def test_rendering_is_deterministic_with_a_seed():
    a = ForwardCamera('texture', (12, 20), env_size=64, random_state=3)
    b = ForwardCamera('texture', (12, 20), env_size=64, random_state=3)
    c = ForwardCamera('texture', (12, 20), env_size=64, random_state=4)
    pose = (0.5, -0.5, 3.0, 1.0)
    assert np.array_equal(a.render(pose), b.render(pose))
    assert not np.array_equal(a.render(pose), c.render(pose))
    img = a.render(pose)
    assert img.shape == (12, 20) and img.min() >= 0 and img.max() <= 1


def test_the_horizon_sits_above_the_centre_by_the_pitch():
    geo = ForwardGeometry((36, 64), hfov_deg=80.0, pitch_deg=10.0)
    assert geo.fx == pytest.approx(32 / math.tan(math.radians(40)))
    assert geo.horizon_row() == pytest.approx(17.5 - geo.fy * math.tan(math.radians(10)))
    far = geo.far_field_mask()
    assert far[0].all() and not far[-1].any()
    same = ForwardGeometry((36, 64), pitch_deg=10.0, intrinsics=(geo.fx, geo.fy, 31.5, 17.5))
    assert same.hfov_deg == pytest.approx(80.0)


@pytest.mark.parametrize('kwargs, match', [
    ({'shape': (1, 10)}, 'shape'),
    ({'hfov_deg': 0.0}, 'hfov_deg'),
    ({'pitch_deg': 95.0}, 'pitch_deg'),
    ({'metres_per_pixel': 0.0}, 'metres_per_pixel'),
    ({'oversample': 0}, 'oversample'),
])
def test_bad_parameters_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ForwardCamera('texture', env_size=64, **kwargs)


def test_render_refuses_a_camera_on_or_under_the_ground(textured_camera):
    with pytest.raises(ValueError, match='altitude'):
        textured_camera.render((0.0, 0.0, 0.0, 0.0))
