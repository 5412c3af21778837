# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The snet/triplets encoding: round trips and refusals."""

import types

import numpy as np
import pytest

from snet_ros.io.triplet_msg import META_LEN, TripletMsgError, decode, encode_fields


def _msg(fields, sec=12, nanosec=5):
    stamp = types.SimpleNamespace(sec=sec, nanosec=nanosec)
    return types.SimpleNamespace(header=types.SimpleNamespace(stamp=stamp, frame_id='cam'),
                                 **fields)


def test_encode_then_decode_round_trips_a_triplet():
    rng = np.random.default_rng(0)
    i0, i1 = rng.uniform(size=(2, 15 * 15))
    motion = [0.1, -0.2, 0.05, 0.3]
    fields = encode_fields(i0, i1, 42, motion, (15, 15), 95, 0.5)
    assert (fields['height'], fields['width'], fields['encoding']) == (3, 225, '32FC1')
    trip = decode(_msg(fields))
    np.testing.assert_allclose(trip.i0, i0, atol=1e-7)
    np.testing.assert_allclose(trip.i1, i1, atol=1e-7)
    np.testing.assert_allclose(trip.motion, motion, atol=1e-7)
    assert (trip.action, trip.retina_shape, trip.n_actions) == (42, (15, 15), 95)
    assert trip.dt_s == 0.5 and trip.stamp_ns == 12_000_000_005 and trip.frame_id == 'cam'


def test_small_retinas_are_padded_to_the_metadata_width():
    fields = encode_fields(np.ones(4), np.zeros(4), 1, np.zeros(4), (2, 2), 3, 0.5)
    assert fields['width'] == META_LEN
    trip = decode(_msg(fields))
    assert trip.i0.shape == (4,) and trip.retina_shape == (2, 2)


def test_encode_refuses_a_wrong_pixel_count():
    with pytest.raises(TripletMsgError, match=r'expected 9 pixels for retina 3x3'):
        encode_fields(np.ones(8), np.ones(9), 0, np.zeros(4), (3, 3), 1, 0.5)


@pytest.mark.parametrize('change, match', [
    ({'encoding': 'mono8'}, 'expected a 32FC1 image of height 3'),
    ({'height': 2}, 'expected a 32FC1 image of height 3'),
    ({'step': 7}, 'step = 4 \\* width'),
    ({'data': bytes(12)}, 'bytes of data'),
])
def test_decode_refuses_messages_off_the_encoding(change, match):
    fields = encode_fields(np.ones(9), np.ones(9), 0, np.zeros(4), (3, 3), 1, 0.5)
    fields.update(change)
    with pytest.raises(TripletMsgError, match=match):
        decode(_msg(fields))


def test_decode_refuses_nan_pixels():
    fields = encode_fields(np.full(9, np.nan), np.ones(9), 0, np.zeros(4), (3, 3), 1, 0.5)
    with pytest.raises(TripletMsgError, match='NaN'):
        decode(_msg(fields))
