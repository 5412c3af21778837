# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The paper's qualitative claims as numbers: on fields whose answer is known, and a real fit."""

import math

import numpy as np
import pytest

from snet_ros.experiments import claims, compare
from snet_ros.sim import get_protocol

SHAPE = (15, 15)


def _partition(labels):
    """Return fields (n, Ns) with weight 1 on each pixel of its label."""
    labels = np.asarray(labels).ravel()
    S = np.zeros((labels.max() + 1, labels.size))
    S[labels, np.arange(labels.size)] = 1.0
    return S


def _blocks():
    """Partition into a 3x3 grid of 5x5 blocks: nine RFs of equal area (ExpXY-like)."""
    r, c = np.divmod(np.arange(225), 15)
    return _partition((r // 5) * 3 + c // 5)


def _foveated(jitter=0.0):
    """Split rings in sectors: 2 RFs near the centre, 3 in the middle ring, 4 outside."""
    r, c = np.divmod(np.arange(225), 15)
    d = np.hypot(r - 7, c - 7)
    ang = np.arctan2(r - 7, c - 7) + np.pi + jitter
    ring = np.digitize(d, [2.6 + jitter, 5.6])
    n = np.array([2, 3, 4])[ring]
    start = np.array([0, 2, 5])[ring]
    return _partition(start + np.minimum((ang / (2 * np.pi) * n).astype(int) % n, n - 1))


# -- receptive fields ------------------------------------------------------------------------

def test_effective_area_counts_equal_weights_and_discounts_faint_ones():
    S = np.zeros((4, 10))
    S[0, :3] = 2.0
    S[1, 0] = 1.0
    S[2, :2] = [1.0, 0.1]
    area = claims.effective_area(S)
    assert area[0] == pytest.approx(3.0)
    assert area[1] == pytest.approx(1.0)
    assert area[2] == pytest.approx(1.1 ** 2 / 1.01)
    assert math.isnan(area[3])


def test_mass_area_counts_the_pixels_carrying_the_fraction():
    S = np.array([[4.0, 0.0, 3.0, 2.0, 1.0], [0.0, 0.0, 0.0, 0.0, 0.0]])
    assert claims.mass_area(S, 0.7)[0] == 2
    assert claims.mass_area(S, 0.71)[0] == 3
    assert claims.mass_area(S, 1.0)[0] == 4
    assert math.isnan(claims.mass_area(S)[1])
    with pytest.raises(ValueError, match=r'mass_area \(fraction\)'):
        claims.mass_area(S, 0.0)


def test_rf_eccentricity_is_the_centroid_distance_from_the_centre():
    S = np.zeros((3, 225))
    S[0, 7 * 15 + 7] = 1.0               # the centre pixel
    S[1, 0] = 1.0                        # the top left corner
    S[2, [0, 14]] = 1.0                  # top row, both ends: centroid (0, 7)
    assert claims.rf_eccentricity(S, SHAPE) == pytest.approx([0.0, 7 * math.sqrt(2), 7.0])


def test_rf_size_grows_with_eccentricity_on_a_foveated_partition():
    out = claims.rf_size_eccentricity([_foveated(), _foveated(0.3)], SHAPE)
    assert out['n_rfs'] == 18
    assert out['spearman_rho'] > 0.7
    assert out['p_value'] < 1e-3
    assert out['slope'] > 0
    assert all(rho > 0.5 for rho in out['rho_runs'])
    # Equal weights: the 90% mass area ranks the RFs as the effective area does.
    assert out['mass_rho'] == pytest.approx(out['spearman_rho'], abs=0.1)
    assert out['mass_p'] < 1e-3


def test_rf_size_against_eccentricity_is_undefined_when_all_areas_are_equal():
    out = claims.rf_size_eccentricity([_blocks()], SHAPE)
    assert out['spearman_rho'] is None and out['p_value'] is None
    assert out['slope'] == pytest.approx(0.0, abs=1e-9)


def test_empty_rfs_are_left_out_of_the_sizes():
    S = np.vstack([_blocks(), np.zeros((1, 225))])
    assert claims.rf_size_eccentricity([S], SHAPE)['n_rfs'] == 9
    assert claims.rf_size_cv(S) == pytest.approx(0.0, abs=1e-12)


def test_uniform_blocks_are_more_uniform_than_foveated_rings():
    rng = np.random.default_rng(0)
    xy = [_blocks() + 0.01 * rng.random((9, 225)) for _ in range(4)]
    rz = [_foveated(j) for j in (0.0, 0.1, 0.2, 0.3)]
    out = claims.rf_size_uniformity(xy, rz)
    assert out['xy']['cv_mean'] < 0.05 < 0.3 < out['rz']['cv_mean']
    assert out['p_value'] < 0.05                        # complete separation, 4 vs 4 runs
    assert out['min_p'] == pytest.approx(1 / 70)
    assert claims.rf_size_uniformity(xy[:1], rz[:1])['p_value'] is None


# -- movement fields --------------------------------------------------------------------------

def test_weighted_spread_is_circular_in_degrees_or_a_weighted_sd():
    w = np.array([[1.0, 1.0, 1.0, 0.0], [1.0, 0.0, 1.0, 0.0]]).T   # (4 values, 2 fields)
    v = np.array([170.0, -170.0, 30.0, 0.0])
    lin = claims.weighted_spread(v, w)
    assert lin[1] == pytest.approx(np.std([170.0, 30.0]))
    circ = claims.weighted_spread(np.array([170.0, -170.0, 0.0, 0.0]),
                                  np.array([[1.0, 1.0, 0.0, 0.0]]).T, circular=True)
    # 170 and -170 degrees are 20 degrees apart on the circle: R = cos(10 deg).
    assert circ[0] == pytest.approx(np.rad2deg(np.sqrt(-2 * np.log(np.cos(np.deg2rad(10))))))
    one = claims.weighted_spread(np.array([50.0, -50.0]), np.array([[2.0], [0.0]]),
                                 circular=True)
    assert one[0] == pytest.approx(0.0, abs=1e-6)
    assert math.isnan(claims.weighted_spread(v, np.zeros((4, 1)))[0])
    with pytest.raises(ValueError, match='weighted_spread'):
        claims.weighted_spread(v, np.ones((3, 2)))


def _rz_grouped(by):
    """Return an ExpRZ M with one MF per rotation angle (``by='angle'``) or per zoom."""
    params = get_protocol('rz').action_params
    col = 0 if by == 'angle' else 1
    _, mf = np.unique(params[:, col], return_inverse=True)
    M = np.zeros((81, 9))
    M[np.arange(81), mf] = 1.0
    return M, params


def test_mfs_of_one_angle_each_group_by_angle_and_not_by_zoom():
    M, params = _rz_grouped('angle')
    ang = claims.mf_grouping([M, M], params[:, 0], circular=True, n_shuffles=199)
    assert ang['spread'] == pytest.approx(0.0, abs=1e-6)
    assert ang['ratio'] < 0.01
    assert ang['p_value'] == pytest.approx(1 / 200)
    zoom = claims.mf_grouping([M], params[:, 1], n_shuffles=199)
    assert zoom['ratio'] > 1.0 and zoom['p_value'] > 0.5


def test_mfs_of_one_zoom_each_do_not_group_by_angle():
    M, params = _rz_grouped('zoom')
    ang = claims.mf_grouping([M], params[:, 0], circular=True, n_shuffles=199,
                             random_state=np.random.default_rng(3))
    assert ang['ratio'] > 1.0 and ang['p_value'] > 0.5


def test_mf_grouping_is_seeded():
    rng = np.random.default_rng(1)
    M = rng.random((81, 9)) ** 4
    a = get_protocol('rz').action_params[:, 0]
    one = claims.mf_grouping([M], a, circular=True, n_shuffles=50, random_state=7)
    two = claims.mf_grouping([M], a, circular=True, n_shuffles=50, random_state=7)
    assert one == two


# -- border -----------------------------------------------------------------------------------

def test_border_error_compares_the_outer_ring_with_the_interior():
    e = np.ones(SHAPE)
    e[claims.border_mask(SHAPE)] = 2.0
    out = claims.border_error(e.ravel(), SHAPE)
    assert out['ratio'] == pytest.approx(2.0)
    assert out['p_value'] < 1e-10
    assert claims.border_mask(SHAPE).sum() == 56
    assert claims.border_mask(SHAPE, 2).sum() == 225 - 121
    noise = np.random.default_rng(0).random(SHAPE)
    assert claims.border_error(noise, SHAPE)['p_value'] > 0.05
    with pytest.raises(ValueError, match=r'border_error \(per_pixel_rmse\): expected 225'):
        claims.border_error(np.ones(224), SHAPE)
    with pytest.raises(ValueError, match=r'border_mask \(width\)'):
        claims.border_mask(SHAPE, 8)


def test_fields_with_nan_are_refused():
    S = _blocks()
    S[0, 0] = np.nan
    with pytest.raises(ValueError, match=r'effective_area \(S\): has NaN'):
        claims.effective_area(S)


# -- from a real fit --------------------------------------------------------------------------

@pytest.fixture(scope='module')
def quick_compare():
    return {p: compare.run_compare(p, runs=1, seed=0, n_per_action=8, max_iter=15,
                                   env_size=256, tanh_max_iter=20) for p in ('xy', 'rz')}


def test_claims_on_a_quick_real_fit(quick_compare):
    res = quick_compare
    c = claims.compare_claims(res['xy'], res['rz'], n_shuffles=199)
    # The numbers are those of the stored fields and maps.
    rec = res['rz']['runs'][0]['fields']
    areas = claims.effective_area(np.asarray(rec['S']))
    assert sorted(c['rf_size_eccentricity']['rz']['area']) == pytest.approx(
        sorted(areas[~np.isnan(areas)]), abs=1e-3)
    b = claims.border_error(res['xy']['per_pixel_rmse']['SNet'], SHAPE)
    assert c['border_error']['xy']['SNet']['ratio'] == pytest.approx(b['ratio'])
    # With one run, the run's map is the mean map.
    assert c['border_error']['xy']['SNet']['ratio_runs'][0] == pytest.approx(b['ratio'],
                                                                            rel=1e-3)
    # Even this small fit organises its MFs by rotation and errs more at the border.
    assert c['mf_angular_grouping']['holds']
    assert c['mf_angular_grouping']['angle']['ratio'] < 0.6
    assert c['border_error']['holds']
    # One run per protocol cannot show the uniformity claim, and says so.
    assert not c['rf_size_uniformity']['holds']
    assert c['rf_size_uniformity']['p_value'] is None
    lines = claims.claim_sentences(c)
    assert len(lines) == 4
    assert all(('Holds at this size' in line) != ('Does not hold' in line) for line in lines)
    assert '1 run, 8 triplets per action' in lines[0]
    table = claims.claims_table(c)
    assert len(table.rows) == 9 and 'holds' in table.columns


def test_compare_stores_every_runs_fields_and_the_start(quick_compare):
    res = quick_compare['xy']
    f = res['runs'][0]['fields']
    assert np.asarray(f['S']).shape == (9, 225)
    assert np.asarray(f['M']).shape == (81, 9)
    assert set(f['per_pixel_rmse']) == {'SNet', 'NNet'}
    ex = res['example']
    S0 = np.asarray(ex['S_init'])
    assert S0.shape == (9, 225) and not np.allclose(S0, ex['S'])
    # The paper's random partition: every pixel has one clearly strongest field.
    top2 = np.sort(S0, axis=0)[-2:]
    assert np.all(top2[1] > 10 * top2[0])


def test_compare_claims_checks_the_protocols(quick_compare):
    with pytest.raises(ValueError, match=r"compare_claims \(compare_xy\): expected the results "
                                         r"of run_compare\('xy'\), got protocol 'rz'"):
        claims.compare_claims(quick_compare['rz'], quick_compare['rz'])


def test_claims_fall_back_to_run_0_of_older_results(quick_compare):
    old = {}
    for p, res in quick_compare.items():
        old[p] = dict(res, runs=[{k: v for k, v in rec.items() if k != 'fields'}
                                 for rec in res['runs']])
    c = claims.compare_claims(old['xy'], old['rz'], n_shuffles=49)
    assert c['rf_size_eccentricity']['rz']['n_rfs'] >= 1
    assert c['border_error']['xy']['SNet']['ratio_runs'] == []


def test_claims_command_reads_two_compare_files(quick_compare, tmp_path, capsys):
    import json
    paths = []
    for p in ('rz', 'xy'):
        paths.append(tmp_path / f'{p}.json')
        paths[-1].write_text(json.dumps(quick_compare[p]))
    assert claims.main([str(v) for v in paths] + ['--shuffles', '49', '--json',
                                                   str(tmp_path / 'claims.json')]) == 0
    out = capsys.readouterr().out
    stored = json.loads((tmp_path / 'claims.json').read_text())
    assert stored['mf_angular_grouping']['angle']['n_shuffles'] == 49
    for line in claims.claim_sentences(stored):
        assert line in out
    with pytest.raises(SystemExit):
        claims.main([str(paths[0])])
