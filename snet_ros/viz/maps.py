# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Cheap maps of a fitted SNet as uint8 RGB arrays (numpy + OpenCV only).

These are what the learner node publishes as ``sensor_msgs/Image`` (``rgb8``), so every function
here takes plain arrays, returns an ``(H, W, 3)`` uint8 RGB array and costs a few milliseconds.

Conventions
-----------
- ``S`` : ndarray of shape (n_sensors, Ns), nonnegative; row ``k`` is receptive field (RF) ``k``
  over a retina of shape ``(h, w)`` with ``Ns = h * w`` flattened row-major.
- ``M`` : ndarray of shape (n_actions, n_motors), nonnegative; column ``j`` is movement field (MF)
  ``j`` over the action ids.
- ``Pq`` : ndarray of shape (n_sensors, n_sensors), the predictor of one action,
  ``Pq = sum_j M[q, j] P_j``; ``o1 = Pq @ S @ i0``, so ``Pq[r, t]`` is the weight from the
  transmitter RF ``t`` (input code) to the receiver RF ``r`` (output code).
- The colour of RF / MF ``k`` is ``categorical_palette(n)[k]`` with ``n`` the number of rows of
  ``S`` (columns of ``M``), so one field keeps its colour across all maps of one model.
- Argmax ties go to the lowest field id (``numpy.argmax``); pixels / actions where every field is
  zero get label ``-1`` and the background colour :data:`BACKGROUND`.
- Pixel coordinates are ``(row, col)`` of the retina, with the centre of pixel ``(y, x)`` drawn at
  image position ``((x + 0.5) * scale, (y + 0.5) * scale)``.
