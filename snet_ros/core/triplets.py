# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""A set of sensorimotor triplets ``(i0, i1, q)``: the data every model trains on."""

from __future__ import annotations

from dataclasses import dataclass
import os
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike

from .persistence import load_npz, model_file_errors, save_npz_atomic
from .validation import check_triplets

__all__ = ['Triplets']

_KIND = 'snet_ros.Triplets'
_VERSION = 1


@dataclass
class Triplets:
    """Images before and after a move, and the move's id.

    Attributes
    ----------
    I0, I1 : ndarray of shape (n, Ns)
        Retina images (row-major ``retina_shape``) before and after the move, in [0, 1].
    actions : ndarray of int64 of shape (n,)
        Action ids in ``[0, n_actions)``.
    retina_shape : tuple of int
        ``(height, width)`` with ``height * width == Ns``.
    n_actions : int
        The size of the action space (ids may be unused in this set).
    motion : ndarray of shape (n, k), optional
        The continuous move behind each id (e.g. ``(dx, dy)`` or ``(dx, dy, dz, dyaw)``).
    stamps_ns : ndarray of int64 of shape (n,), optional
        Time of ``i1`` in integer nanoseconds.
    start_ns : ndarray of int64 of shape (n,), optional
        Time of ``i0`` in integer nanoseconds.
    on_chain : ndarray of bool of shape (n,), optional
        With overlapping pairs: True for the pairs of the non-overlapping chain (each starts
        where the previous one ended), False for the extra ones
        (:class:`~snet_ros.io.pairing.FramePairer` ``overlap``).
    """

    I0: np.ndarray
    I1: np.ndarray
    actions: np.ndarray
    retina_shape: tuple
    n_actions: int
    motion: np.ndarray = None
    stamps_ns: np.ndarray = None
    start_ns: np.ndarray = None
    on_chain: np.ndarray = None

    def __post_init__(self):
        self.retina_shape = tuple(int(v) for v in self.retina_shape)
        self.n_actions = int(self.n_actions)
        self.I0, self.I1, self.actions = check_triplets(
            self.I0, self.I1, self.actions, 'Triplets',
            n_pixels=self.retina_shape[0] * self.retina_shape[1], n_actions=self.n_actions)
        n = len(self.actions)
        if self.motion is not None:
            self.motion = np.asarray(self.motion, dtype=np.float64)
            if self.motion.ndim != 2 or self.motion.shape[0] != n:
                msg = f'Triplets (motion): expected shape ({n}, k), got {self.motion.shape}'
                raise ValueError(msg)
        for name, dtype in (('stamps_ns', np.int64), ('start_ns', np.int64),
                            ('on_chain', bool)):
            value = getattr(self, name)
            if value is not None:
                value = np.asarray(value, dtype=dtype)
                if value.shape != (n,):
                    msg = f'Triplets ({name}): expected shape ({n},), got {value.shape}'
                    raise ValueError(msg)
                setattr(self, name, value)

    def __len__(self) -> int:
        return len(self.actions)

    def subset(self, index: ArrayLike | slice) -> Triplets:
        """Return the triplets at ``index`` (an int array or boolean mask)."""
        return Triplets(self.I0[index], self.I1[index], self.actions[index], self.retina_shape,
                        self.n_actions,
                        *(None if v is None else v[index] for v in (
                            self.motion, self.stamps_ns, self.start_ns, self.on_chain)))

    def as_fit_args(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(I0, I1, actions)``, ready for ``estimator.fit(*t.as_fit_args())``."""
        return self.I0, self.I1, self.actions

    def save(self, path: str | os.PathLike, extra: dict[str, Any] | None = None) -> None:
        """Write to ``path`` (npz, atomic, no pickle)."""
        arrays = {'I0': self.I0.astype(np.float32), 'I1': self.I1.astype(np.float32),
                  'actions': self.actions}
        if self.motion is not None:
            arrays['motion'] = self.motion
        for name in ('stamps_ns', 'start_ns', 'on_chain'):
            if getattr(self, name) is not None:
                arrays[name] = getattr(self, name)
        config = {'retina_shape': list(self.retina_shape), 'n_actions': self.n_actions}
        save_npz_atomic(path, arrays, kind=_KIND, version=_VERSION, config=config, extra=extra)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Self:
        """Read a file written by :meth:`save`."""
        arrays, meta = load_npz(path, kind=_KIND, version=_VERSION)
        cfg = meta['config']
        with model_file_errors(path, 'Triplets'):
            return cls(arrays['I0'], arrays['I1'], arrays['actions'],
                       tuple(cfg['retina_shape']), cfg['n_actions'], arrays.get('motion'),
                       arrays.get('stamps_ns'), arrays.get('start_ns'),
                       arrays.get('on_chain'))
