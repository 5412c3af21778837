# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""A data-driven start for the receptive fields: pixels grouped by how they co-vary.

The paper starts S at random. On large retinas that start costs most of the fit: every random
field averages pixels from all over the image, all codes are nearly equal, and the descent first
has to leave the patch-mean solution, which takes longer the larger the retina
(``bench/bench_scaling.py --target 64`` measures it). The
images themselves say which pixels belong together, without any prior on the sensor layout:
neighbouring pixels co-vary, distant ones do not. Clustering the pixels by their intensity
profiles over the training images gives each field a group of correlated pixels to start from,
and SNet then shapes the fields to the moves as before.
"""

import numpy as np

__all__ = ['correlation_partition']


def correlation_partition(images, n_clusters, rng, n_images=2000, n_iter=30):
    """Group pixels into ``n_clusters`` by k-means on their correlation profiles.

    Each pixel is described by its values over ``n_images`` training images drawn at random,
    centred and scaled to unit norm, so that the squared Euclidean distance of two pixels is
    ``2 - 2 corr``: k-means on these vectors groups pixels that co-vary. k-means++ seeding from
    ``rng``, then Lloyd iterations until no pixel moves (at most ``n_iter``). An empty group takes
    the pixel farthest from its centre, so that every field starts with at least one pixel.

    Parameters
    ----------
    images : ndarray of shape (n, Ns)
        Training images, one per row.
    n_clusters : int
        Number of groups (receptive fields); at most ``Ns``.
    rng : numpy.random.Generator
    n_images : int, default=2000
        Images sampled to describe the pixels (all if fewer).
    n_iter : int, default=30
        Maximum number of Lloyd iterations.

    Returns
    -------
    labels : ndarray of int of shape (Ns,)
        The group of each pixel, every group in ``[0, n_clusters)`` non-empty.
    """
    n, n_pixels = images.shape
    if not 1 <= n_clusters <= n_pixels:
        msg = f'correlation_partition: n_clusters must be in [1, {n_pixels}], got {n_clusters}'
        raise ValueError(msg)
    rows = np.sort(rng.choice(n, size=int(n_images), replace=False)) if n > n_images else \
        slice(None)
    profiles = np.array(images[rows], dtype=np.float64).T          # (Ns, m)
    profiles -= profiles.mean(axis=1, keepdims=True)
    norms = np.linalg.norm(profiles, axis=1, keepdims=True)
    profiles /= np.where(norms > 0, norms, 1.0)                    # constant pixels stay at 0
    sq = np.einsum('ij,ij->i', profiles, profiles)                 # 1, or 0 if constant
    centres = _kmeans_pp(profiles, n_clusters, rng, sq)
    labels = None
    for _ in range(int(n_iter)):
        new = np.argmin(_sq_distances(profiles, centres, sq), axis=1)
        if labels is not None and np.array_equal(new, labels):
            break
        labels = new
        members = np.zeros((n_clusters, n_pixels))
        members[labels, np.arange(n_pixels)] = 1.0
        counts = members.sum(axis=1)
        sums = members @ profiles                   # one BLAS product, not a scatter (np.add.at)
        filled = counts > 0                         # an empty group keeps its centre
        centres[filled] = sums[filled] / counts[filled, None]
    return _fill_empty(labels, profiles, centres, n_clusters)


def _sq_distances(points, centres, points_sq):
    """Return the squared distances (n, k) of ``points`` to ``centres``.

    ``points_sq`` are the points' squared norms. One BLAS product, not a per-pair loop (as
    scipy.cluster.vq.kmeans2 has), because k-means calls this once per iteration.
    """
    d = points_sq[:, None] - 2.0 * (points @ centres.T)
    d += np.einsum('ij,ij->i', centres, centres)[None, :]
    return np.maximum(d, 0.0, out=d)


def _kmeans_pp(points, k, rng, points_sq):
    """Seed k-means by greedy k-means++ (Arthur and Vassilvitskii, 2007).

    Each next centre is the best of ``2 + log k`` candidates drawn in proportion to the squared
    distance to the nearest chosen centre, best meaning the lowest total squared distance after
    adding it. One draw per step (plain k-means++) put two of four seeds into one block of a
    four-block image set.
    """
    n = points.shape[0]
    n_candidates = 2 + int(np.log(k))
    centres = np.empty((k, points.shape[1]))
    centres[0] = points[rng.integers(n)]
    nearest = _sq_distances(points, centres[:1], points_sq)[:, 0]
    for j in range(1, k):
        total = float(nearest.sum())
        if total > 0:
            picks = rng.choice(n, size=n_candidates, p=nearest / total)
        else:
            picks = rng.integers(n, size=n_candidates)
        trial = np.minimum(nearest[:, None], _sq_distances(points, points[picks], points_sq))
        best = int(np.argmin(trial.sum(axis=0)))
        centres[j] = points[picks[best]]
        nearest = trial[:, best].copy()
    return centres


def _fill_empty(labels, points, centres, k):
    labels = labels.astype(np.intp)
    counts = np.bincount(labels, minlength=k)
    for empty in np.flatnonzero(counts == 0):
        dist = np.sum((points - centres[labels]) ** 2, axis=1)
        dist[counts[labels] <= 1] = -1.0        # never empty another group
        pixel = int(np.argmax(dist))
        counts[labels[pixel]] -= 1
        labels[pixel], counts[empty] = empty, 1
        centres[empty] = points[pixel]
    return labels
