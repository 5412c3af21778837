# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The sim node's world (snet_ros.sim.world): flights, the object schedule, the rendering."""

import math

import numpy as np
import pytest

from snet_ros.sim.retina import sample_retina
from snet_ros.sim.world import CameraFlight


def _knot_times(flight, n):
    return [k * flight.move_period_s for k in range(n)]


def test_rz_flight_turns_and_climbs_in_place_on_the_level_grid():
    flight = CameraFlight('texture', 128, (16, 16), flight='rz', max_dyaw=0.3, max_dz=0.5,
                          n_levels=3, z_min=9.0, z_max=11.0, random_state=2)
    states = [flight.state(t) for t in _knot_times(flight, 60)]
    xs = {round(s.x_px, 9) for s in states}
    ys = {round(s.y_px, 9) for s in states}
    assert len(xs) == 1 and len(ys) == 1                      # a fixed position
    dyaw = np.diff([s.yaw for s in states])
    dyaw = (dyaw + math.pi) % (2 * math.pi) - math.pi
    assert set(np.round(dyaw, 9)) <= {-0.3, 0.0, 0.3}
    assert len(set(np.round(dyaw, 9))) == 3                   # all three yaw steps occur
    zs = np.array([s.z for s in states])
    assert np.all((9.0 <= zs) & (zs <= 11.0))                # reflected into the limits
    assert set(np.round(np.abs(np.diff(zs)), 9)) <= {0.0, 0.5}
    assert len(set(np.round(zs, 9))) >= 3
    # Odometry (ENU metres) carries the same pose: the yaw, the altitude, a fixed x / y.
    for s in states:
        assert s.enu == (s.x_px * 0.01, -s.y_px * 0.01, s.z, s.yaw)


def test_rz_frames_are_the_rotated_and_zoomed_environment():
    flight = CameraFlight('texture', 128, (12, 12), flight='rz', max_dyaw=0.4, max_dz=1.0,
                          n_levels=3, random_state=5)
    for t in (0.0, 1.25, 3.0):
        img, st = flight.frame(t)
        expected = sample_retina(flight.env, [[st.x_px, st.y_px]], (12, 12), st.yaw,
                                 10.0 / st.z, border='wrap').reshape(12, 12)
        np.testing.assert_allclose(img, expected)
    # A climb shows a wider, smaller view: a different image from the same point.
    assert not np.allclose(flight.frame(0.0)[0], flight.frame(3.0)[0])


def test_xy_flight_moves_by_the_level_grid_at_constant_height_and_yaw():
    flight = CameraFlight('texture', 128, (16, 16), flight='xy', max_step_px=6.0, n_levels=3,
                          random_state=1)
    states = [flight.state(t) for t in _knot_times(flight, 40)]
    h, w = flight.env.shape
    for a, b in zip(states, states[1:]):
        dx = (b.x_px - a.x_px + w / 2) % w - w / 2
        dy = (b.y_px - a.y_px + h / 2) % h - h / 2
        assert round(dx, 9) in (-6.0, 0.0, 6.0) and round(dy, 9) in (-6.0, 0.0, 6.0)
        assert b.z == 10.0 and b.yaw == 0.0


def test_object_follows_its_on_off_schedule_and_is_drawn_in_the_frame():
    flight = CameraFlight('texture', 128, (24, 24), flight='xy', object_enabled=True,
                          object_start_s=2.0, object_on_s=1.0, object_off_s=0.5,
                          object_size_px=6, object_value=1.0, random_state=4)
    for t in np.arange(0.0, 8.0, 0.05):
        img, st = flight.frame(t)
        on = t >= 2.0 and (t - 2.0) % 1.5 < 1.0
        assert st.object_visible == on, t
        if on:
            x, y = st.object_xy
            assert 0.0 <= x <= 24 - 6 and 0.0 <= y <= 24 - 6    # bounces inside the image
            x0, y0 = round(x), round(y)
            assert np.all(img[y0:y0 + 6, x0:x0 + 6] == 1.0)
        else:
            assert st.object_xy is None
    # It moves at object_speed_px_s (default 20 px/s) until it bounces.
    a, b = flight.state(2.0).object_xy, flight.state(2.05).object_xy
    assert math.hypot(b[0] - a[0], b[1] - a[1]) == pytest.approx(1.0, abs=1e-6)


def test_object_never_shows_when_disabled_and_frames_match_without_it():
    plain = CameraFlight('texture', 128, (24, 24), flight='xy', random_state=4)
    with_obj = CameraFlight('texture', 128, (24, 24), flight='xy', object_enabled=True,
                            object_start_s=1.0, object_on_s=1.0, object_off_s=1.0,
                            random_state=4)
    for t in (0.0, 0.5, 1.5, 2.5):
        img0, st0 = plain.frame(t)
        img1, st1 = with_obj.frame(t)
        assert not st0.object_visible
        if st1.object_visible:
            assert not np.array_equal(img0, img1)
        else:
            np.testing.assert_array_equal(img0, img1)
