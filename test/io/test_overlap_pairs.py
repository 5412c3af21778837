# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Overlapping pairs: every frame paired dt later; the chain and the leak-free split."""

import numpy as np
import pytest

from snet_ros.core.splits import split_blocks, split_overlapping
from snet_ros.io.pairing import FramePairer

FPS = 10


def stamps(n=400, gap_at=(150, 290), gap_s=(3.0, 1.3), jitter_ms=8, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FPS + rng.uniform(0, jitter_ms / 1000, n)
    for at, extra in zip(gap_at, gap_s):
        t[at:] += extra
    return (t * 1e9).astype(np.int64)


def pairs_of(pairer, times):
    return [p for t in times for p in pairer.push(t, int(t))]


def test_chain_pairs_are_exactly_the_non_overlapping_pairs():
    times = stamps()
    chain = pairs_of(FramePairer(0.5), times)
    over = pairs_of(FramePairer(0.5, overlap=True), times)
    assert [(p[0], p[2]) for p in chain] == [(p[0], p[2]) for p in over if p[4]]
    assert len(over) > 4 * len(chain)


def test_every_frame_is_paired_with_the_first_frame_dt_later_and_never_across_a_gap():
    times = stamps()
    pairer = FramePairer(0.5, overlap=True)
    over = pairs_of(pairer, times)
    lo, hi = pairer._min_ns, pairer._max_ns
    for t0, f0, t1, f1, _ in over:
        assert f0 == t0 and f1 == t1 and lo <= t1 - t0 <= hi
        later = times[times >= t0 + lo]
        assert t1 == later[0]          # the first frame at least dt - tol later
    starts = {p[0] for p in over}
    # frames without a partner: those within dt of a gap or of the end
    unpaired = [t for t in times if t not in starts]
    for t in unpaired:
        nxt = times[times >= t + lo]
        assert nxt.size == 0 or nxt[0] - t > hi
    assert pairer.stats.n_gaps == 2


def test_overlap_mode_keeps_every_frame_and_resets_on_time_going_back():
    pairer = FramePairer(0.5, overlap=True)
    assert all(pairer.keeps(t) for t in (0, 1, 2))
    pairs_of(pairer, [0, int(1e8), int(2e8)])
    assert pairer.push(int(1e8), 'back') == []
    assert pairer.stats.n_backwards == 1
    out = pairs_of(pairer, [int(1e8) + k * int(1e8) for k in range(1, 7)])
    assert [p[0] for p in out][0] == int(1e8) and out[0][4]


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_split_is_leak_free_and_tests_on_the_non_overlapping_pairs(seed):
    times = stamps(seed=seed)
    over = pairs_of(FramePairer(0.5, overlap=True), times)
    t0 = np.array([p[0] for p in over])
    t1 = np.array([p[2] for p in over])
    chain = np.array([p[4] for p in over])
    split = split_overlapping(t0, t1, chain, random_state=seed)
    # the test set is the non-overlapping run's test set
    base = split_blocks(int(chain.sum()), random_state=seed)
    np.testing.assert_array_equal(split.test, np.flatnonzero(chain)[base.test])
    assert np.all(chain[split.test])
    # every pair is in exactly one of train / val / test / purged
    everything = np.concatenate([split.train, split.val, split.test, split.purged])
    assert np.array_equal(np.sort(everything), np.arange(len(over)))
    # no frame is used by two sets, and no pair straddles a block of another set
    frames = {name: set(t0[idx]) | set(t1[idx]) for name, idx in
              (('train', split.train), ('val', split.val), ('test', split.test))}
    assert not frames['train'] & frames['val']
    assert not frames['train'] & frames['test']
    assert not frames['val'] & frames['test']
    for name, idx in (('train', split.train), ('val', split.val)):
        others = np.concatenate([getattr(split, o) for o in ('train', 'val', 'test')
                                 if o != name])
        for k in idx:
            inside = (t0[others] > t0[k]) & (t0[others] < t1[k])
            assert not np.any(inside), f'a {name} pair straddles another set'
    assert split.train.size > 3 * base.train.size


def test_max_overlap_caps_the_pairs_per_dt_keeps_the_chain_and_skips_unused_frames():
    times = (np.arange(900) / 30.0 * 1e9).astype(np.int64)        # 30 s at 30 fps
    chain = pairs_of(FramePairer(0.5), times)
    capped = FramePairer(0.5, overlap=5)
    pairs, kept = [], 0
    for t in times:
        keep = capped.keeps(t)
        kept += keep
        out = capped.push(t, int(t) if keep else None)
        assert all(p[1] is not None and p[3] is not None for p in out)
        pairs.extend(out)
    assert [(p[0], p[2]) for p in chain] == [(p[0], p[2]) for p in pairs if p[4]]
    assert 4.5 * len(chain) <= len(pairs) <= 5.5 * len(chain)
    assert kept < 0.45 * len(times)          # about every third frame is decoded
    starts = np.sort([p[0] for p in pairs if not p[4]])   # chain frames always start a pair
    assert np.min(np.diff(starts)) >= 0.09e9
    with pytest.raises(ValueError, match='overlap'):
        FramePairer(0.5, overlap=0)


def test_a_stream_at_k_frames_per_dt_keeps_every_frame_despite_jitter():
    times = stamps(n=300, gap_at=(), gap_s=(), jitter_ms=8)     # 10 fps, dt 0.5: k = 5
    every = pairs_of(FramePairer(0.5, overlap=True), times)
    capped = pairs_of(FramePairer(0.5, overlap=5), times)
    assert [(p[0], p[2]) for p in every] == [(p[0], p[2]) for p in capped]
