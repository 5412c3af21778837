# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner node seen from outside: outputs, snet/reset, time budget and online queue bound.

Black-box tests: triplets go in on ``snet/triplets``; the checks read the topics, the services'
replies, ``snet/status`` and the checkpoint file.
"""

import time

from geometry_msgs.msg import PointStamped
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from snet_ros.core.model import SNet
from snet_ros.io.triplet_msg import decode, encode
from snet_ros.sim import ACT_XY, make_environment, make_triplets
from snet_ros.viz.maps import mf_map, rf_map

pytestmark = pytest.mark.slow

SHAPE = (7, 7)
MAP_SCALE = 8


@pytest.fixture(scope='module')
def triplets():
    env = make_environment('texture', size=96, random_state=0)
    return make_triplets(env, ACT_XY, n_per_action=4, retina_shape=SHAPE, random_state=0)


def _msgs(triplets, start=0, n=None, action_offset=0):
    """Triplet messages, stamped 0.5 s apart from 1000 s + start / 2."""
    n = len(triplets) if n is None else n
    out = []
    for k in range(start, start + n):
        j = k % len(triplets)
        header = Header(frame_id='camera')
        header.stamp.sec, header.stamp.nanosec = divmod(1000 * 10**9 + k * 500_000_000, 10**9)
        out.append(encode(header, triplets.I0[j], triplets.I1[j],
                          int(triplets.actions[j]) + action_offset, np.zeros(4), SHAPE, 81, 0.5))
    return out


def _stamp_ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def _pixels(msg):
    return np.frombuffer(bytes(msg.data), dtype='<f4').astype(np.float64)


def _rgb(msg):
    assert msg.encoding == 'rgb8' and msg.step == 3 * msg.width
    return np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.width, 3)


def _publish(pub, msgs, pause=0.002):
    for msg in msgs:
        pub.publish(msg)
        time.sleep(pause)


def _call(listener, name, procs):
    client = listener.node.create_client(Trigger, name)
    assert client.wait_for_service(timeout_sec=20), f'no service {name}'
    future = client.call_async(Trigger.Request())
    listener.wait_for(future.done, 30, f'{name} response', procs)
    return future.result()


def _start(procs, listener, model_path, **params):
    # The paper's form alone: these tests read the checkpoint as an SNet (its maps, n_iter_).
    defaults = {'model_path': str(model_path), 'train_every': 100000, 'min_triplets': 10,
                'n_sensors': 4, 'n_motors': 4, 'max_iter': 20, 'status_period_s': 0.3,
                'map_scale': MAP_SCALE, 'forms': 'paper'}
    procs.start('learner', 'learner_node', {**defaults, **params})
    listener.record(String, 'snet/status')
    for topic in ('snet/prediction', 'snet/residual'):
        listener.record(Image, topic, QoSProfile(depth=500))
    listener.record(PointStamped, 'snet/exafference', QoSProfile(depth=500))
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    for topic in ('snet/rf_map', 'snet/mf_map'):
        listener.record(Image, topic, latched)
    pub = listener.node.create_publisher(Image, 'snet/triplets', QoSProfile(depth=500))
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 30, 'the learner', procs)
    return pub


def _by_stamp(listener, topic):
    return {_stamp_ns(m): m for m in listener.got(topic)}


def test_predictions_residuals_maps_unknown_actions_and_reset(node_procs, listener,
                                                              json_status, triplets, tmp_path):
    model_path = tmp_path / 'model.npz'
    pub = _start(node_procs, listener, model_path)

    def status():
        return json_status(listener.got('snet/status'))

    # Before any model: every triplet is predicted as its own i0 (identity) and not scored.
    first = _msgs(triplets, n=200)
    _publish(pub, first)
    listener.wait_for(lambda: status().get('n_buffer') == 200, 30, '200 buffered', node_procs)
    listener.wait_for(lambda: len(listener.got('snet/prediction')) == 200, 20, '200 predictions',
                      node_procs)
    preds = _by_stamp(listener, 'snet/prediction')
    for msg in first[:20]:
        np.testing.assert_array_equal(_pixels(preds[_stamp_ns(msg)]), decode(msg).i0)
    assert listener.got('snet/exafference') == []

    assert _call(listener, 'snet/train', node_procs).success
    listener.wait_for(lambda: status().get('n_trainings') == 1, 90, 'the training', node_procs)
    listener.wait_for(model_path.exists, 10, 'the checkpoint', node_procs)
    model = SNet.load(model_path)
    assert model.n_actions_ == 81

    # The maps are those of the checkpointed model.
    listener.wait_for(lambda: listener.got('snet/rf_map') and listener.got('snet/mf_map'), 20,
                      'the maps', node_procs)
    np.testing.assert_array_equal(_rgb(listener.got('snet/rf_map')[-1]),
                                  rf_map(model.S_, SHAPE, scale=MAP_SCALE))
    np.testing.assert_array_equal(_rgb(listener.got('snet/mf_map')[-1]),
                                  mf_map(model.M_, grid_shape=None))

    # Known actions: the model's prediction, residual = i1 - prediction, a score.
    known = _msgs(triplets, start=200, n=20)
    unknown = _msgs(triplets, start=220, n=5, action_offset=100)   # ids 100..180: never seen
    _publish(pub, known + unknown)
    stamps = [_stamp_ns(m) for m in known + unknown]
    listener.wait_for(lambda: set(stamps) <= set(_by_stamp(listener, 'snet/residual')), 20,
                      'predictions of the new triplets', node_procs)
    preds = _by_stamp(listener, 'snet/prediction')
    residuals = _by_stamp(listener, 'snet/residual')
    for msg in known:
        trip = decode(msg)
        expected = model.predict(trip.i0[None], np.array([trip.action]))[0]
        pred = _pixels(preds[_stamp_ns(msg)])
        np.testing.assert_allclose(pred, expected, atol=1e-5)
        np.testing.assert_allclose(_pixels(residuals[_stamp_ns(msg)]), trip.i1 - pred,
                                   atol=1e-6)
    # Unknown actions: the identity prediction exactly, and no exafference score.
    for msg in unknown:
        trip = decode(msg)
        np.testing.assert_array_equal(_pixels(preds[_stamp_ns(msg)]), trip.i0)
        np.testing.assert_allclose(_pixels(residuals[_stamp_ns(msg)]), trip.i1 - trip.i0,
                                   atol=1e-6)
    listener.wait_for(lambda: status().get('n_unknown_actions') == 5, 20, 'unknown counted',
                      node_procs)
    scored = {_stamp_ns(m) for m in listener.got('snet/exafference')}
    assert {_stamp_ns(m) for m in known} <= scored
    assert not scored & {_stamp_ns(m) for m in unknown}

    # snet/reset forgets the buffer, the model and the checkpoint: identity again.
    reply = _call(listener, 'snet/reset', node_procs)
    assert reply.success, reply.message
    assert not model_path.exists()
    listener.wait_for(lambda: status().get('n_buffer') == 0
                      and status().get('model_actions', 0) is None, 10, 'the reset status',
                      node_procs)
    after = _msgs(triplets, start=300, n=5)
    _publish(pub, after)
    listener.wait_for(lambda: {_stamp_ns(m) for m in after}
                      <= set(_by_stamp(listener, 'snet/prediction')), 20,
                      'predictions after the reset', node_procs)
    preds = _by_stamp(listener, 'snet/prediction')
    for msg in after:
        np.testing.assert_array_equal(_pixels(preds[_stamp_ns(msg)]), decode(msg).i0)
    assert not {_stamp_ns(m) for m in listener.got('snet/exafference')} & {
        _stamp_ns(m) for m in after}
    listener.wait_for(lambda: status().get('n_buffer') == 5, 10, '5 buffered after the reset',
                      node_procs)
    assert node_procs.alive('learner')


def test_time_budget_ends_a_training_that_would_not_stop(node_procs, listener, json_status,
                                                         triplets, tmp_path):
    # max_iter and patience this large, without the plateau rule, would run for hours; the
    # budget ends it after ~1 s.
    model_path = tmp_path / 'model.npz'
    pub = _start(node_procs, listener, model_path, max_iter=100000, patience=100000,
                 plateau_tol=0.0, time_budget_s=1.0)
    _publish(pub, _msgs(triplets, n=200))
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_buffer') == 200,
                      30, '200 buffered', node_procs)
    assert _call(listener, 'snet/train', node_procs).success
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_trainings') == 1,
                      120, 'the budgeted training to end', node_procs)
    last = json_status(listener.got('snet/status'))['last_training']
    assert 1 <= last['n_iter'] < 100000
    listener.wait_for(model_path.exists, 10, 'the checkpoint', node_procs)
    assert SNet.load(model_path).n_iter_ == last['n_iter']


def test_online_queue_drops_the_oldest_beyond_max_pending(node_procs, listener, json_status,
                                                          triplets, tmp_path):
    # One long S step per triplet keeps the worker busy while a burst arrives.
    n = 150
    pub = _start(node_procs, listener, tmp_path / 'online.npz', mode='online',
                 online_warmup=10, online_s_every=1, online_s_steps=300, max_pending=3,
                 buffer_size=500)
    _publish(pub, _msgs(triplets, n=n), pause=0.001)

    def accounted():
        s = json_status(listener.got('snet/status'))
        return s.get('n_updated', 0) + s.get('n_dropped_pending', 0) == n and not s.get(
            'pending')

    listener.wait_for(accounted, 180, f'all {n} triplets learnt or dropped', node_procs)
    status = json_status(listener.got('snet/status'))
    assert status['n_dropped_pending'] > 0, status
    assert status['n_updated'] < n
    # Dropped from learning, not from prediction: every triplet was predicted.
    assert status['n_predicted'] == n
    assert node_procs.alive('learner')
