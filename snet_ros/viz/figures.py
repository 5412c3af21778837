# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The paper's figures (Figs. 4-10, 13-15) with matplotlib, over plain arrays.

matplotlib is imported inside the functions, so importing this module (or :mod:`snet_ros.viz`)
costs nothing for the learner node. Figures are built as :class:`matplotlib.figure.Figure` objects
rendered by the Agg canvas, never through ``pyplot``: no global backend switch, no figure manager
to leak, safe in threads and headless processes.

Every ``*_figure`` function returns a Figure; pass ``ax=`` to draw into an existing axes instead
(the function then returns ``ax.figure``), e.g. to compose the three panels of Fig. 8. Write a
figure with :func:`save_figure`. Array conventions are those of :mod:`snet_ros.viz.maps`.
"""

import io

import numpy as np

from snet_ros.core.persistence import write_bytes_atomic

from . import maps

__all__ = [
    'save_figure', 'figure_png_bytes', 'rf_map_figure', 'mf_map_figure', 'flow_map_figure',
    'predictor_matrix_figure', 'rmse_maps_figure', 'rmse_boxplot_figure',
    'prediction_strip_figure', 'training_curves_figure', 'voronoi_segments',
    'init_final_figure', 'rf_size_eccentricity_figure', 'flight_path_figure',
]


def _new_figure(figsize):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize, layout='constrained')
    FigureCanvasAgg(fig)
    return fig


def _axes(ax, figsize):
    if ax is not None:
        return ax.figure, ax
    fig = _new_figure(figsize)
    return fig, fig.add_subplot(1, 1, 1)


def figure_png_bytes(fig, dpi=100):
    """Render ``fig`` to PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format='png', dpi=dpi)
    return buf.getvalue()


def save_figure(fig, path, dpi=100):
    """Write ``fig`` as a PNG to ``path`` atomically (temp file, fsync, rename).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or PathLike
    dpi : int, default=100
    """
    write_bytes_atomic(path, figure_png_bytes(fig, dpi=dpi))


def voronoi_segments(points, extent):
    """Voronoi edges of ``points`` as line segments, for splitting a map between centroids.

    Four far-away dummy points are added so every cell of a real point is finite; edges touching
    only dummy cells are dropped. Segments can reach past ``extent``: the axes clip them.

    Parameters
    ----------
    points : ndarray of shape (n, 2)
        ``(x, y)`` coordinates; rows with NaN are ignored.
    extent : tuple (x0, x1, y0, y1)
        The region shown, used to place the dummy points.

    Returns
    -------
    segments : ndarray of shape (n_segments, 2, 2)
    """
    from scipy.spatial import QhullError, Voronoi
    pts = np.asarray(points, dtype=np.float64)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    pts = np.unique(pts, axis=0)
    if len(pts) < 2:
        return np.zeros((0, 2, 2))
    x0, x1, y0, y1 = extent
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    far = 10.0 * max(abs(x1 - x0), abs(y1 - y0), 1.0)
    dummies = np.array([[cx - far, cy - far], [cx + far, cy - far],
                        [cx - far, cy + far], [cx + far, cy + far]])
    try:
        vor = Voronoi(np.vstack([pts, dummies]))
    except QhullError:
        return np.zeros((0, 2, 2))
    n = len(pts)
    segs = []
    for (p, q), rv in zip(vor.ridge_points, vor.ridge_vertices):
        if -1 in rv or (p >= n and q >= n):
            continue
        segs.append(vor.vertices[rv])
    return np.array(segs).reshape(-1, 2, 2)


def _label_boundaries(labels):
    """Segments between cells of different labels, in imshow pixel coordinates."""
    h, w = labels.shape
    segs = []
    ys, xs = np.nonzero(labels[:, 1:] != labels[:, :-1])
    for y, x in zip(ys, xs):
        segs.append(((x + 0.5, y - 0.5), (x + 0.5, y + 0.5)))
    ys, xs = np.nonzero(labels[1:, :] != labels[:-1, :])
    for y, x in zip(ys, xs):
        segs.append(((x - 0.5, y + 0.5), (x + 0.5, y + 0.5)))
    return segs


def _set_ticks(ax, axis, values, label):
    if values is None:
        return
    values = list(values)
    step = max(1, int(np.ceil(len(values) / 12)))
    idx = list(range(0, len(values), step))
    texts = [_fmt(values[i]) for i in idx]
    if axis == 'x':
        ax.set_xticks(idx, texts)
        if label:
            ax.set_xlabel(label)
    else:
        ax.set_yticks(idx, texts)
        if label:
            ax.set_ylabel(label)


