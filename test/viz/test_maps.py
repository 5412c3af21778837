# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Tests of the cheap RGB maps (snet_ros.viz.maps)."""

import cv2
import numpy as np
import pytest

from snet_ros.viz import maps

H = W = 15


def bands_S(n_bands=3, h=H, w=W):
    """RFs that are vertical bands of the retina (one-hot rows)."""
    xs = np.arange(h * w) % w
    S = np.zeros((n_bands, h * w))
    S[xs * n_bands // w, np.arange(h * w)] = 1.0
    return S


def grid_S(gh=3, gw=3, h=H, w=W):
    ys, xs = np.divmod(np.arange(h * w), w)
    S = np.zeros((gh * gw, h * w))
    S[(ys * gh // h) * gw + xs * gw // w, np.arange(h * w)] = 1.0
    return S


def shift_right_P(gh=3, gw=3):
    """Pq[r, t] = 1 when RF r is the right neighbour of RF t in a gh x gw grid."""
    P = np.zeros((gh * gw, gh * gw))
    for t in range(gh * gw):
        if t % gw < gw - 1:
            P[t + 1, t] = 1.0
    return P


def block_centre_colours(img, scale):
    """Return the colour at the centre of every pixel block, shape (h*w, 3)."""
    c = scale // 2
    return img[c::scale, c::scale].reshape(-1, 3)


def test_palette_is_deterministic_and_distinct():
    for n in (1, 9, 20, 21, 64):
        pal = maps.categorical_palette(n)
        assert pal.shape == (n, 3) and pal.dtype == np.uint8
        assert len({tuple(c) for c in pal}) == n
        assert np.array_equal(pal, maps.categorical_palette(n))
    assert tuple(maps.BACKGROUND) not in {tuple(c) for c in maps.categorical_palette(64)}


def test_rf_map_of_three_bands_has_exactly_three_block_colours():
    S = bands_S(3)
    img = maps.rf_map(S, (H, W), scale=16)
    assert img.shape == (H * 16, W * 16, 3) and img.dtype == np.uint8
    colours = {tuple(c) for c in block_centre_colours(img, 16)}
    assert len(colours) == 3
    assert colours == {tuple(c) for c in maps.categorical_palette(3)}


def test_rf_map_counts_only_used_rfs_and_paints_uncovered_pixels_background():
    S = np.zeros((5, H * W))
    S[:3] = bands_S(3)
    S[:, :W] = 0.0                       # first retina row uncovered
    img = maps.rf_map(S, (H, W), scale=8)
    colours = {tuple(c) for c in block_centre_colours(img, 8)}
    assert len(colours - {tuple(maps.BACKGROUND)}) == 3
    assert tuple(maps.BACKGROUND) in colours
    assert list(maps.used_rfs(S)) == [0, 1, 2]


def test_rf_argmax_labels_picks_strongest_rf_and_minus_one_where_empty():
    S = np.zeros((2, 4))
    S[0] = [0.2, 0.0, 0.5, 0.0]
    S[1] = [0.1, 0.3, 0.6, 0.0]
    labels = maps.rf_argmax_labels(S, (2, 2))
    assert labels.tolist() == [[0, 1], [1, -1]]


def test_contiguity_detector_accepts_bands_and_rejects_a_split_rf():
    S = bands_S(3)
    assert maps.contiguous_rfs(S, (H, W))
    assert maps.rf_components(S, (H, W)) == {0: 1, 1: 1, 2: 1}
    split = S.copy()
    split[:, 7 * W:8 * W] = 0.0          # a horizontal cut: band 0 and 1 and 2 each in two
    split[0, 7 * W:8 * W] = 1.0          # ... except row 7 goes wholly to RF 0
    comps = maps.rf_components(split, (H, W))
    assert comps[1] == 2 and comps[2] == 2 and comps[0] == 1
    assert not maps.contiguous_rfs(split, (H, W))


def test_contiguity_uses_four_connectivity():
    S = np.zeros((2, 4))
    S[0] = [1, 0, 0, 1]                  # diagonal pixels only: two 4-connected pieces
    S[1] = [0, 1, 1, 0]
    assert maps.rf_components(S, (2, 2)) == {0: 2, 1: 2}


def test_rf_centroids_are_weighted_pixel_coordinates():
    S = bands_S(3)
    c = maps.rf_centroids(S, (H, W))
    np.testing.assert_allclose(c, [[7.0, 2.0], [7.0, 7.0], [7.0, 12.0]])
    S2 = np.vstack([S, np.zeros(H * W)])
    assert np.all(np.isnan(maps.rf_centroids(S2, (H, W))[3]))


def test_rf_overlap_map_has_the_map_shape_and_is_black_where_uncovered():
    S = bands_S(3) * 0.7
    S[:, 0] = 0.0
    img = maps.rf_overlap_map(S, (H, W), scale=4)
    assert img.shape == (H * 4, W * 4, 3) and img.dtype == np.uint8
    assert img[2, 2].tolist() == [0, 0, 0]


def test_flow_map_links_are_exactly_the_entries_above_threshold():
    S = grid_S()
    P = shift_right_P() * 0.9
    P[4, 0] = 0.2                         # below threshold
    P[5, 5] = 0.8                         # self-link
    links = maps.flow_links(S, P, threshold=0.25)
    got = {(t, r) for t, r, _ in links}
    want = {(t, r) for r, t in zip(*np.nonzero(P > 0.25)) if r != t}
    assert got == want and len(got) == 6
    assert [w for *_, w in links] == sorted(w for *_, w in links)
    with_self = maps.flow_links(S, P, threshold=0.25, include_self=True)
    assert (5, 5, 0.8) in with_self


def test_flow_map_with_all_entries_below_threshold_draws_no_arrow():
    S = grid_S()
    P = np.full((9, 9), 0.2)
    assert maps.flow_links(S, P, threshold=0.25) == []
    img = maps.flow_map(S, P, (H, W), threshold=0.25, scale=16)
    empty = maps.flow_map(S, np.zeros((9, 9)), (H, W), threshold=0.25, scale=16)
    assert np.array_equal(img, empty)
    drawn = maps.flow_map(S, shift_right_P(), (H, W), threshold=0.25, scale=16)
    assert drawn.shape == (H * 16, W * 16, 3)
    assert not np.array_equal(drawn, empty)


def test_flow_links_skip_empty_rfs():
    S = grid_S()
    S[8] = 0.0
    links = maps.flow_links(S, shift_right_P(), threshold=0.25)
    assert all(8 not in (t, r) for t, r, _ in links)


def test_flow_map_raises_on_predictor_of_wrong_shape():
    with pytest.raises(ValueError, match=r'flow_map \(Pq\): expected shape \(9, 9\)'):
        maps.flow_map(grid_S(), np.zeros((8, 8)), (H, W))


def test_rf_map_raises_on_retina_shape_mismatch():
    with pytest.raises(ValueError, match=r'rf_map \(S\): expected 224 columns'):
        maps.rf_map(bands_S(), (14, 16))


def xy_M():
    """9 MFs tiling a 9x9 action grid in 3x3 blocks."""
    a = np.arange(81)
    r, c = np.divmod(a, 9)
    M = np.zeros((81, 9))
    M[a, (r // 3) * 3 + c // 3] = 1.0
    return M


def test_mf_map_on_a_grid_shows_each_movement_field():
    img = maps.mf_map(xy_M(), grid_shape=(9, 9), scale=10)
    assert img.shape == (90, 90, 3)
    colours = {tuple(c) for c in block_centre_colours(img, 10)}
    assert colours == {tuple(c) for c in maps.categorical_palette(9)}


def test_mf_map_without_grid_lays_out_actions_in_id_order():
    M = xy_M()[:95 % 81]                  # 14 actions, no geometry
    assert maps.mf_layout(14, None) == (4, 4)
    img = maps.mf_map(M, grid_shape=None, scale=10)
    assert img.shape == (40, 40, 3)
    cells = block_centre_colours(img, 10)
    pal = maps.categorical_palette(9)
    labels = maps.mf_argmax_labels(M)
    for a in range(14):
        assert tuple(cells[a]) == tuple(pal[labels[a]])
    assert tuple(cells[15]) == tuple(maps.BACKGROUND)


def test_mf_map_raises_when_grid_does_not_hold_the_actions():
    with pytest.raises(ValueError, match=r'grid_shape.*does not hold 80 actions'):
        maps.mf_map(xy_M()[:80], grid_shape=(9, 9))


def test_heat_maps_have_expected_shapes():
    P = shift_right_P()
    assert maps.predictor_matrix_image(P, scale=8).shape == (72, 72, 3)
    assert maps.predictor_matrix_image(np.zeros((9, 9)), scale=8).dtype == np.uint8
    err = np.linspace(0, 1, H * W)
    img = maps.rmse_map_image(err, (H, W), scale=4)
    assert img.shape == (60, 60, 3)
    assert not np.array_equal(img[0, 0], img[-1, -1])
    with pytest.raises(ValueError, match=r'rmse_map_image \(per_pixel_rmse\)'):
        maps.rmse_map_image(err[:-1], (H, W))


def test_encode_png_round_trips_rgb():
    img = maps.rf_map(grid_S(), (H, W), scale=4)
    data = maps.encode_png(img)
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    back = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]
    assert np.array_equal(back, img)
    with pytest.raises(ValueError, match=r'encode_png \(rgb\)'):
        maps.encode_png(img.astype(np.float32))
