# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Train / validation / test split of time-ordered triplets: contiguous time blocks, purged."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .validation import check_random_state

__all__ = ['MIN_TRIPLETS_TO_SPLIT', 'Split', 'split_blocks', 'split_overlapping']

MIN_TRIPLETS_TO_SPLIT = 10


@dataclass
class Split:
    """Index arrays into the triplets (time order) and how they were chosen.

    Attributes
    ----------
    train, val, test : ndarray of int64
    purged : ndarray of int64
        Triplets in no set: the first of each block that follows a block of another set.
    blocks : list of str
        The set of each block in time order (``'train'``, ``'val'``, ``'test'``).
    note : str
    """

    train: np.ndarray
    val: np.ndarray
    test: np.ndarray
    purged: np.ndarray
    blocks: list
    note: str

    def as_dict(self) -> dict[str, Any]:
        """Return the counts and the block layout, for the report."""
        return {'method': 'contiguous time blocks, purged at boundaries',
                'n_train': int(self.train.size), 'n_val': int(self.val.size),
                'n_test': int(self.test.size), 'n_purged': int(self.purged.size),
                'blocks': list(self.blocks), 'note': self.note}


def split_blocks(n: int, n_blocks: int = 10, val_fraction: float = 0.1,
                 test_fraction: float = 0.2,
                 random_state: int | np.random.Generator | None = 0) -> Split:
    """Split ``n`` time-ordered triplets into train / val / test by contiguous blocks.

    Consecutive triplets of a recording are nearly the same (triplet ``k`` starts from the
    frame triplet ``k - 1`` ends on), so a random split would test on near-copies of training
    data. Instead the triplets are cut into ``n_blocks`` contiguous blocks of (almost) equal
    size; a seeded permutation gives ``round(test_fraction * n_blocks)`` (at least 1) blocks to
    test (none if ``test_fraction`` is 0: a train / validation split, as the learner node
    makes), ``round(val_fraction * n_blocks)`` (at least 1 if ``val_fraction > 0``) to
    validation, the rest to training. The first triplet of a block that follows a block of
    another set is dropped ("purged"), so no frame appears in two sets.

    With fewer than :data:`MIN_TRIPLETS_TO_SPLIT` triplets everything is training data and
    val / test are empty (the report then has no test RMSE).

    Parameters
    ----------
    n : int
    n_blocks : int, default=10
        Capped at ``n // 3`` so each block keeps a couple of triplets after purging.
    val_fraction, test_fraction : float, default=0.1, 0.2
    random_state : None, int or numpy.random.Generator, default=0

    Returns
    -------
    Split
    """
    n = int(n)
    empty = np.zeros(0, dtype=np.int64)
    if n < MIN_TRIPLETS_TO_SPLIT:
        note = (f'only {n} triplets (< {MIN_TRIPLETS_TO_SPLIT}): all used for training, '
                'no validation or test set')
        return Split(np.arange(n, dtype=np.int64), empty, empty, empty, ['train'], note)
    if not (0 <= val_fraction < 1 and 0 <= test_fraction < 1 and val_fraction + test_fraction < 1):
        msg = (f'split_blocks: need 0 <= val_fraction, 0 <= test_fraction and their sum < 1, '
               f'got {val_fraction} and {test_fraction}')
        raise ValueError(msg)
    k = max(3, min(int(n_blocks), n // 3))
    n_test = max(1, int(round(test_fraction * k))) if test_fraction > 0 else 0
    n_val = max(1, int(round(val_fraction * k))) if val_fraction > 0 else 0
    if n_test + n_val >= k:
        n_val = max(0, k - n_test - 1)
    rng = check_random_state(random_state)
    order = rng.permutation(k)
    labels = np.array(['train'] * k, dtype=object)
    labels[order[:n_test]] = 'test'
    labels[order[n_test:n_test + n_val]] = 'val'
    sets = {'train': [], 'val': [], 'test': []}
    purged = []
    for b, idx in enumerate(np.array_split(np.arange(n, dtype=np.int64), k)):
        if b > 0 and labels[b] != labels[b - 1] and idx.size:
            purged.append(idx[:1])
            idx = idx[1:]
        sets[labels[b]].append(idx)
    cat = [np.concatenate(v) if v else empty for v in (sets['train'], sets['val'],
                                                        sets['test'])]
    purged = np.concatenate(purged) if purged else empty
    note = (f'{k} contiguous blocks: {k - n_test - n_val} train, {n_val} val, {n_test} test '
            f'(seeded permutation); {purged.size} boundary triplets purged')
    return Split(cat[0], cat[1], cat[2], purged, [str(v) for v in labels], note)


def split_overlapping(start_ns, stamps_ns, on_chain, n_blocks=10, val_fraction=0.1,
                      test_fraction=0.2, random_state=0):
    """Split overlapping pairs leak-free, testing on the non-overlapping chain pairs only.

    The chain pairs (``on_chain``, in time order) are split by :func:`split_blocks` exactly
    as a non-overlapping recording would be, so the test set is the non-overlapping run's test
    set and test numbers stay comparable. Each maximal run of consecutive chain pairs that
    landed in one set spans a time interval, from the first pair's ``i0`` to the last pair's
    ``i1``; a training or validation pair (overlapping or not) belongs to its set if both of
    its frames lie inside one interval of that set. Every other pair is purged, so no pair
    straddles a block boundary and no frame is in two sets (the purged first chain pair of a
    block keeps the intervals of neighbouring sets apart).

    Parameters
    ----------
    start_ns, stamps_ns : array-like of int of shape (n,)
        Times of ``i0`` and ``i1`` of every pair, pairs in order of ``stamps_ns``.
    on_chain : array-like of bool of shape (n,)
    n_blocks, val_fraction, test_fraction, random_state
        See :func:`split_blocks` (applied to the chain pairs).

    Returns
    -------
    Split
        Indices into all ``n`` pairs.
    """
    t0 = np.asarray(start_ns, dtype=np.int64)
    t1 = np.asarray(stamps_ns, dtype=np.int64)
    chain = np.flatnonzero(np.asarray(on_chain, dtype=bool))
    base = split_blocks(chain.size, n_blocks, val_fraction, test_fraction, random_state)
    n = t0.size
    taken = np.zeros(n, dtype=bool)
    sets = {}
    for name in ('train', 'val'):
        pos = getattr(base, name)
        member = np.zeros(n, dtype=bool)
        if pos.size:
            cuts = np.flatnonzero(np.diff(pos) != 1) + 1
            for run in np.split(pos, cuts):
                lo, hi = t0[chain[run[0]]], t1[chain[run[-1]]]
                member |= (t0 >= lo) & (t1 <= hi)
        sets[name] = np.flatnonzero(member & ~taken)
        taken |= member
    test = chain[base.test]
    taken[test] = True
    purged = np.flatnonzero(~taken)
    note = (f'{base.note}, on the {chain.size} non-overlapping pairs; {n - chain.size} '
            f'overlapping pairs added to train / val inside their blocks; test keeps only '
            f'non-overlapping pairs; {purged.size} pairs purged in all')
    return Split(sets['train'], sets['val'], test, purged, base.blocks, note)
