# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Forward flights: the bag's camera geometry, the oracle on it, and the RF layout measures."""

import math
from pathlib import Path

import numpy as np
import pytest

from snet_ros.experiments import forward
from snet_ros.sim.forward_camera import ForwardGeometry

BAG = Path(__file__).resolve().parents[2] / 'bags' / 'ardrone_forward.bag'


def test_retina_regions_put_the_sky_on_top_the_treeline_next_and_the_ground_below():
    geo = ForwardGeometry((36, 64), hfov_deg=80.0, pitch_deg=10.0)
    labels, el = forward.retina_regions(geo, (15, 15))
    assert np.all(np.diff(el) < 0)                      # rows go down in elevation
    column = labels[:, 0]
    assert list(column[:2]) == [0, 0] and list(column[2:5]) == [1, 1, 1]
    assert np.all(column[5:] == 2)
    assert np.all(labels == column[:, None])


def _fields(labels):
    ids = np.unique(labels)
    return np.stack([(labels == k).astype(np.float64).ravel() for k in ids])


def test_rf_layout_stats_measures_elongation_and_size_by_region():
    # Sky: two 1x3 fields; treeline: one 1x6 band; ground: two 4x3 fields, taller than wide.
    labels = np.zeros((6, 6), dtype=np.int64)
    labels[0, 3:] = 1
    labels[1, :] = 2
    labels[2:, :3], labels[2:, 3:] = 3, 4
    regions = np.zeros((6, 6), dtype=np.int64)
    regions[1] = 1
    regions[2:] = 2
    stats = forward.rf_layout_stats(_fields(labels), (6, 6), regions, pixel_aspect=2.0)
    by_id = {r['id']: r for r in stats['rfs']}
    assert by_id[2]['aspect'] == pytest.approx(math.sqrt(35 / 12 + 1 / 12) / math.sqrt(1 / 12))
    assert by_id[2]['aspect_view'] == pytest.approx(2 * by_id[2]['aspect'])
    assert by_id[3]['aspect'] == pytest.approx(math.sqrt(2 / 3 + 1 / 12) / math.sqrt(4 / 3))
    assert by_id[3]['region'] == 'ground'
    assert stats['share_wider'] == pytest.approx(0.6)
    sky, veg, ground = (stats['regions'][name] for name in forward.REGIONS)
    assert (sky['n_rfs'], veg['n_rfs'], ground['n_rfs']) == (2, 1, 2)
    assert sky['covering_area'] == 3 and veg['covering_area'] == 6
    assert ground['covering_area'] == 12 and ground['mean_rf_area'] == 12
    assert sky['rfs_per_100px'] == pytest.approx(100 * 2 / 6)
    assert ground['rfs_per_100px'] == pytest.approx(100 * 2 / 24)


def test_rf_layout_stats_refuses_regions_of_another_shape():
    with pytest.raises(ValueError, match='regions'):
        forward.rf_layout_stats(np.ones((2, 9)), (3, 3), np.zeros((2, 2), dtype=np.int64))


def test_geometry_from_recording_names_a_missing_topic(tmp_path):
    from snet_ros.tools import make_sample_bags as samples
    bag = samples.write_ardrone_bag(tmp_path / 'down.bag', 2.0,
                                    env=np.full((64, 64), 0.5))
    with pytest.raises(ValueError, match='camera_info'):
        forward.geometry_from_recording(bag)


@pytest.mark.skipif(not BAG.is_file(), reason='bags/ardrone_forward.bag not present')
def test_the_oracle_beats_identity_on_the_forward_sample_from_the_bag_alone():
    res = forward.oracle_rmse(BAG)
    assert res['n_pairs'] == 480
    assert res['oracle'] < 0.5 * res['identity']


@pytest.mark.skipif(not BAG.is_file(), reason='bags/ardrone_forward.bag not present')
def test_rf_layout_runs_on_the_forward_sample():
    res = forward.rf_layout(BAG, sizes=(9,), seeds=(0,))
    entry = res['sizes'][9]
    assert res['settings']['n_triplets'] == 480
    assert entry['median_aspect'] > 0 and set(entry['regions']) == set(forward.REGIONS)