"""

import cv2
import numpy as np
from scipy import ndimage

__all__ = [
    'BACKGROUND', 'categorical_palette', 'rf_argmax_labels', 'used_rfs', 'rf_centroids',
    'rf_components', 'contiguous_rfs', 'rf_map', 'rf_overlap_map', 'mf_argmax_labels',
    'mf_layout', 'mf_map', 'mf_axes_cells', 'mf_axes_map', 'mf_map_of_moves', 'flow_links',
    'flow_map',
    'predictor_matrix_image',
    'rmse_map_image', 'encode_png',
]

#: Colour of pixels / actions that no field covers (all weights zero), and of empty layout cells.
BACKGROUND = (230, 230, 230)
_GRID = (255, 255, 255)     # thin lines between pixel blocks of one field
_BOUNDARY = (0, 0, 0)       # lines between different fields

# Kelly-like hand-picked colours, ordered so that the first few are maximally distinct; no greys,
# so that no field can be mistaken for the background or the grid.
_BASE_PALETTE = np.array([
    (230, 25, 75), (60, 180, 75), (0, 130, 200), (255, 225, 25), (245, 130, 48),
    (145, 30, 180), (70, 240, 240), (240, 50, 230), (170, 110, 40), (0, 0, 128),
    (210, 245, 60), (128, 0, 0), (0, 128, 128), (250, 190, 212), (170, 255, 195),
    (128, 128, 0), (255, 215, 180), (220, 190, 255), (255, 250, 200), (100, 60, 0),
], dtype=np.uint8)


def categorical_palette(n):
    """Return ``n`` well-separated RGB colours, deterministic.

    The first 20 are a fixed hand-picked list; further colours step the hue by the golden angle
    with alternating saturation / value, so all ``n`` colours are distinct for any practical
    ``n``.

    Parameters
    ----------
    n : int

    Returns
    -------
    palette : ndarray of shape (n, 3), uint8
    """
    n = int(n)
    if n < 0:
        msg = f'categorical_palette (n): expected a nonnegative int, got {n}'
        raise ValueError(msg)
    if n <= len(_BASE_PALETTE):
        return _BASE_PALETTE[:n].copy()
    extra = n - len(_BASE_PALETTE)
    k = np.arange(extra)
    hue = (k * 0.6180339887498949 + 0.07) % 1.0
    sat = np.where(k % 2 == 0, 0.85, 0.55)
    val = np.where((k // 2) % 2 == 0, 0.95, 0.7)
    hsv = np.stack([hue * 180.0, sat * 255.0, val * 255.0], axis=1)
    hsv = np.round(hsv).astype(np.uint8).reshape(1, -1, 3)
    rgb = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB).reshape(-1, 3)
    return np.concatenate([_BASE_PALETTE, rgb], axis=0)


def _check_fields(S, retina_shape, caller, name='S'):
    S = np.asarray(S, dtype=np.float64)
    if S.ndim != 2:
        msg = f'{caller} ({name}): expected a 2-D array (n_fields, n_points), got shape {S.shape}'
        raise ValueError(msg)
    if not np.all(np.isfinite(S)):
        msg = f'{caller} ({name}): contains NaN or inf'
        raise ValueError(msg)
    if retina_shape is not None:
        h, w = _check_shape(retina_shape, caller)
        if S.shape[1] != h * w:
            msg = (f'{caller} ({name}): expected {h * w} columns for retina_shape {(h, w)}, '
                   f'got shape {S.shape}')
            raise ValueError(msg)
    return S


def _check_shape(shape, caller, name='retina_shape'):
    try:
        h, w = (int(v) for v in shape)
    except (TypeError, ValueError):
        msg = f'{caller} ({name}): expected (h, w), got {shape!r}'
        raise ValueError(msg) from None
    if h < 1 or w < 1:
        msg = f'{caller} ({name}): expected positive sizes, got {(h, w)}'
        raise ValueError(msg)
    return h, w


def _argmax_labels(F):
    """Argmax over axis 0 of ``F`` (n_fields, n_points); -1 where the column is all <= 0."""
    if F.shape[0] == 0:
        return np.full(F.shape[1], -1, dtype=np.int64)
    labels = np.argmax(F, axis=0).astype(np.int64)
    labels[F.max(axis=0) <= 0.0] = -1
    return labels


def rf_argmax_labels(S, retina_shape):
    """Label of the strongest RF at each retina pixel.

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    retina_shape : tuple (h, w), ``h * w == Ns``

    Returns
    -------
    labels : ndarray of shape (h, w), int64
        ``argmax_k S[k, p]`` (ties to the lowest ``k``), ``-1`` where every RF is zero.
    """
    S = _check_fields(S, retina_shape, 'rf_argmax_labels')
    return _argmax_labels(S).reshape(_check_shape(retina_shape, 'rf_argmax_labels'))


def used_rfs(S, rtol=1e-3):
    """Ids of the non-empty RFs: rows whose peak weight exceeds ``rtol * S.max()``.

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    rtol : float, default=1e-3

    Returns
    -------
    ids : ndarray of shape (n_used,), int64, sorted
    """
    S = _check_fields(S, None, 'used_rfs')
    if S.size == 0:
        return np.zeros(0, dtype=np.int64)
    peak = S.max(axis=1)
    top = float(peak.max())
    if top <= 0.0:
        return np.zeros(0, dtype=np.int64)
    return np.flatnonzero(peak > rtol * top).astype(np.int64)


def rf_centroids(S, retina_shape):
    """Weighted centroid of each RF in pixel coordinates.

    ``c_k = sum_p S[k, p] * (y_p, x_p) / sum_p S[k, p]``, with ``(y_p, x_p)`` the (row, col) of
    pixel ``p``.

    Returns
    -------
    centroids : ndarray of shape (n_sensors, 2), float64
        ``(row, col)`` per RF; NaN for an RF whose weights are all zero.
    """
    S = _check_fields(S, retina_shape, 'rf_centroids')
    h, w = _check_shape(retina_shape, 'rf_centroids')
    ys, xs = np.divmod(np.arange(h * w), w)
    S = np.clip(S, 0.0, None)
    total = S.sum(axis=1)
    with np.errstate(invalid='ignore', divide='ignore'):
        cy = S @ ys / total
        cx = S @ xs / total
    out = np.stack([cy, cx], axis=1)
    out[total <= 0.0] = np.nan
    return out


def rf_components(S, retina_shape):
    """Count the 4-connected pieces of each RF's argmax region.

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    retina_shape : tuple (h, w)

    Returns
    -------
    components : dict of int -> int
        For every label that wins at least one pixel of :func:`rf_argmax_labels`, the number of
        4-connected components of its region. An RF that wins no pixel is absent.
    """
    labels = rf_argmax_labels(S, retina_shape)
    out = {}
    for k in np.unique(labels):
        if k < 0:
            continue
        _, n = ndimage.label(labels == k)   # default structure = 4-connectivity in 2-D
        out[int(k)] = int(n)
    return out


def contiguous_rfs(S, retina_shape):
    """Return True when every RF's argmax region is a single 4-connected piece."""
    return all(n == 1 for n in rf_components(S, retina_shape).values())


