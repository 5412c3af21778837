# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The flight path of a recording (Fig. 13) read from the sample recordings."""

from pathlib import Path

import numpy as np
import pytest

from snet_ros.experiments.flight import flight_track
from snet_ros.io.recordings import open_recording

BAGS = Path(__file__).resolve().parents[2] / 'bags'


def test_track_holds_every_pose_of_a_short_recording_in_time_order():
    path = BAGS / 'sim_flight_mcap'
    with open_recording(path) as rec:
        poses = list(rec.poses())
    tr = flight_track(path)
    assert tr['n_poses'] == len(poses) == len(tr['x'])
    t = np.asarray(tr['t_s'])
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert tr['duration_s'] == pytest.approx((poses[-1].t_ns - poses[0].t_ns) * 1e-9)
    assert tr['x'][5] == pytest.approx(poses[5].x, abs=1e-3)
    assert tr['yaw'][-1] == pytest.approx(poses[-1].yaw, abs=1e-4)


def test_track_is_thinned_keeping_the_first_and_last_pose():
    full = flight_track(BAGS / 'sim_flight_mcap')
    thin = flight_track(BAGS / 'sim_flight_mcap', max_points=50)
    assert len(thin['x']) == 50 and thin['n_poses'] == full['n_poses']
    assert (thin['x'][0], thin['y'][-1]) == (full['x'][0], full['y'][-1])
    assert thin['t_s'][-1] == full['t_s'][-1]


def test_track_of_a_missing_recording_or_a_bad_size_is_refused(tmp_path):
    with pytest.raises(ValueError, match='flight_track: cannot read the poses of'):
        flight_track(tmp_path / 'nothing.bag')
    with pytest.raises(ValueError, match=r'flight_track \(max_points\)'):
        flight_track(BAGS / 'sim_flight_mcap', max_points=1)
