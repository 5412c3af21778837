# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Continuous moves to discrete action ids: 1-D k-means per axis, then one id per bin combination.

The paper (IV-G) quantises each of the drone's 4 degrees of freedom ``(dx, dy, dz, dyaw)``
separately into 4 bins with k-means, concatenates the bins, and gives each unique combination
its own action id (556 triplets gave 95 distinct actions).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import logging
import os
from typing import Self
import warnings

import numpy as np
from numpy.typing import ArrayLike

from snet_ros.core.errors import ConvergenceWarning, NotFittedError
from snet_ros.core.persistence import load_npz, model_file_errors, save_npz_atomic
from snet_ros.core.validation import check_random_state

from .errors import UnknownActionError

__all__ = ['KMeans1DResult', 'kmeans_1d', 'ActionCoder', 'MotionQuantiser']

_logger = logging.getLogger(__name__)

_QUANTISER_KIND = 'snet_ros.MotionQuantiser'
_CODER_KIND = 'snet_ros.ActionCoder'
_VERSION = 1
_UNKNOWN = ('error', 'new', 'ignore')
_ORDERS = ('appearance', 'sorted')


@dataclass
class KMeans1DResult:
    """Result of :func:`kmeans_1d`.

    Attributes
    ----------
    centres : ndarray of float64 of shape (n_found,)
        Sorted cluster centres; ``n_found < n_clusters`` when the data has fewer unique values.
    edges : ndarray of float64 of shape (n_found - 1,)
        Midpoints between consecutive centres: the bin boundaries.
    inertia : float
        Sum of squared distances of the points to their centre.
    n_iter : int
        Lloyd iterations of the best run.
    converged : bool
        Whether the best run reached a fixed point before ``max_iter``.
    """

    centres: np.ndarray
    edges: np.ndarray
    inertia: float
    n_iter: int
    converged: bool


def _segments(xs, centres):
    """Boundaries of the runs of sorted ``xs`` nearest to each sorted centre (ties go lower)."""
    edges = 0.5 * (centres[:-1] + centres[1:])
    inner = np.searchsorted(xs, edges, side='right')
    return np.concatenate(([0], inner, [xs.size]))


def _lloyd_sorted(xs, cs, cs2, centres, max_iter):
    """Lloyd iterations on sorted data using prefix sums: O(k log n) per iteration."""
    k = centres.size
    converged = False
    n_iter = 0
    for n_iter in range(1, max_iter + 1):
        bounds = _segments(xs, centres)
        counts = np.diff(bounds)
        sums = cs[bounds[1:]] - cs[bounds[:-1]]
        new = centres.copy()
        full = counts > 0
        new[full] = sums[full] / counts[full]
        if not full.all():
            # an empty cluster takes the point farthest from its centre (deterministic)
            labels = np.repeat(np.arange(k), counts)
            err = (xs - new[labels]) ** 2
            for j in np.flatnonzero(~full):
                i = int(np.argmax(err))
                new[j] = xs[i]
                err[i] = -1.0
        new.sort()
        if np.array_equal(new, centres):
            converged = True
            break
        centres = new
    bounds = _segments(xs, centres)
    counts = np.diff(bounds)
    sums = cs[bounds[1:]] - cs[bounds[:-1]]
    full = counts > 0
    inertia = float(cs2[-1] - np.sum(sums[full] ** 2 / counts[full]))
    return centres, max(inertia, 0.0), n_iter, converged


def _init_plus_plus(xs, k, rng):
    """k-means++ seeding: each new centre drawn with probability proportional to D(x)^2."""
    centres = [xs[rng.integers(xs.size)]]
    d2 = (xs - centres[0]) ** 2
    for _ in range(1, k):
        total = d2.sum()
        i = int(rng.choice(xs.size, p=d2 / total)) if total > 0 else int(rng.integers(xs.size))
        centres.append(xs[i])
        d2 = np.minimum(d2, (xs - xs[i]) ** 2)
    return np.sort(np.asarray(centres, dtype=np.float64))


