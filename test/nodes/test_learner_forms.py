# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner node at its default forms: checkpoints and resumes the form validation chose.

It trains on a buffer, saves the candidate with the lowest validation RMSE, and after a
restart predicts with that checkpoint, whatever its form.
"""

import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from snet_ros.core.selection import load_model
from snet_ros.io.triplet_msg import encode
from snet_ros.sim import ACT_XY, make_environment, make_triplets

SHAPE = (7, 7)


@pytest.fixture(scope='module')
def triplets():
    env = make_environment('texture', size=96, random_state=0)
    return make_triplets(env, ACT_XY, n_per_action=4, retina_shape=SHAPE, random_state=0)


def _msgs(triplets, n):
    out = []
    for k in range(n):
        header = Header(frame_id='camera')
        header.stamp.sec, header.stamp.nanosec = 1000 + k // 2, (k % 2) * 500_000_000
        move = np.zeros(4)
        move[:2] = ACT_XY.action_params[int(triplets.actions[k])]
        out.append(encode(header, triplets.I0[k], triplets.I1[k], int(triplets.actions[k]),
                          move, SHAPE, 81, 0.5))
    return out


def _start(procs, model_path):
    return procs.start('learner', 'learner_node', {
        'model_path': str(model_path), 'train_every': 100000, 'min_triplets': 10,
        'n_sensors': 4, 'n_motors': 4, 'max_iter': 20, 'status_period_s': 0.3})


def test_default_learner_keeps_the_best_form_checkpoints_and_resumes_it(
        node_procs, listener, json_status, triplets, tmp_path):
    model_path = tmp_path / 'model.npz'
    _start(node_procs, model_path)
    listener.record(String, 'snet/status')
    listener.record(Image, 'snet/prediction')
    pub = listener.node.create_publisher(Image, 'snet/triplets', QoSProfile(depth=500))
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    for msg in _msgs(triplets, 200):
        pub.publish(msg)
        time.sleep(0.002)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_buffer') == 200,
                      20, '200 buffered triplets', node_procs)
    client = listener.node.create_client(Trigger, 'snet/train')
    assert client.wait_for_service(timeout_sec=20)
    future = client.call_async(Trigger.Request())
    listener.wait_for(future.done, 20, 'snet/train', node_procs)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_trainings') == 1,
                      120, 'the first training', node_procs)
    listener.wait_for(model_path.exists, 10, 'the checkpoint', node_procs)
    summary = json_status(listener.got('snet/status'))['last_training']
    cands = summary['candidates']
    assert set(cands) == {'snet', 'residual', 'local'}
    best = min(cands, key=cands.get)
    assert summary['form'] == {'snet': 'paper', 'residual': 'residual', 'local': 'local'}[best]
    assert summary['rmse'] == pytest.approx(cands[best])
    model = load_model(model_path)
    assert model.n_actions_ == 81

    # a restart resumes from that checkpoint, whatever its form, and predicts with it
    node_procs.stop('learner')
    listener.messages['snet/status'].clear()
    listener.messages['snet/prediction'].clear()
    _start(node_procs, model_path)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('resumed'), 20,
                      'the resumed learner', node_procs)
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    pub.publish(_msgs(triplets, 1)[0])
    listener.wait_for(lambda: listener.got('snet/prediction'), 20, 'a prediction', node_procs)
    pred = np.frombuffer(bytes(listener.got('snet/prediction')[0].data), dtype='<f4')
    expected = model.predict(triplets.I0[:1], triplets.actions[:1])[0]
    np.testing.assert_allclose(pred, expected, atol=1e-5)