def _paint_labels(labels, palette, scale, grid=True, boundaries=True, lighten=0.0):
    """Upscale a (h, w) label image to RGB blocks with grid and field boundaries."""
    h, w = labels.shape
    lut = np.concatenate([palette, np.array([BACKGROUND, _BOUNDARY], dtype=np.uint8)], axis=0)
    if lighten:
        lut = np.round(lut * (1.0 - lighten) + 255.0 * lighten).astype(np.uint8)
    boundary = lut[-1].copy()
    lut = lut[:-1]
    small = lut[np.where(labels < 0, len(palette), labels)]
    img = np.repeat(np.repeat(small, scale, axis=0), scale, axis=1)
    if scale >= 4 and grid:
        img[::scale, :] = _GRID
        img[:, ::scale] = _GRID
    if scale >= 4 and boundaries:
        lw = 1 if scale < 12 else 2
        vedge = np.repeat(labels[:, 1:] != labels[:, :-1], scale, axis=0)   # (H, w-1)
        cols = np.arange(1, w) * scale
        hedge = np.repeat(labels[1:, :] != labels[:-1, :], scale, axis=1)   # (h-1, W)
        rows = np.arange(1, h) * scale
        for off in range(-(lw // 2), lw - lw // 2):
            sub = img[:, cols + off]
            sub[vedge] = boundary
            img[:, cols + off] = sub
            sub = img[rows + off, :]
            sub[hedge] = boundary
            img[rows + off, :] = sub
    return np.ascontiguousarray(img)


def _check_scale(scale, caller):
    scale = int(scale)
    if scale < 1:
        msg = f'{caller} (scale): expected a positive int, got {scale}'
        raise ValueError(msg)
    return scale


def rf_map(S, retina_shape, scale=16, grid=True, boundaries=True):
    """Argmax colour map of the receptive fields (Fig. 6).

    Each retina pixel becomes a ``scale x scale`` block in the colour of its strongest RF
    (``categorical_palette(n_sensors)[k]``), :data:`BACKGROUND` where no RF covers it. Thin white
    grid lines separate the pixel blocks and black lines separate different fields (only drawn for
    ``scale >= 4``).

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    retina_shape : tuple (h, w)
    scale : int, default=16
    grid, boundaries : bool, default=True

    Returns
    -------
    rgb : ndarray of shape (h * scale, w * scale, 3), uint8
    """
    scale = _check_scale(scale, 'rf_map')
    S = _check_fields(S, retina_shape, 'rf_map')
    labels = _argmax_labels(S).reshape(_check_shape(retina_shape, 'rf_map'))
    return _paint_labels(labels, categorical_palette(S.shape[0]), scale, grid, boundaries)


def rf_overlap_map(S, retina_shape, scale=16, grid=True):
    """Colour blend of overlapping receptive fields.

    Each RF is normalised by its own peak, ``W[k, p] = S[k, p] / max_p S[k, p]``. The hue at
    pixel ``p`` is the ``W[:, p]``-weighted mean of the RF colours and its brightness is
    ``sqrt(T_p / max T)`` with ``T_p = sum_k S[k, p]`` the total weight (black = not covered;
    the square root keeps weakly covered pixels readable). Where a single RF dominates the colour
    is pure; a muddy mix shows overlap.

    Returns
    -------
    rgb : ndarray of shape (h * scale, w * scale, 3), uint8
    """
    scale = _check_scale(scale, 'rf_overlap_map')
    S = np.clip(_check_fields(S, retina_shape, 'rf_overlap_map'), 0.0, None)
    h, w = _check_shape(retina_shape, 'rf_overlap_map')
    pal = categorical_palette(S.shape[0]).astype(np.float64)
    peak = S.max(axis=1, keepdims=True)
    W = np.divide(S, peak, out=np.zeros_like(S), where=peak > 0)
    wsum = W.sum(axis=0)
    mix = np.divide(W.T @ pal, wsum[:, None], out=np.zeros((S.shape[1], 3)),
                    where=wsum[:, None] > 0)
    total = S.sum(axis=0)
    tmax = float(total.max()) if total.size else 0.0
    bright = np.sqrt(total / tmax) if tmax > 0 else total
    small = np.clip(np.round(mix * bright[:, None]), 0, 255).astype(np.uint8).reshape(h, w, 3)
    img = np.repeat(np.repeat(small, scale, axis=0), scale, axis=1)
    if scale >= 4 and grid:
        img[::scale, :] = (60, 60, 60)
        img[:, ::scale] = (60, 60, 60)
    return np.ascontiguousarray(img)


def mf_argmax_labels(M):
    """Movement field of each action: ``argmax_j M[q, j]``, ``-1`` where the row is all zero.

    Parameters
    ----------
    M : ndarray of shape (n_actions, n_motors)

    Returns
    -------
    labels : ndarray of shape (n_actions,), int64
    """
    M = _check_fields(M, None, 'mf_argmax_labels', name='M')
    return _argmax_labels(M.T)


def mf_layout(n_actions, grid_shape=(9, 9)):
    """Grid shape used by :func:`mf_map` for ``n_actions`` actions.

    With ``grid_shape=(rows, cols)`` action id ``a`` sits at cell ``(a // cols, a % cols)``
    (row-major; for ActXY rows are ``dy`` and columns ``dx``, for ActRZ rows are zooms and
    columns rotations, the transpose of Fig. 7), and ``rows * cols`` must equal ``n_actions``.
    With ``grid_shape=None`` (action ids without a known geometry; quantised drone moves have
    :func:`mf_axes_map`) the actions are laid out in id order, row-major, in
    ``cols = ceil(sqrt(n))`` columns and ``ceil(n / cols)`` rows; surplus cells at the end are
    background.

    Returns
    -------
    (rows, cols) : tuple of int
    """
    n = int(n_actions)
    if grid_shape is None:
        cols = max(1, int(np.ceil(np.sqrt(n))))
        return max(1, int(np.ceil(n / cols))), cols
    rows, cols = _check_shape(grid_shape, 'mf_layout', name='grid_shape')
    if rows * cols != n:
        msg = f'mf_layout (grid_shape): {(rows, cols)} does not hold {n} actions'
        raise ValueError(msg)
    return rows, cols


def mf_map(M, grid_shape=(9, 9), scale=None):
    """Argmax colour map of the movement fields over the action grid (Fig. 7).

    Parameters
    ----------
    M : ndarray of shape (n_actions, n_motors)
    grid_shape : tuple (rows, cols) or None, default=(9, 9)
        See :func:`mf_layout`. With ``None`` field boundaries are not drawn (neighbouring ids
        are not neighbouring actions), only the cell grid.
    scale : int, optional
        Pixels per action cell; default so that the longer side is about 288 px (32 for 9x9).

    Returns
    -------
    rgb : ndarray of shape (rows * scale, cols * scale, 3), uint8
    """
    M = _check_fields(M, None, 'mf_map', name='M')
    rows, cols = mf_layout(M.shape[0], grid_shape)
    if scale is None:
        scale = max(8, 288 // max(rows, cols))
    scale = _check_scale(scale, 'mf_map')
    labels = np.full(rows * cols, -1, dtype=np.int64)
    labels[:M.shape[0]] = _argmax_labels(M.T)
    return _paint_labels(labels.reshape(rows, cols), categorical_palette(M.shape[1]), scale,
                         grid=True, boundaries=grid_shape is not None)


def _check_table(table, n_bins, caller):
    table = np.asarray(table)
    n_bins = np.asarray(n_bins, dtype=np.int64).reshape(-1)
    if table.ndim != 2 or table.shape[1] != n_bins.size or not 1 <= n_bins.size <= 4:
        msg = (f'{caller} (table): expected bins of shape (n_actions, k) with k = len(n_bins) '
               f'in 1..4, got {table.shape} and {n_bins.size} axes')
        raise ValueError(msg)
    if np.any(n_bins < 1):
        msg = f'{caller} (n_bins): expected positive bin counts, got {n_bins.tolist()}'
        raise ValueError(msg)
    table = table.astype(np.int64)
    if table.size and (table.min() < 0 or np.any(table >= n_bins[None, :])):
        msg = f'{caller} (table): bin indices must be in [0, n_bins) per axis'
        raise ValueError(msg)
    pad = 4 - n_bins.size       # missing axes have one bin
    return (np.pad(table, ((0, 0), (0, pad))),
            np.concatenate([n_bins, np.ones(pad, dtype=np.int64)]))


def mf_axes_cells(table, n_bins):
    """Cell of each action in the motion-axes layout of :func:`mf_axes_map`.

    Parameters
    ----------
    table : array-like of int of shape (n_actions, k), k <= 4
        Bin of each action on each motion axis ``(dx, dy, dz, dyaw)`` (a
        :class:`~snet_ros.io.quantiser.MotionQuantiser`'s ``coder_.table_``); the ids are the
        row numbers.
    n_bins : array-like of int of shape (k,)
        Bins per axis (``n_bins_``).

    Returns
    -------
    cells : ndarray of int64 of shape (n_actions, 4)
        ``(panel_row, panel_col, row, col) = (dz bin, dyaw bin, dy bin, dx bin)``.
    """
    table, _ = _check_table(table, n_bins, 'mf_axes_cells')
    return table[:, [2, 3, 1, 0]].copy()


def mf_axes_map(M, table, n_bins, scale=None):
    """Movement fields laid out over the motion axes (Fig. 7 for drone actions).

    Each panel is a ``dy x dx`` grid of bins (row ``b`` = bin ``b`` of ``dy``, column = bin of
    ``dx``, bins in increasing order of their centre), like Fig. 7's ExpXY grid; there is one
    panel per ``(dz, dyaw)`` bin pair, panels down by ``dz`` bin and across by ``dyaw`` bin,
    separated by white gaps. A cell holds the argmax colour of its action's movement field;
    bin combinations without an action id (never seen) and ids the model does not know yet are
    :data:`BACKGROUND`. Field boundaries are drawn, since neighbouring cells are neighbouring
    moves.

    Parameters
    ----------
    M : ndarray of shape (n_actions, n_motors)
        ``n_actions <= len(table)``.
    table, n_bins
        See :func:`mf_axes_cells`.
    scale : int, optional
        Pixels per cell; default so that the longer side is about 288 px (at least 8).

    Returns
    -------
    rgb : ndarray of shape (H, W, 3), uint8
        ``H = nz * ny * scale + (nz - 1) * gap`` and ``W = nyaw * nx * scale + (nyaw - 1) *
        gap`` with ``gap = max(2, scale // 2)`` and ``(nx, ny, nz, nyaw) = n_bins``.
    """
    M = _check_fields(M, None, 'mf_axes_map', name='M')
    table, n_bins = _check_table(table, n_bins, 'mf_axes_map')
    if M.shape[0] > table.shape[0]:
        msg = (f'mf_axes_map (M): {M.shape[0]} actions, but the table has bins for only '
               f'{table.shape[0]}')
        raise ValueError(msg)
    nx, ny, nz, nyaw = (int(v) for v in n_bins)
    if scale is None:
        scale = max(8, 288 // max(nz * ny, nyaw * nx))
    scale = _check_scale(scale, 'mf_axes_map')
    gap = max(2, scale // 2)
    labels = np.full((nz, nyaw, ny, nx), -1, dtype=np.int64)
    cells = table[:M.shape[0]][:, [2, 3, 1, 0]]
    labels[tuple(cells.T)] = _argmax_labels(M.T)
    palette = categorical_palette(M.shape[1])
    ph, pw = ny * scale, nx * scale
    img = np.full((nz * ph + (nz - 1) * gap, nyaw * pw + (nyaw - 1) * gap, 3), 255,
                  dtype=np.uint8)
    for iz in range(nz):
        for iw in range(nyaw):
            r0, c0 = iz * (ph + gap), iw * (pw + gap)
            img[r0:r0 + ph, c0:c0 + pw] = _paint_labels(labels[iz, iw], palette, scale,
                                                        grid=True, boundaries=True)
    return img


def mf_map_of_moves(M, table=None, n_bins=None, scale=None):
    """Movement-field map of quantised moves: over the motion axes when the bins are known.

    :func:`mf_axes_map` when ``table`` and ``n_bins`` are given (a
    :class:`~snet_ros.io.quantiser.MotionQuantiser`'s ``coder_.table_`` and ``n_bins_``), hold
    at most 4 axes and cover every action of ``M``; else :func:`mf_map` in id order (a model
    with more actions than the table knows, or no quantiser at all).

    Returns
    -------
    rgb : ndarray of shape (H, W, 3), uint8
    """
    M = _check_fields(M, None, 'mf_map_of_moves', name='M')
    if table is not None and n_bins is not None:
        table = np.asarray(table)
        if table.ndim == 2 and table.shape[1] <= 4 and M.shape[0] <= table.shape[0]:
            return mf_axes_map(M, table, n_bins, scale=scale)
    return mf_map(M, grid_shape=None, scale=scale)


def flow_links(S, Pq, threshold=0.25, include_self=False):
    """Links drawn by :func:`flow_map`: entries ``Pq[r, t] > threshold``.

    Thresholds are on the raw entries of ``Pq`` (the paper shows "links with weights over 0.25"
    and ``P``, ``M``, ``S`` carry the scale fixed by the norm constraints of Algorithm 1), so no
    normalisation is applied. Links touching an empty RF (all-zero row of ``S``, no centroid) are
    left out.

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    Pq : ndarray of shape (n_sensors, n_sensors)
    threshold : float, default=0.25
    include_self : bool, default=False
        Also return the self-links ``r == t``.

    Returns
    -------
    links : list of tuple (t, r, weight)
        Transmitter id, receiver id, ``Pq[r, t]``; sorted by increasing weight (the order in
        which they are drawn, so strong links end on top).
    """
    S = _check_fields(S, None, 'flow_links')
    Pq = _check_predictor(Pq, S.shape[0], 'flow_links')
    alive = S.max(axis=1) > 0.0 if S.size else np.zeros(S.shape[0], dtype=bool)
    mask = (Pq > threshold) & alive[:, None] & alive[None, :]
    if not include_self:
        np.fill_diagonal(mask, False)
    r, t = np.nonzero(mask)
    weights = Pq[r, t]
    order = np.argsort(weights, kind='stable')
    return [(int(t[i]), int(r[i]), float(weights[i])) for i in order]


def _check_predictor(Pq, n_sensors, caller):
    Pq = np.asarray(Pq, dtype=np.float64)
    if Pq.ndim != 2 or Pq.shape[0] != Pq.shape[1] or (
            n_sensors is not None and Pq.shape[0] != n_sensors):
        want = f'({n_sensors}, {n_sensors})' if n_sensors is not None else '(n, n)'
        msg = f'{caller} (Pq): expected shape {want}, got {Pq.shape}'
        raise ValueError(msg)
    if not np.all(np.isfinite(Pq)):
        msg = f'{caller} (Pq): contains NaN or inf'
        raise ValueError(msg)
    return Pq


def flow_map(S, Pq, retina_shape, threshold=0.25, scale=32, self_links=True, lighten=0.6):
    """Motion flow map of one action's predictor over the RF map (Figs. 8, 9).

    The RF map (:func:`rf_map`) blended towards white by ``lighten`` is the background; a black
    dot marks each RF centroid (:func:`rf_centroids`); an arrow goes from the centroid of the
    transmitter ``t`` to that of the receiver ``r`` for every link of :func:`flow_links`, i.e.
    every raw entry ``Pq[r, t] > threshold`` with ``r != t``. The grey level is proportional to
    the weight, darker = stronger: ``grey = 200 * (1 - w / max(Pq))``, so the largest entry of
    the matrix is black. Opposite links ``t -> r`` and ``r -> t`` are offset sideways so both
    stay visible. With ``self_links=True`` an entry ``Pq[t, t] > threshold`` (what stays in
    place) is drawn as a circle around the centroid in the same grey code.

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    Pq : ndarray of shape (n_sensors, n_sensors)
    retina_shape : tuple (h, w)
    threshold : float, default=0.25
    scale : int, default=32
    self_links : bool, default=True
    lighten : float in [0, 1], default=0.6

    Returns
    -------
    rgb : ndarray of shape (h * scale, w * scale, 3), uint8
    """
    scale = _check_scale(scale, 'flow_map')
    S = _check_fields(S, retina_shape, 'flow_map')
    Pq = _check_predictor(Pq, S.shape[0], 'flow_map')
    labels = _argmax_labels(S).reshape(_check_shape(retina_shape, 'flow_map'))
    img = _paint_labels(labels, categorical_palette(S.shape[0]), scale, grid=False,
                        boundaries=True, lighten=float(lighten))
    cent = rf_centroids(S, retina_shape)
    pts = (cent[:, ::-1] + 0.5) * scale           # (x, y) image coordinates
    wmax = float(Pq.max()) if Pq.size else 0.0
    shift = 8  # sub-pixel bits for cv2 drawing
    fx = 1 << shift

    def grey(wt):
        g = int(round(200.0 * (1.0 - wt / wmax))) if wmax > 0 else 0
        return (g, g, g)

    thick = max(1, scale // 12)
    for t, r, wt in flow_links(S, Pq, threshold, include_self=self_links):
        if t == r:
            c = tuple(int(round(v * fx)) for v in pts[t])
            cv2.circle(img, c, int(round(0.3 * scale * fx)), grey(wt), thick, cv2.LINE_AA, shift)
            continue
        p0, p1 = pts[t], pts[r]
        d = p1 - p0
        length = float(np.hypot(*d))
        if length < 1e-6:
            continue
        u = d / length
        off = np.array([-u[1], u[0]]) * max(2.0, 0.08 * scale)  # keep both of a pair visible
        gap = u * min(0.35 * scale, 0.2 * length)     # so chained arrows do not merge
        a = tuple(int(round(v * fx)) for v in p0 + off + gap)
        b = tuple(int(round(v * fx)) for v in p1 + off - gap)
        tip = min(0.35, 0.45 * scale / max(length - 2.0 * np.hypot(*gap), 1.0))
        cv2.arrowedLine(img, a, b, grey(wt), thick, cv2.LINE_AA, shift, tip)
    rad = max(2, scale // 10)
    for x, y in pts[np.all(np.isfinite(pts), axis=1)]:
        cv2.circle(img, (int(round(x)), int(round(y))), rad, (0, 0, 0), -1, cv2.LINE_AA)
    return img


def _heat(values, vmin, vmax, colormap):
    span = vmax - vmin
    norm = (values - vmin) / span if span > 0 else np.zeros_like(values)
    u8 = np.clip(np.round(norm * 255.0), 0, 255).astype(np.uint8)
    return cv2.cvtColor(cv2.applyColorMap(u8, colormap), cv2.COLOR_BGR2RGB)


def predictor_matrix_image(Pq, scale=24, vmin=0.0, vmax=None, colormap=cv2.COLORMAP_VIRIDIS):
    """Heat map of a predictor matrix: receiver ``r`` down the rows, transmitter ``t`` across.

    Parameters
    ----------
    Pq : ndarray of shape (n, n)
    scale : int, default=24
        Pixels per matrix entry; dark grid lines between entries for ``scale >= 4``.
    vmin : float, default=0.0
    vmax : float, optional
        Default ``max(Pq)`` (1.0 when that is not above ``vmin``).
    colormap : int, default=cv2.COLORMAP_VIRIDIS

    Returns
    -------
    rgb : ndarray of shape (n * scale, n * scale, 3), uint8
    """
    scale = _check_scale(scale, 'predictor_matrix_image')
    Pq = _check_predictor(Pq, None, 'predictor_matrix_image')
    if vmax is None:
        vmax = float(Pq.max()) if Pq.size and Pq.max() > vmin else vmin + 1.0
    small = _heat(Pq, float(vmin), float(vmax), colormap)
    img = np.repeat(np.repeat(small, scale, axis=0), scale, axis=1)
    if scale >= 4:
        img[::scale, :] = (40, 40, 40)
        img[:, ::scale] = (40, 40, 40)
    return np.ascontiguousarray(img)


def rmse_map_image(per_pixel_rmse, retina_shape, scale=16, vmin=0.0, vmax=None,
                   colormap=cv2.COLORMAP_VIRIDIS):
    """Heat map of the per-pixel RMSE over the retina (Figs. 5, 15).

    Parameters
    ----------
    per_pixel_rmse : ndarray of shape (Ns,) or (h, w)
    retina_shape : tuple (h, w)
    scale : int, default=16
    vmin : float, default=0.0
    vmax : float, optional
        Default the map's maximum; pass one value to compare several maps.

    Returns
    -------
    rgb : ndarray of shape (h * scale, w * scale, 3), uint8
    """
    scale = _check_scale(scale, 'rmse_map_image')
    h, w = _check_shape(retina_shape, 'rmse_map_image')
    err = np.asarray(per_pixel_rmse, dtype=np.float64)
    if err.size != h * w:
        msg = (f'rmse_map_image (per_pixel_rmse): expected {h * w} values for retina_shape '
               f'{(h, w)}, got shape {err.shape}')
        raise ValueError(msg)
    err = np.nan_to_num(err.reshape(h, w), nan=0.0)
    if vmax is None:
        vmax = float(err.max()) if err.max() > vmin else vmin + 1.0
    small = _heat(err, float(vmin), float(vmax), colormap)
    return np.ascontiguousarray(np.repeat(np.repeat(small, scale, axis=0), scale, axis=1))


def encode_png(rgb, compression=1):
    """Encode an ``(H, W, 3)`` uint8 RGB (or ``(H, W)`` gray) array as PNG bytes.

    ``compression`` is OpenCV's ``IMWRITE_PNG_COMPRESSION`` (0-9); 1 is fast and small enough
    for these flat-colour maps.
    """
    arr = np.asarray(rgb)
    if arr.dtype != np.uint8 or arr.ndim not in (2, 3) or (arr.ndim == 3 and arr.shape[2] != 3):
        msg = f'encode_png (rgb): expected uint8 (H, W, 3) or (H, W), got {arr.dtype} {arr.shape}'
        raise ValueError(msg)
    if arr.ndim == 3:
        arr = cv2.cvtColor(arr, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode('.png', arr, [cv2.IMWRITE_PNG_COMPRESSION, int(compression)])
    if not ok:
        msg = f'encode_png (rgb): OpenCV could not encode an array of shape {arr.shape}'
        raise ValueError(msg)
    return buf.tobytes()