def _fmt(v):
    if isinstance(v, str):
        return v
    v = float(v)
    return f'{v:g}' if abs(v) >= 1e-3 or v == 0 else f'{v:.1e}'


def _draw_rf_ids(ax, S, retina_shape):
    cent = maps.rf_centroids(S, retina_shape)
    for k, (cy, cx) in enumerate(cent):
        if np.isfinite(cy):
            ax.text(cx, cy, str(k), ha='center', va='center', fontsize=8,
                    bbox=dict(boxstyle='round,pad=0.15', fc='white', ec='none', alpha=0.7))


def _draw_voronoi(ax, S, retina_shape):
    from matplotlib.collections import LineCollection
    h, w = retina_shape
    cent = maps.rf_centroids(S, retina_shape)[:, ::-1]
    segs = voronoi_segments(cent, (-0.5, w - 0.5, -0.5, h - 0.5))
    ax.add_collection(LineCollection(segs, colors='k', linewidths=1.0, linestyles='--'))
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)


def rf_map_figure(S, retina_shape, voronoi=False, show_ids=True, title='Sensor receptive fields',
                  ax=None):
    """Argmax map of the receptive fields over pixel coordinates (Figs. 6, 11, 12, 15).

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    retina_shape : tuple (h, w)
    voronoi : bool, default=False
        Overlay the Voronoi split of the RF centroids (dashed), clipped to the retina (Fig. 8).
    show_ids : bool, default=True
        Write each RF id at its centroid.
    title : str
    ax : matplotlib Axes, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    h, w = maps._check_shape(retina_shape, 'rf_map_figure')
    img = maps.rf_map(S, (h, w), scale=1)
    fig, ax = _axes(ax, (4.2, 4.2 * h / w + 0.4))
    ax.imshow(img, interpolation='nearest')
    from matplotlib.collections import LineCollection
    labels = maps.rf_argmax_labels(S, (h, w))
    ax.add_collection(LineCollection(_label_boundaries(labels), colors='k', linewidths=1.2))
    if voronoi:
        _draw_voronoi(ax, S, (h, w))
    if show_ids:
        _draw_rf_ids(ax, S, (h, w))
    n_used = len(maps.used_rfs(S))
    ax.set_title(f'{title}\n({n_used} of {np.asarray(S).shape[0]} RFs used)', fontsize=10)
    ax.set_xlabel('pixel column')
    ax.set_ylabel('pixel row')
    return fig


def mf_map_figure(M, grid_shape=(9, 9), row_values=None, col_values=None, row_label=None,
                  col_label=None, action=None, title='Motor movement fields', ax=None):
    """Argmax map of the movement fields over the action grid (Figs. 7, 8 middle).

    Parameters
    ----------
    M : ndarray of shape (n_actions, n_motors)
    grid_shape : tuple (rows, cols) or None, default=(9, 9)
        Action ``a`` at cell ``(a // cols, a % cols)``; ``None`` for actions without geometry
        (see :func:`snet_ros.viz.maps.mf_layout`), then each cell shows its action id.
    row_values, col_values : sequence, optional
        The action parameter of each grid row / column used as tick labels, e.g.
        ``range(-4, 5)`` px for ActXY or the rotation angles (deg) and zoom factors for ActRZ.
    row_label, col_label : str, optional
        Axis labels, e.g. ``'dy (px)'`` and ``'dx (px)'``, or ``'rotation (deg)'`` and
        ``'zoom'``.
    action : int, optional
        Show the MF activations ``a = M[action, :]`` as grey shades (darker = more active,
        Fig. 8 middle) instead of colours, with the action's cell outlined in red.
    title : str
    ax : matplotlib Axes, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Rectangle
    M = np.asarray(M, dtype=np.float64)
    rows, cols = maps.mf_layout(M.shape[0], grid_shape)
    labels = np.full(rows * cols, -1, dtype=np.int64)
    labels[:M.shape[0]] = maps.mf_argmax_labels(M)
    labels = labels.reshape(rows, cols)
    fig, ax = _axes(ax, (4.4, 4.4 * rows / cols + 0.4))
    if action is None:
        ax.imshow(maps.mf_map(M, grid_shape, scale=1), interpolation='nearest')
    else:
        act = M[int(action)]
        amax = act.max() if act.max() > 0 else 1.0
        shade = np.where(labels >= 0, act[np.clip(labels, 0, None)] / amax, 0.0)
        ax.imshow(shade, cmap='Greys', vmin=0.0, vmax=1.0, interpolation='nearest')
        r, c = divmod(int(action), cols)
        ax.add_patch(Rectangle((c - 0.5, r - 0.5), 1, 1, fill=False, ec='red', lw=2))
    if grid_shape is not None:
        ax.add_collection(LineCollection(_label_boundaries(labels), colors='k', linewidths=1.2))
        _set_ticks(ax, 'y', row_values, row_label)
        _set_ticks(ax, 'x', col_values, col_label)
        if row_values is None:
            ax.set_ylabel(row_label or 'action grid row')
        if col_values is None:
            ax.set_xlabel(col_label or 'action grid column')
    else:
        fs = max(4, min(8, int(80 / max(rows, cols))))
        for a in range(M.shape[0]):
            r, c = divmod(a, cols)
            ax.text(c, r, str(a), ha='center', va='center', fontsize=fs)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel(f'{M.shape[0]} action ids, row-major in id order')
    sub = f'action {action}: MF activations' if action is not None else \
        f'{len(np.unique(labels[labels >= 0]))} of {M.shape[1]} MFs used'
    ax.set_title(f'{title}\n({sub})', fontsize=10)
    return fig


def flow_map_figure(S, Pq, retina_shape, threshold=0.25, action_name=None, voronoi=False,
                    action_vector=None, title=None, ax=None):
    """Motion flow map of one action's predictor over the RF map (Figs. 8 right, 9).

    Arrows go from transmitter to receiver RF centroid for each raw entry ``Pq[r, t] >
    threshold`` (``r != t``), darker = stronger; circles mark self-links above the threshold
    (see :func:`snet_ros.viz.maps.flow_map`).

    Parameters
    ----------
    S : ndarray of shape (n_sensors, Ns)
    Pq : ndarray of shape (n_sensors, n_sensors)
    retina_shape : tuple (h, w)
    threshold : float, default=0.25
    action_name : str, optional
        Named in the title, e.g. ``'u = (4, 4)'``.
    voronoi : bool, default=False
    action_vector : tuple (dx, dy), optional
        The action's image motion in pixels (x right, y down), drawn as a boxed arrow in the
        top-left corner as in Fig. 9, scaled so the longest of ``|dx|, |dy|`` fills the box.
    title : str, optional
        Overrides the default title.
    ax : matplotlib Axes, optional

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    h, w = maps._check_shape(retina_shape, 'flow_map_figure')
    scale = max(8, int(np.ceil(480 / max(h, w))))
    img = maps.flow_map(S, Pq, (h, w), threshold=threshold, scale=scale)
    n_links = len(maps.flow_links(S, Pq, threshold))
    fig, ax = _axes(ax, (4.6, 4.6 * h / w + 0.5))
    ax.imshow(img, extent=(-0.5, w - 0.5, h - 0.5, -0.5), interpolation='nearest')
    if voronoi:
        _draw_voronoi(ax, S, (h, w))
    if action_vector is not None:
        _draw_action_box(ax, action_vector)
    if title is None:
        name = f'action {action_name}' if action_name is not None else 'one action'
        title = f'Motion flow map, {name}\n({n_links} links with weight > {threshold:g})'
    ax.set_title(title, fontsize=10)
    ax.set_xlabel('pixel column')
    ax.set_ylabel('pixel row')
    return fig


def _draw_action_box(ax, vector):
    dx, dy = (float(v) for v in vector)
    box = ax.inset_axes([0.02, 0.78, 0.2, 0.2])
    box.set_xlim(-1, 1)
    box.set_ylim(1, -1)
    box.set_xticks([])
    box.set_yticks([])
    box.set_facecolor('white')
    norm = max(abs(dx), abs(dy))
    if norm > 0:
        box.annotate('', xy=(0.8 * dx / norm, 0.8 * dy / norm),
                     xytext=(-0.8 * dx / norm, -0.8 * dy / norm),
                     arrowprops=dict(arrowstyle='->', lw=2, color='k'))
    else:
        box.plot(0, 0, 'ko', ms=4)


def predictor_matrix_figure(Pq, title='Predictor $P^q$', vmax=None, ax=None):
    """Heat map of a predictor matrix with a colour bar (Fig. 8 left).

    Row ``r`` is the receiver RF (output code), column ``t`` the transmitter RF (input code).

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    Pq = maps._check_predictor(Pq, None, 'predictor_matrix_figure')
    fig, ax = _axes(ax, (4.6, 4.0))
    im = ax.imshow(Pq, cmap='viridis', vmin=0.0, vmax=vmax, interpolation='nearest')
    fig.colorbar(im, ax=ax, shrink=0.85, label='weight')
    n = Pq.shape[0]
    ticks = list(range(0, n, max(1, int(np.ceil(n / 16)))))
    ax.set_xticks(ticks)
    ax.set_yticks(ticks)
    ax.set_xlabel('transmitter RF t (input code)')
    ax.set_ylabel('receiver RF r (output code)')
    ax.set_title(title, fontsize=10)
    return fig


def rmse_maps_figure(per_pixel_by_model, retina_shape, vmax=None, title='RMSE per pixel'):
    """Per-pixel RMSE maps of several models side by side on one colour scale (Figs. 5, 15).

    Parameters
    ----------
    per_pixel_by_model : dict of str -> ndarray of shape (Ns,) or (h, w)
    retina_shape : tuple (h, w)
    vmax : float, optional
        Top of the shared scale; default the largest value over all maps.
    title : str

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    h, w = maps._check_shape(retina_shape, 'rmse_maps_figure')
    if not per_pixel_by_model:
        msg = 'rmse_maps_figure (per_pixel_by_model): expected at least one model'
        raise ValueError(msg)
    arrays = {}
    for name, err in per_pixel_by_model.items():
        err = np.asarray(err, dtype=np.float64)
        if err.size != h * w:
            msg = (f'rmse_maps_figure (per_pixel_by_model[{name!r}]): expected {h * w} values, '
                   f'got shape {err.shape}')
            raise ValueError(msg)
        arrays[name] = err.reshape(h, w)
    if vmax is None:
        vmax = max(float(np.nanmax(a)) for a in arrays.values())
    n = len(arrays)
    fig = _new_figure((3.2 * n + 0.8, 3.9))
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, (name, err) in zip(axes, arrays.items()):
        im = ax.imshow(err, cmap='viridis', vmin=0.0, vmax=vmax, interpolation='nearest')
        ax.set_title(f'{name}\nmean {np.nanmean(err):.4f}', fontsize=10)
        ax.set_xlabel('pixel column')
    axes[0].set_ylabel('pixel row')
    fig.colorbar(im, ax=list(axes), shrink=0.85, label='RMSE')
    fig.suptitle(title)
    return fig


def rmse_boxplot_figure(rmse_by_model, title='RMSE over runs', ylabel='test RMSE', ax=None):
    """Box plots of the RMSE over runs, one box per model (Fig. 4).

    Parameters
    ----------
    rmse_by_model : dict of str -> sequence of float
        One RMSE per run.

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    if not rmse_by_model:
        msg = 'rmse_boxplot_figure (rmse_by_model): expected at least one model'
        raise ValueError(msg)
    names = list(rmse_by_model)
    data = [np.asarray(rmse_by_model[k], dtype=np.float64).ravel() for k in names]
    fig, ax = _axes(ax, (1.2 * len(names) + 2.0, 3.6))
    ax.boxplot(data, tick_labels=names)
    for i, d in enumerate(data, start=1):
        ax.plot(np.full(len(d), i), d, '.', color='0.4', alpha=0.6, ms=4)
    ax.set_ylabel(ylabel)
    ax.set_title(f'{title} (n = {", ".join(str(len(d)) for d in data)})', fontsize=10)
    ax.grid(axis='y', alpha=0.3)
    return fig


def prediction_strip_figure(I0, I1, predictions, retina_shape, row_labels=None,
                            title='Actual and predicted images'):
    """Rows of ``i0, i1`` and each model's prediction ``i1'`` (Figs. 10, 14).

    Parameters
    ----------
    I0, I1 : ndarray of shape (n, Ns)
        A few triplets (one row each in the figure).
    predictions : dict of str -> ndarray of shape (n, Ns)
        E.g. ``{'SNet': ..., 'NNet': ...}``.
    retina_shape : tuple (h, w)
    row_labels : sequence of str, optional
        E.g. the action of each triplet, ``'u = (4, -4)'``.
    title : str

    Returns
    -------
    fig : matplotlib.figure.Figure
        Gray images on a fixed 0..1 scale; each prediction titled with its RMSE.
    """
    h, w = maps._check_shape(retina_shape, 'prediction_strip_figure')
    I0 = np.atleast_2d(np.asarray(I0, dtype=np.float64))
    I1 = np.atleast_2d(np.asarray(I1, dtype=np.float64))
    n = I0.shape[0]
    columns = [('$i_0$', I0), ('$i_1$', I1)]
    for name, pred in predictions.items():
        columns.append((f"{name} $i_1'$", np.atleast_2d(np.asarray(pred, dtype=np.float64))))
    for name, arr in columns:
        if arr.shape != (n, h * w):
            msg = (f'prediction_strip_figure ({name}): expected shape {(n, h * w)}, '
                   f'got {arr.shape}')
            raise ValueError(msg)
    ncol = len(columns)
    fig = _new_figure((1.9 * ncol + 0.6, 2.0 * n + 0.5))
    axes = fig.subplots(n, ncol, squeeze=False)
    for i in range(n):
        for j, (name, arr) in enumerate(columns):
            ax = axes[i, j]
            ax.imshow(arr[i].reshape(h, w), cmap='gray', vmin=0.0, vmax=1.0,
                      interpolation='nearest')
            ax.set_xticks([])
            ax.set_yticks([])
            label = name if i == 0 else ''
            if j >= 2:
                err = float(np.sqrt(np.mean((arr[i] - I1[i]) ** 2)))
                label = f'{label}\nRMSE {err:.3f}' if label else f'RMSE {err:.3f}'
            ax.set_title(label, fontsize=9)
            if j == 0 and row_labels is not None:
                ax.set_ylabel(str(row_labels[i]), fontsize=9)
    fig.suptitle(title)
    return fig


def training_curves_figure(history, title='Training curves'):
    """Train / validation RMSE against iteration and against wall time.

    Parameters
    ----------
    history : list of dict
        Keys ``'iter'``, ``'train_rmse'``, ``'val_rmse'`` (may be missing or None when there is
        no validation set) and ``'time_s'`` (seconds since the start of fitting; the right panel
        is left out when absent).

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    if not history:
        msg = 'training_curves_figure (history): expected at least one entry'
        raise ValueError(msg)

    def col(key):
        return np.array([np.nan if h.get(key) is None else float(h[key]) for h in history])

    it = col('iter')
    if np.all(np.isnan(it)):
        it = np.arange(len(history), dtype=np.float64)
    tr, va, ts = col('train_rmse'), col('val_rmse'), col('time_s')
    has_time = not np.all(np.isnan(ts))
    fig = _new_figure((8.0 if has_time else 4.5, 3.4))
    axes = fig.subplots(1, 2 if has_time else 1, squeeze=False)[0]
    xs = [(it, 'iteration')] + ([(ts, 'time (s)')] if has_time else [])
    for ax, (x, xlabel) in zip(axes, xs):
        ax.plot(x, tr, '-', label='train')
        if not np.all(np.isnan(va)):
            ax.plot(x, va, '-', label='validation')
            best = int(np.nanargmin(va))
            ax.plot(x[best], va[best], 'o', color='C1', ms=5,
                    label=f'best val {va[best]:.4f}')
        ax.set_xlabel(xlabel)
        ax.set_ylabel('RMSE')
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    return fig


def init_final_figure(start, final, kind='rf', shape=None, title='', **mf_axes):
    """Draw the fields at initialisation beside the fitted ones (Figs. 6 and 7).

    Parameters
    ----------
    start, final : ndarray
        ``S`` of shape (n_sensors, Ns) with ``kind='rf'``; ``M`` of shape (n_actions, n_motors)
        with ``kind='mf'``.
    kind : {'rf', 'mf'}, default='rf'
    shape : tuple
        The retina ``(h, w)`` for ``'rf'``; the action grid ``(rows, cols)`` (or None) for
        ``'mf'``.
    title : str
    **mf_axes
        ``row_values``, ``col_values``, ``row_label``, ``col_label`` of :func:`mf_map_figure`.

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    if kind not in ('rf', 'mf'):
        msg = f"init_final_figure (kind): expected 'rf' or 'mf', got {kind!r}"
        raise ValueError(msg)
    start, final = np.asarray(start, dtype=np.float64), np.asarray(final, dtype=np.float64)
    if start.shape != final.shape:
        msg = (f'init_final_figure (start, final): shapes differ, {start.shape} and '
               f'{final.shape}')
        raise ValueError(msg)
    fig = _new_figure((8.6, 5.0))
    axes = fig.subplots(1, 2, squeeze=False)[0]
    for ax, fields, label in ((axes[0], start, 'initialisation'), (axes[1], final, 'final')):
        if kind == 'rf':
            # A random start's centroids all sit near the centre: their ids would pile up.
            rf_map_figure(fields, shape, voronoi=label == 'final', show_ids=label == 'final',
                          title=label, ax=ax)
        else:
            mf_map_figure(fields, shape, title=label, ax=ax, **mf_axes)
    if title:
        fig.suptitle(title)
    return fig


def rf_size_eccentricity_figure(points, title='RF area against eccentricity'):
    """Scatter of RF effective area against centroid distance from the retina centre.

    Parameters
    ----------
    points : dict of str -> (distance, area)
        Per label (e.g. protocol) the pooled distances (px) and areas (px) of the RFs; a
        least-squares line is drawn through each set of 2 points or more.
    title : str

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    if not points:
        msg = 'rf_size_eccentricity_figure (points): expected at least one set'
        raise ValueError(msg)
    fig, ax = _axes(None, (4.8, 3.8))
    for i, (label, (d, a)) in enumerate(points.items()):
        d, a = np.asarray(d, dtype=np.float64), np.asarray(a, dtype=np.float64)
        if d.shape != a.shape:
            msg = (f'rf_size_eccentricity_figure (points[{label!r}]): distance and area differ '
                   f'in shape, {d.shape} and {a.shape}')
            raise ValueError(msg)
        ax.plot(d, a, 'o', color=f'C{i}', ms=4, alpha=0.7, label=f'{label} ({d.size} RFs)')
        if d.size >= 2 and np.ptp(d) > 0:
            k, c = np.polyfit(d, a, 1)
            xs = np.array([d.min(), d.max()])
            ax.plot(xs, k * xs + c, '-', color=f'C{i}', lw=1.5)
    ax.set_xlabel('centroid distance from retina centre (px)')
    ax.set_ylabel('effective area (px)')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    return fig


def flight_path_figure(t_s, x, y, yaw, arrow_every_s=10.0, title='Flight path'):
    """Draw the x/y track of a recording coloured by time, its yaw as arrows (Fig. 13).

    Parameters
    ----------
    t_s, x, y, yaw : array-like of shape (n,)
        Time (s), position (m; REP 103 world frame: x east, y north) and yaw (rad,
        counter-clockwise from +x) of each pose, in time order.
    arrow_every_s : float, default=10.0
        One heading arrow per this many seconds.
    title : str

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    from matplotlib.collections import LineCollection
    t, x, y, yaw = (np.asarray(v, dtype=np.float64).ravel() for v in (t_s, x, y, yaw))
    if not (t.size == x.size == y.size == yaw.size) or t.size < 2:
        msg = (f'flight_path_figure: expected t_s, x, y and yaw of one length >= 2, got '
               f'{t.size}, {x.size}, {y.size} and {yaw.size}')
        raise ValueError(msg)
    if not float(arrow_every_s) > 0:
        msg = f'flight_path_figure (arrow_every_s): expected > 0, got {arrow_every_s!r}'
        raise ValueError(msg)
    fig, ax = _axes(None, (6.0, 5.2))
    pts = np.stack([x, y], axis=1)
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap='viridis', linewidths=2.0)
    lc.set_array((t[:-1] + t[1:]) / 2.0)
    ax.add_collection(lc)
    fig.colorbar(lc, ax=ax, label='time (s)', shrink=0.85)
    # Arrows at the poses nearest to every arrow_every_s seconds.
    marks = np.arange(t[0], t[-1] + 1e-9, float(arrow_every_s))
    idx = np.unique(np.clip(np.searchsorted(t, marks), 0, t.size - 1))
    span = max(float(np.ptp(x)), float(np.ptp(y)), 1e-6)
    ax.quiver(x[idx], y[idx], np.cos(yaw[idx]), np.sin(yaw[idx]), color='C3', angles='xy',
              scale_units='xy', scale=1.0 / (0.05 * span), width=0.004,
              label=f'yaw every {arrow_every_s:g} s')
    ax.plot(x[0], y[0], 'o', color='k', ms=6, label='start')
    ax.plot(x[-1], y[-1], 's', color='k', ms=6, label='end')
    pad = 0.08 * span
    ax.set_xlim(x.min() - pad, x.max() + pad)
    ax.set_ylim(y.min() - pad, y.max() + pad)
    ax.set_aspect('equal')
    ax.set_xlabel('x (m, east)')
    ax.set_ylabel('y (m, north)')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc='best')
    ax.set_title(f'{title}\n({t[-1] - t[0]:.0f} s, {t.size} poses drawn)', fontsize=10)
    return fig
