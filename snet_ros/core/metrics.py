# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Prediction error measures of the paper (eq. 4 and Fig. 5)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ['rmse', 'rmse_per_pixel', 'rmse_per_action']


def rmse(predicted: ArrayLike, actual: ArrayLike) -> float:
    """Root mean squared error over all triplets and pixels, eq. (4).

    RMSE = sqrt( 1/(n * Ns) * sum_n sum_p (i1'_(n,p) - i1_(n,p))^2 ).
    With L triplets for each of Nm actions, n = Nm * L as in the paper.

    Parameters
    ----------
    predicted, actual : ndarray of shape (n, Ns)
    """
    diff = np.asarray(predicted, dtype=np.float64) - np.asarray(actual, dtype=np.float64)
    return float(np.sqrt(np.mean(diff * diff)))


def rmse_per_pixel(predicted: ArrayLike, actual: ArrayLike) -> np.ndarray:
    """RMSE of each pixel over all triplets (Fig. 5), shape (Ns,)."""
    diff = np.asarray(predicted, dtype=np.float64) - np.asarray(actual, dtype=np.float64)
    return np.sqrt(np.mean(diff * diff, axis=0))


def rmse_per_action(predicted: ArrayLike, actual: ArrayLike, actions: ArrayLike,
                    n_actions: int) -> np.ndarray:
    """RMSE of each action over its triplets, shape (n_actions,); NaN for unseen actions."""
    diff = np.asarray(predicted, dtype=np.float64) - np.asarray(actual, dtype=np.float64)
    sq = np.mean(diff * diff, axis=1)
    sums = np.bincount(actions, weights=sq, minlength=n_actions)
    counts = np.bincount(actions, minlength=n_actions)
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.sqrt(sums / counts)
