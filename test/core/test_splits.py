# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Time-block splits: contiguous blocks, purged boundaries, and the train / validation form."""

import numpy as np
import pytest

from snet_ros.core.splits import split_blocks


def _runs(idx):
    """Count the contiguous runs of a sorted index array."""
    return 0 if idx.size == 0 else 1 + int(np.count_nonzero(np.diff(idx) > 1))


@pytest.mark.parametrize('n', [10, 37, 200, 1001])
def test_every_triplet_is_in_exactly_one_set_or_purged(n):
    split = split_blocks(n, val_fraction=0.1, test_fraction=0.2, random_state=3)
    parts = [split.train, split.val, split.test, split.purged]
    assert np.array_equal(np.sort(np.concatenate(parts)), np.arange(n))


def test_no_two_sets_touch_so_no_frame_is_shared():
    # Triplet k ends on the frame triplet k + 1 starts from: neighbours in two sets share it.
    split = split_blocks(500, val_fraction=0.1, test_fraction=0.2, random_state=0)
    label = np.full(500, '', dtype=object)
    for name in ('train', 'val', 'test'):
        label[getattr(split, name)] = name
    for k in range(499):
        if label[k] and label[k + 1]:
            assert label[k] == label[k + 1], f'triplets {k} and {k + 1} are in two sets'


def test_zero_test_fraction_gives_a_train_validation_split_of_whole_blocks():
    split = split_blocks(400, n_blocks=10, val_fraction=0.2, test_fraction=0.0, random_state=1)
    assert split.test.size == 0
    assert split.blocks.count('val') == 2 and 'test' not in split.blocks
    # two whole blocks (40 triplets each), less at most one purged triplet per block
    assert 78 <= split.val.size <= 80
    assert _runs(split.val) <= 2


def test_zero_fractions_keep_everything_for_training():
    split = split_blocks(50, val_fraction=0.0, test_fraction=0.0)
    assert np.array_equal(split.train, np.arange(50))
    assert split.val.size == 0 and split.purged.size == 0


@pytest.mark.parametrize('val, test', [(-0.1, 0.2), (0.1, -0.2), (0.6, 0.5), (0.1, 1.0)])
def test_bad_fractions_are_refused_by_name(val, test):
    with pytest.raises(ValueError, match='val_fraction'):
        split_blocks(100, val_fraction=val, test_fraction=test)