def kmeans_1d(x: ArrayLike, n_clusters: int, random_state: int | np.random.Generator | None = 0,
              init: str = 'k-means++', n_init: int = 4, max_iter: int = 300) -> KMeans1DResult:
    """Cluster 1-D data with Lloyd's algorithm on the sorted data.

    Minimises ``sum_i min_j (x_i - c_j)^2``. Each iteration assigns the sorted points to the
    nearest centre (the runs between the midpoints of consecutive sorted centres) and moves
    each centre to the mean of its run, using prefix sums. It stops at a fixed point (the
    centres do not change) or after ``max_iter`` iterations. The run with the lowest inertia
    out of ``n_init`` is returned.

    Parameters
    ----------
    x : array-like of shape (n,)
        Finite values.
    n_clusters : int
        Wanted number of clusters; if ``x`` has ``u <= n_clusters`` unique values the centres
        are those values (fewer clusters, inertia 0).
    random_state : None, int or numpy.random.Generator, default=0
    init : {'k-means++', 'quantile'}, default='k-means++'
        ``'quantile'`` starts at the ``(j + 0.5) / k`` quantiles and runs once.
    n_init : int, default=4
    max_iter : int, default=300

    Returns
    -------
    KMeans1DResult
    """
    xs = np.sort(np.asarray(x, dtype=np.float64).reshape(-1))
    k = int(n_clusters)
    if k < 1:
        msg = f'kmeans_1d (n_clusters): must be >= 1, got {n_clusters!r}'
        raise ValueError(msg)
    if xs.size == 0 or not np.all(np.isfinite(xs)):
        msg = f'kmeans_1d (x): expected finite values, got {xs.size} values with NaN/inf or none'
        raise ValueError(msg)
    if init not in ('k-means++', 'quantile'):
        msg = f"kmeans_1d (init): expected 'k-means++' or 'quantile', got {init!r}"
        raise ValueError(msg)
    uniq = np.unique(xs)
    if uniq.size <= k:
        return KMeans1DResult(uniq, 0.5 * (uniq[:-1] + uniq[1:]), 0.0, 0, True)
    rng = check_random_state(random_state)
    cs = np.concatenate(([0.0], np.cumsum(xs)))
    cs2 = np.concatenate(([0.0], np.cumsum(xs * xs)))
    best = None
    runs = 1 if init == 'quantile' else max(1, int(n_init))
    for _ in range(runs):
        if init == 'quantile':
            start = np.quantile(xs, (np.arange(k) + 0.5) / k)
        else:
            start = _init_plus_plus(xs, k, rng)
        run = _lloyd_sorted(xs, cs, cs2, start, int(max_iter))
        if best is None or run[1] < best[1]:
            best = run
    centres, inertia, n_iter, converged = best
    return KMeans1DResult(centres, 0.5 * (centres[:-1] + centres[1:]), inertia, n_iter,
                          converged)


def _check_2d_int(bins, caller, n_features=None):
    arr = np.asarray(bins)
    if arr.ndim != 2 or (n_features is not None and arr.shape[1] != n_features):
        want = 'k' if n_features is None else n_features
        msg = f'{caller} (bins): expected shape (n, {want}), got {arr.shape}'
        raise ValueError(msg)
    if arr.size and arr.dtype.kind not in 'iu':
        msg = f'{caller} (bins): expected integer bins, got dtype {arr.dtype}'
        raise ValueError(msg)
    return arr.astype(np.int64)


def _check_motions(motions, caller, n_features=None):
    arr = np.asarray(motions, dtype=np.float64)
    if arr.ndim == 1 and n_features is not None and arr.shape[0] == n_features:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[0] == 0 or (n_features is not None
                                              and arr.shape[1] != n_features):
        want = 'k' if n_features is None else n_features
        msg = f'{caller} (motions): expected shape (n, {want}) with n >= 1, got {arr.shape}'
        raise ValueError(msg)
    if not np.all(np.isfinite(arr)):
        n_bad = int(np.count_nonzero(~np.all(np.isfinite(arr), axis=1)))
        msg = f'{caller} (motions): {n_bad} rows have NaN or infinite values'
        raise ValueError(msg)
    return arr


