# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
import numpy as np
import pytest

from snet_ros.io.errors import TimeOrderError
from snet_ros.io.pairing import FramePairer

NS = 1_000_000_000


def _stamps_30fps(n, start_ns=0, jitter_ns=0, seed=0):
    rng = np.random.default_rng(seed)
    t = start_ns + np.round(np.arange(n) * NS / 30.0)
    if jitter_ns:
        t = t + rng.integers(-jitter_ns, jitter_ns + 1, size=n)
    return t.astype(np.int64)


def _run(pairer, stamps):
    pairs = []
    for i, t in enumerate(stamps):
        pairs += pairer.push(int(t), i)
    return pairs


def test_pairer_turns_30_fps_into_2_hz_pairs_of_consecutive_kept_frames():
    pairer = FramePairer(dt_s=0.5)
    pairs = _run(pairer, _stamps_30fps(301))  # 10 s
    assert len(pairs) == 20 and pairer.stats.n_pairs == 20 and pairer.stats.n_kept == 21
    assert [p[1] for p in pairs] == list(range(0, 300, 15))
    assert [p[3] for p in pairs] == list(range(15, 301, 15))
    dts = [(p[2] - p[0]) / NS for p in pairs]
    np.testing.assert_allclose(dts, 0.5, atol=1e-6)


def test_pairer_absorbs_stamp_jitter_without_drifting():
    pairer = FramePairer(dt_s=0.5)
    pairs = _run(pairer, _stamps_30fps(301, jitter_ns=3_000_000))
    assert len(pairs) == 20
    assert all(0.49 * NS <= p[2] - p[0] < 0.49 * NS + NS / 30 + 6e6 for p in pairs)


def test_a_gap_resets_the_pairing_and_no_pair_spans_it():
    stamps = np.concatenate([_stamps_30fps(31), _stamps_30fps(31, start_ns=5 * NS)])
    pairer = FramePairer(dt_s=0.5)
    pairs = _run(pairer, stamps)
    assert pairer.stats.n_gaps == 1
    assert len(pairs) == 4
    assert all(p[2] - p[0] <= NS for p in pairs)


def test_backwards_time_resets_and_is_counted():
    stamps = np.concatenate([_stamps_30fps(31), _stamps_30fps(31, start_ns=NS // 10)])
    pairer = FramePairer(dt_s=0.5)
    pairs = _run(pairer, stamps)
    assert pairer.stats.n_backwards == 1 and pairer.stats.n_repeats == 0
    # 2 pairs before the jump; then a new chain starts at the jumped-back frame
    assert len(pairs) == 4 and pairs[2][1] == 31


def test_repeated_stamp_resets_and_is_counted():
    pairer = FramePairer(dt_s=0.5)
    assert pairer.push(0, 'a') == [] and pairer.push(0, 'b') == []
    assert pairer.stats.n_repeats == 1
    assert pairer.push(NS // 2, 'c') == [(0, 'b', NS // 2, 'c')]


def test_strict_pairer_raises_after_restarting():
    pairer = FramePairer(dt_s=0.5, strict=True)
    pairer.push(NS, 'a')
    with pytest.raises(TimeOrderError, match='goes back from the previous frame time'):
        pairer.push(0, 'b')
    assert pairer.push(NS // 2, 'c') == [(0, 'b', NS // 2, 'c')]


def test_keeps_predicts_push_without_side_effects():
    pairer = FramePairer(dt_s=0.5)
    stamps = _stamps_30fps(61)
    kept = []
    for i, t in enumerate(stamps):
        kept.append(pairer.keeps(int(t)))
        pairer.push(int(t), i)
    assert np.flatnonzero(kept).tolist() == [0, 15, 30, 45, 60]
    assert pairer.stats.n_frames == 61


def test_bad_parameters_are_rejected():
    with pytest.raises(ValueError, match='dt_s'):
        FramePairer(dt_s=0)
    with pytest.raises(ValueError, match='tolerance_s'):
        FramePairer(dt_s=0.5, tolerance_s=0.6)
