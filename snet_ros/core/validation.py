# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Checks at the boundary of the core: they name the caller and the argument."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ['retina_shape_of', 'check_images', 'check_actions', 'check_triplets',
           'check_random_state', 'check_is_fitted']


def check_images(images: ArrayLike, name: str, caller: str,
                 n_pixels: int | None = None) -> np.ndarray:
    """Return ``images`` as a finite float64 array of shape (n, n_pixels).

    Parameters
    ----------
    images : array-like of shape (n, n_pixels)
    name : str
        The argument's name, used in the error message.
    caller : str
        The caller's name, e.g. ``'SNet.fit'``.
    n_pixels : int, optional
        The expected number of pixels; any if None.
    """
    arr = np.asarray(images, dtype=np.float64)
    if arr.ndim != 2:
        msg = f'{caller} ({name}): expected a 2-D array (n, n_pixels), got shape {arr.shape}'
        raise ValueError(msg)
    if arr.shape[0] == 0:
        msg = f'{caller} ({name}): got no samples (shape {arr.shape})'
        raise ValueError(msg)
    if n_pixels is not None and arr.shape[1] != n_pixels:
        msg = (f'{caller} ({name}): expected shape (n, {n_pixels}), '
               f'got {arr.shape}')
        raise ValueError(msg)
    if not np.all(np.isfinite(arr)):
        n_bad = int(np.count_nonzero(~np.isfinite(arr)))
        msg = f'{caller} ({name}): {n_bad} values are NaN or infinite'
        raise ValueError(msg)
    return arr


def check_actions(actions: ArrayLike, name: str, caller: str, n_samples: int,
                  n_actions: int | None = None) -> np.ndarray:
    """Return ``actions`` as an int64 array of shape (n_samples,) with ids in [0, n_actions)."""
    arr = np.asarray(actions)
    if arr.ndim != 1 or arr.shape[0] != n_samples:
        msg = f'{caller} ({name}): expected shape ({n_samples},), got {arr.shape}'
        raise ValueError(msg)
    if arr.dtype.kind == 'f':
        if not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
            msg = f'{caller} ({name}): action ids must be whole numbers'
            raise ValueError(msg)
    elif arr.dtype.kind not in 'iu':
        msg = f'{caller} ({name}): action ids must be integers, got dtype {arr.dtype}'
        raise ValueError(msg)
    arr = arr.astype(np.int64)
    if arr.size and arr.min() < 0:
        msg = f'{caller} ({name}): action id {int(arr.min())} is negative'
        raise ValueError(msg)
    if n_actions is not None and arr.size and arr.max() >= n_actions:
        msg = (f'{caller} ({name}): action id {int(arr.max())} is out of range '
               f'[0, {n_actions})')
        raise ValueError(msg)
    return arr


def check_triplets(I0: ArrayLike, I1: ArrayLike, actions: ArrayLike, caller: str,
                   n_pixels: int | None = None, n_actions: int | None = None,
                   suffix: str = '') -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate one set of triplets; return ``(I0, I1, actions)`` as float64, float64, int64.

    Parameters
    ----------
    I0, I1 : array-like of shape (n, n_pixels)
        Images before and after the move.
    actions : array-like of int of shape (n,)
        The move's id.
    suffix : str
        Appended to the argument names, e.g. ``'_val'``.
    """
    I0 = check_images(I0, 'I0' + suffix, caller, n_pixels)
    I1 = check_images(I1, 'I1' + suffix, caller, I0.shape[1])
    if I1.shape[0] != I0.shape[0]:
        msg = (f'{caller} (I1{suffix}): expected {I0.shape[0]} rows like I0{suffix}, '
               f'got {I1.shape[0]}')
        raise ValueError(msg)
    actions = check_actions(actions, 'actions' + suffix, caller, I0.shape[0], n_actions)
    return I0, I1, actions


def check_random_state(random_state: int | np.random.Generator | None) -> np.random.Generator:
    """Turn None, an int or a Generator into one ``numpy.random.Generator``."""
    if isinstance(random_state, np.random.Generator):
        return random_state
    if random_state is None or isinstance(random_state, (int, np.integer)):
        return np.random.default_rng(random_state)
    msg = f'random_state must be None, an int or a numpy.random.Generator, got {random_state!r}'
    raise ValueError(msg)


def check_is_fitted(estimator: Any, attribute: str, caller: str) -> None:
    """Raise NotFittedError unless ``estimator`` has the fitted ``attribute``."""
    from .errors import NotFittedError
    if getattr(estimator, attribute, None) is None:
        msg = (f'{caller}: this {type(estimator).__name__} is not fitted yet; '
               'call fit first')
        raise NotFittedError(msg)


def retina_shape_of(retina_shape, n_pixels, caller):
    """Return ``(height, width)``: ``retina_shape`` checked, or the square of ``n_pixels``.

    Raises
    ------
    ValueError
        Naming ``caller``, if ``retina_shape`` does not hold ``n_pixels`` pixels or, without
        one, ``n_pixels`` is not a square.
    """
    if retina_shape is not None:
        shape = tuple(int(v) for v in retina_shape)
        if len(shape) != 2 or shape[0] * shape[1] != n_pixels:
            msg = f'{caller}: retina_shape {shape} does not have {n_pixels} pixels'
            raise ValueError(msg)
        return shape
    side = math.isqrt(int(n_pixels))
    if side * side != n_pixels:
        msg = (f'{caller}: {n_pixels} pixels is not a square retina; pass '
               'retina_shape=(height, width)')
        raise ValueError(msg)
    return side, side