class ActionCoder:
    """Give each combination of per-axis bins an action id.

    Parameters
    ----------
    unknown : {'error', 'new', 'ignore'}, default='error'
        What :meth:`encode` does with a combination not in the table: raise
        :class:`UnknownActionError`, append it with the next id (``n_actions_`` grows; for an
        online learner), or return ``-1``.
    order : {'appearance', 'sorted'}, default='appearance'
        Ids follow the order of first appearance in the ``fit`` data (the first triplet gets
        id 0), or the lexicographic order of the combinations.

    Attributes
    ----------
    table_ : ndarray of int64 of shape (n_actions, k)
        Row ``q`` is the bin combination of action ``q``.
    """

    def __init__(self, unknown: str = 'error', order: str = 'appearance') -> None:
        self.unknown = unknown
        self.order = order
        self.table_ = None

    @property
    def n_actions_(self) -> int:
        """The number of action ids in the table."""
        self._check_fitted('n_actions_')
        return int(self.table_.shape[0])

    def _check_fitted(self, caller):
        if self.table_ is None:
            msg = f'ActionCoder.{caller}: this ActionCoder is not fitted yet; call fit first'
            raise NotFittedError(msg)

    def _set_table(self, table):
        self.table_ = np.asarray(table, dtype=np.int64).reshape(len(table), -1)
        self._ids = {tuple(row): q for q, row in enumerate(self.table_.tolist())}

    def fit(self, bins: ArrayLike) -> Self:
        """Build the table from ``bins`` (array-like of int of shape (n, k)); return self."""
        if self.unknown not in _UNKNOWN:
            msg = f'ActionCoder (unknown): expected one of {_UNKNOWN}, got {self.unknown!r}'
            raise ValueError(msg)
        if self.order not in _ORDERS:
            msg = f'ActionCoder (order): expected one of {_ORDERS}, got {self.order!r}'
            raise ValueError(msg)
        bins = _check_2d_int(bins, 'ActionCoder.fit')
        if bins.shape[0] == 0:
            msg = 'ActionCoder.fit (bins): got no samples'
            raise ValueError(msg)
        combos, first = np.unique(bins, axis=0, return_index=True)
        if self.order == 'appearance':
            combos = combos[np.argsort(first, kind='stable')]
        self._set_table(combos)
        return self

    def encode(self, bins: ArrayLike) -> np.ndarray:
        """Map ``bins`` (array-like of int of shape (n, k)) to action ids, int64 of shape (n,).

        Unseen combinations are handled by ``unknown`` (see the class docstring).
        """
        self._check_fitted('encode')
        bins = _check_2d_int(bins, 'ActionCoder.encode', self.table_.shape[1])
        combos, inverse = np.unique(bins, axis=0, return_inverse=True)
        ids = np.empty(len(combos), dtype=np.int64)
        missing = []
        for c, row in enumerate(combos.tolist()):
            ids[c] = self._ids.get(tuple(row), -1)
            if ids[c] < 0:
                missing.append(c)
        if missing:
            if self.unknown == 'error':
                rows = [tuple(combos[c].tolist()) for c in missing[:3]]
                msg = (f'ActionCoder.encode: {len(missing)} bin combinations were not seen in '
                       f"fit, e.g. {rows}; use unknown='new' or 'ignore' to accept them")
                raise UnknownActionError(msg)
            if self.unknown == 'new':
                # new ids in order of first appearance in this call
                first = np.full(len(combos), bins.shape[0], dtype=np.int64)
                np.minimum.at(first, inverse.reshape(-1), np.arange(bins.shape[0]))
                missing.sort(key=lambda c: first[c])
                new_rows = combos[missing]
                start = self.n_actions_
                ids[missing] = np.arange(start, start + len(missing))
                self._set_table(np.vstack([self.table_, new_rows]))
                _logger.debug('ActionCoder.encode: %d new actions, now %d', len(missing),
                              self.n_actions_)
        return ids[inverse.reshape(-1)]

    def decode(self, ids: ArrayLike) -> np.ndarray:
        """Map action ``ids`` (array-like of int of shape (n,)) to bin combinations, (n, k)."""
        self._check_fitted('decode')
        ids = np.asarray(ids, dtype=np.int64)
        if ids.size and (ids.min() < 0 or ids.max() >= self.n_actions_):
            msg = f'ActionCoder.decode (ids): ids must be in [0, {self.n_actions_})'
            raise ValueError(msg)
        return self.table_[ids]

    def _config(self):
        return {'unknown': self.unknown, 'order': self.order}

    def save(self, path: str | os.PathLike) -> None:
        """Write the table to ``path`` (npz, atomic, no pickle)."""
        self._check_fitted('save')
        save_npz_atomic(path, {'table': self.table_}, kind=_CODER_KIND, version=_VERSION,
                        config=self._config())

    @classmethod
    def load(cls, path: str | os.PathLike) -> Self:
        """Read a file written by :meth:`save`."""
        arrays, meta = load_npz(path, kind=_CODER_KIND, version=_VERSION)
        with model_file_errors(path, 'ActionCoder'):
            coder = cls(**meta['config'])
            coder._set_table(arrays['table'])
        return coder


