# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Movement-field maps over the motion axes of a MotionQuantiser (dx/dy grids per dz/dyaw bin)."""

import numpy as np
import pytest

from snet_ros.io.quantiser import MotionQuantiser
from snet_ros.nodes._mf_layout import QuantiserLayout
from snet_ros.viz import maps


def _quantiser(n_bins=(3, 3, 2, 1), n=400, seed=0):
    """Return a quantiser fitted on moves with ``n_bins`` distinct values per axis."""
    rng = np.random.default_rng(seed)
    levels = [np.linspace(-1, 1, k) if k > 1 else np.zeros(1) for k in n_bins]
    moves = np.stack([rng.choice(v, n) for v in levels], axis=1)
    q = MotionQuantiser(n_bins=list(n_bins), random_state=0).fit(moves)
    assert q.n_bins_.tolist() == list(n_bins)
    return q


def _field_per_dx_bin(table, n_motors=3):
    """One-hot movement fields: action q belongs to field ``dx bin of q``."""
    M = np.zeros((len(table), n_motors))
    M[np.arange(len(table)), table[:, 0] % n_motors] = 1.0
    return M


def test_cells_put_dx_across_dy_down_and_one_panel_per_dz_and_dyaw_bin():
    table = np.array([[2, 0, 1, 0], [0, 1, 0, 0], [1, 2, 1, 0]])
    cells = maps.mf_axes_cells(table, [3, 3, 2, 1])
    np.testing.assert_array_equal(cells, [[1, 0, 0, 2], [0, 0, 1, 0], [1, 0, 2, 1]])
    # fewer than 4 axes: the missing ones have one bin
    np.testing.assert_array_equal(maps.mf_axes_cells([[1, 2]], [2, 3]), [[0, 0, 2, 1]])


def test_each_action_is_drawn_in_its_cell_in_its_fields_colour():
    q = _quantiser()
    table = q.coder_.table_
    M = _field_per_dx_bin(table)
    scale = 10
    img = maps.mf_axes_map(M, table, q.n_bins_, scale=scale)
    gap = scale // 2
    # 2 dz panels of 3 x 3 cells stacked, 1 dyaw panel across
    assert img.shape == (2 * 3 * scale + gap, 3 * scale, 3)
    palette = maps.categorical_palette(3)
    for action, (pz, pw, row, col) in enumerate(maps.mf_axes_cells(table, q.n_bins_)):
        y = pz * (3 * scale + gap) + row * scale + scale // 2
        x = pw * (3 * scale + gap) + col * scale + scale // 2
        assert tuple(img[y, x]) == tuple(palette[table[action, 0] % 3]), action
    # the white gap separates the dz panels
    assert np.all(img[3 * scale:3 * scale + gap] == 255)


def test_bin_combinations_without_an_action_are_background():
    table = np.array([[0, 0], [1, 1]])                # (0, 1) and (1, 0) never seen
    img = maps.mf_axes_map(np.eye(2), table, [2, 2], scale=8)
    assert tuple(img[4, 12]) == maps.BACKGROUND       # row 0 (dy bin 0), col 1 (dx bin 1)
    assert tuple(img[12, 4]) == maps.BACKGROUND
    assert tuple(img[4, 4]) != maps.BACKGROUND


def test_a_model_with_fewer_actions_than_the_table_leaves_the_new_ids_empty():
    q = _quantiser()
    table = q.coder_.table_
    M = _field_per_dx_bin(table)[:5]
    img = maps.mf_axes_map(M, table, q.n_bins_, scale=8)
    pz, pw, row, col = maps.mf_axes_cells(table, q.n_bins_)[7]
    y, x = pz * (3 * 8 + 4) + row * 8 + 4, pw * (3 * 8 + 4) + col * 8 + 4
    assert tuple(img[y, x]) == maps.BACKGROUND


def test_mf_map_of_moves_falls_back_to_id_order_when_the_table_does_not_cover_the_model():
    q = _quantiser()
    table = q.coder_.table_
    M = _field_per_dx_bin(np.vstack([table, table[:2]]))      # 2 ids the table does not know
    np.testing.assert_array_equal(maps.mf_map_of_moves(M, table, q.n_bins_, scale=8),
                                  maps.mf_map(M, grid_shape=None, scale=8))
    np.testing.assert_array_equal(maps.mf_map_of_moves(M, scale=8),
                                  maps.mf_map(M, grid_shape=None, scale=8))
    covered = _field_per_dx_bin(table)
    np.testing.assert_array_equal(maps.mf_map_of_moves(covered, table, q.n_bins_, scale=8),
                                  maps.mf_axes_map(covered, table, q.n_bins_, scale=8))


@pytest.mark.parametrize('table, n_bins, match', [
    (np.zeros((3, 5), dtype=int), [1] * 5, 'k = len'),
    (np.array([[0, 3]]), [2, 3], r'\[0, n_bins\)'),
    (np.array([[0, 0]]), [0, 3], 'positive bin counts'),
])
def test_bad_tables_are_refused_with_a_reason(table, n_bins, match):
    with pytest.raises(ValueError, match=match):
        maps.mf_axes_cells(table, n_bins)


def test_too_many_actions_for_the_table_is_refused():
    with pytest.raises(ValueError, match='bins for only 2'):
        maps.mf_axes_map(np.eye(3), [[0], [1]], [2])


def test_the_learner_reads_the_collectors_quantiser_file_and_follows_its_updates(tmp_path):
    path = tmp_path / 'quantiser.npz'
    layout = QuantiserLayout(str(path))
    levels = [np.linspace(-1, 1, 3), np.linspace(-1, 1, 3), np.array([-1.0, 1.0]), np.zeros(1)]
    grid = np.stack(np.meshgrid(*levels, indexing='ij'), axis=-1).reshape(-1, 4)
    q = MotionQuantiser(n_bins=[3, 3, 2, 1]).fit(grid[:-1])     # all but (1, 1, 1, 0)
    assert q.n_actions_ == 17
    M = _field_per_dx_bin(q.coder_.table_)
    # no file yet: id order
    np.testing.assert_array_equal(layout.mf_map(M), maps.mf_map(M, grid_shape=None))
    q.save(path)
    np.testing.assert_array_equal(layout.mf_map(M),
                                  maps.mf_axes_map(M, q.coder_.table_, q.n_bins_))
    # the collector adds an id and rewrites the file: the layout follows
    q.coder_.unknown = 'new'
    q.encode(np.array([[1.0, 1.0, 1.0, 0.0]]))        # the one combination not seen in fit
    assert q.n_actions_ == 18
    q.save(path)
    bigger = _field_per_dx_bin(q.coder_.table_)
    np.testing.assert_array_equal(layout.mf_map(bigger),
                                  maps.mf_axes_map(bigger, q.coder_.table_, q.n_bins_))
    assert QuantiserLayout('').bins() is None