class MotionQuantiser:
    """Quantise each motion axis with 1-D k-means and code bin combinations as action ids.

    Bin ``b`` of an axis holds the values ``v`` with ``edges[b-1] < v <= edges[b]``, where the
    edges are the midpoints between the sorted centres (a value on an edge goes to the lower
    bin); so each value goes to its nearest centre.

    Parameters
    ----------
    n_bins : int or sequence of int, default=4
        Bins per axis (the paper: 4 for each of ``dx, dy, dz, dyaw``). An axis with fewer
        unique values gets fewer bins (e.g. a constant ``dz`` gets 1).
    random_state : None, int or numpy.random.Generator, default=0
        Seeds the k-means++ initialisation; fitting is deterministic for an int.
    init : {'k-means++', 'quantile'}, default='k-means++'
    n_init : int, default=4
    max_iter : int, default=300
    unknown : {'error', 'new', 'ignore'}, default='error'
        Passed to the :class:`ActionCoder` (what :meth:`encode` does with an unseen
        combination).
    order : {'appearance', 'sorted'}, default='appearance'
        Passed to the :class:`ActionCoder`.

    Attributes
    ----------
    centres_ : list of ndarray
        Sorted centres of each axis (lengths ``n_bins_``).
    edges_ : list of ndarray
        Bin edges of each axis (lengths ``n_bins_ - 1``).
    n_bins_ : ndarray of int64 of shape (k,)
    n_iter_ : ndarray of int64 of shape (k,)
    inertia_ : ndarray of float64 of shape (k,)
    n_features_in_ : int
    coder_ : ActionCoder
    """

    def __init__(self, n_bins: int | Sequence[int] = 4,
                 random_state: int | np.random.Generator | None = 0,
                 init: str = 'k-means++', n_init: int = 4, max_iter: int = 300,
                 unknown: str = 'error', order: str = 'appearance') -> None:
        self.n_bins = n_bins
        self.random_state = random_state
        self.init = init
        self.n_init = n_init
        self.max_iter = max_iter
        self.unknown = unknown
        self.order = order
        self.centres_ = None

    def _check_fitted(self, caller):
        if self.centres_ is None:
            msg = (f'MotionQuantiser.{caller}: this MotionQuantiser is not fitted yet; '
                   'call fit first')
            raise NotFittedError(msg)

    @property
    def n_actions_(self) -> int:
        """The number of action ids (grows with ``unknown='new'``)."""
        self._check_fitted('n_actions_')
        return self.coder_.n_actions_

    def fit(self, motions: ArrayLike) -> Self:
        """Fit the per-axis bins and the action table on ``motions`` (n, k); return self."""
        motions = _check_motions(motions, 'MotionQuantiser.fit')
        k = motions.shape[1]
        n_bins = np.asarray(self.n_bins, dtype=np.int64)
        if n_bins.ndim == 0:
            n_bins = np.full(k, n_bins)
        if n_bins.shape != (k,) or np.any(n_bins < 1):
            msg = (f'MotionQuantiser.fit (n_bins): expected an int >= 1 or {k} of them, '
                   f'got {self.n_bins!r}')
            raise ValueError(msg)
        rng = check_random_state(self.random_state)
        results = [kmeans_1d(motions[:, j], n_bins[j], rng, self.init, self.n_init,
                             self.max_iter) for j in range(k)]
        not_converged = [j for j, r in enumerate(results) if not r.converged]
        if not_converged:
            msg = (f'MotionQuantiser.fit: k-means did not converge in {self.max_iter} '
                   f'iterations on axes {not_converged}')
            warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        self._set_bins([r.centres for r in results])
        self.n_iter_ = np.array([r.n_iter for r in results], dtype=np.int64)
        self.inertia_ = np.array([r.inertia for r in results])
        self.coder_ = ActionCoder(self.unknown, self.order).fit(self.transform(motions))
        return self

    def _set_bins(self, centres):
        self.centres_ = [np.asarray(c, dtype=np.float64) for c in centres]
        self.edges_ = [0.5 * (c[:-1] + c[1:]) for c in self.centres_]
        self.n_bins_ = np.array([c.size for c in self.centres_], dtype=np.int64)
        self.n_features_in_ = len(self.centres_)

    def transform(self, motions: ArrayLike) -> np.ndarray:
        """Per-axis bin indices, int64 (n, k), of ``motions`` (n, k) or one motion (k,)."""
        self._check_fitted('transform')
        motions = _check_motions(motions, 'MotionQuantiser.transform', self.n_features_in_)
        bins = np.empty(motions.shape, dtype=np.int64)
        for j, edges in enumerate(self.edges_):
            bins[:, j] = np.searchsorted(edges, motions[:, j], side='left')
        return bins

    def encode(self, motions: ArrayLike) -> np.ndarray:
        """Return the action ids, int64 (n,), of ``motions`` (n, k) or one motion (k,)."""
        return self.coder_.encode(self.transform(motions))

    def fit_encode(self, motions: ArrayLike) -> np.ndarray:
        """``fit(motions).encode(motions)``."""
        return self.fit(motions).encode(motions)

    def action_motions(self) -> np.ndarray:
        """Return the centre motion of each action, float64 (n_actions, k): what id ``q`` means."""
        self._check_fitted('action_motions')
        table = self.coder_.table_
        return np.stack([self.centres_[j][table[:, j]] for j in range(self.n_features_in_)],
                        axis=1)

    def save(self, path: str | os.PathLike) -> None:
        """Write centres, edges and the action table to ``path`` (npz, atomic, no pickle)."""
        self._check_fitted('save')
        width = int(self.n_bins_.max())
        centres = np.full((self.n_features_in_, width), np.nan)
        edges = np.full((self.n_features_in_, max(width - 1, 0)), np.nan)
        for j, (c, e) in enumerate(zip(self.centres_, self.edges_)):
            centres[j, :c.size] = c
            edges[j, :e.size] = e
        arrays = {'centres': centres, 'edges': edges, 'n_bins': self.n_bins_,
                  'table': self.coder_.table_, 'n_iter': self.n_iter_,
                  'inertia': self.inertia_}
        rs = self.random_state if isinstance(self.random_state, (int, np.integer)) else None
        config = {'n_bins': np.asarray(self.n_bins).tolist(),
                  'random_state': None if rs is None else int(rs), 'init': self.init,
                  'n_init': int(self.n_init), 'max_iter': int(self.max_iter),
                  'unknown': self.unknown, 'order': self.order}
        save_npz_atomic(path, arrays, kind=_QUANTISER_KIND, version=_VERSION, config=config)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Self:
        """Read a file written by :meth:`save`."""
        arrays, meta = load_npz(path, kind=_QUANTISER_KIND, version=_VERSION)
        with model_file_errors(path, 'MotionQuantiser'):
            return cls._from_arrays(arrays, meta['config'])

    @classmethod
    def _from_arrays(cls, arrays, config):
        quantiser = cls(**config)
        n_bins = arrays['n_bins']
        quantiser._set_bins([arrays['centres'][j, :n] for j, n in enumerate(n_bins)])
        quantiser.n_iter_ = arrays['n_iter']
        quantiser.inertia_ = arrays['inertia']
        quantiser.coder_ = ActionCoder(quantiser.unknown, quantiser.order)
        quantiser.coder_._set_table(arrays['table'])
        return quantiser
