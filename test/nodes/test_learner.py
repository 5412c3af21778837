"""The learner node: checkpoints survive kill -9, Ctrl-C saves, the buffer is bounded."""

import signal
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from snet_ros.core.model import SNet
from snet_ros.nodes.triplet_msg import encode
from snet_ros.sim import ACT_XY, make_environment, make_triplets

SHAPE = (7, 7)


@pytest.fixture(scope='module')
def triplets():
    env = make_environment('texture', size=96, random_state=0)
    return make_triplets(env, ACT_XY, n_per_action=4, retina_shape=SHAPE, random_state=0)


def _msgs(triplets, start=0, n=None, action_offset=0):
    n = len(triplets) if n is None else n
    out = []
    for k in range(start, start + n):
        j = k % len(triplets)
        header = Header(frame_id='camera')
        header.stamp.sec, header.stamp.nanosec = 1000 + k // 2, (k % 2) * 500_000_000
        out.append(encode(header, triplets.I0[j], triplets.I1[j],
                          int(triplets.actions[j]) + action_offset, np.zeros(4), SHAPE, 81, 0.5))
    return out


def _publish(listener, pub, msgs, pause=0.002):
    for msg in msgs:
        pub.publish(msg)
        time.sleep(pause)


def _call(listener, name, procs):
    client = listener.node.create_client(Trigger, name)
    assert client.wait_for_service(timeout_sec=20), f'no service {name}'
    future = client.call_async(Trigger.Request())
    listener.wait_for(future.done, 20, f'{name} response', procs)
    return future.result()


def _start_learner(procs, model_path, **params):
    defaults = {'model_path': str(model_path), 'train_every': 100000, 'min_triplets': 10,
                'n_sensors': 4, 'n_motors': 4, 'max_iter': 20, 'status_period_s': 0.3}
    return procs.start('learner', 'learner_node', {**defaults, **params})


def _setup(listener):
    listener.record(String, 'snet/status')
    listener.record(Image, 'snet/prediction')
    return listener.node.create_publisher(Image, 'snet/triplets', QoSProfile(depth=500))


def test_kill_9_mid_training_keeps_the_checkpoint_and_a_restart_resumes(
        node_procs, listener, json_status, triplets, tmp_path):
    model_path = tmp_path / 'model.npz'
    _start_learner(node_procs, model_path)
    pub = _setup(listener)
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    _publish(listener, pub, _msgs(triplets, n=200))
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_buffer') == 200,
                      20, '200 buffered triplets', node_procs)
    assert _call(listener, 'snet/train', node_procs).success
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_trainings') == 1,
                      60, 'the first training', node_procs)
    first = SNet.load(model_path)
    before = model_path.read_bytes()

    # A long second training on more data, killed with SIGKILL while it runs.
    _publish(listener, pub, _msgs(triplets, start=200, n=124))
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    params = AsyncParameterClient(listener.node, 'learner')
    assert params.wait_for_services(timeout_sec=10)
    future = params.set_parameters([Parameter('max_iter', value=100000),
                                    Parameter('patience', value=100000)])
    listener.wait_for(future.done, 10, 'set_parameters', node_procs)
    assert all(r.successful for r in future.result().results)
    assert _call(listener, 'snet/train', node_procs).success
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('training'), 20,
                      'the second training to run', node_procs)
    time.sleep(1.0)
    node_procs.stop('learner', sig=signal.SIGKILL)
    assert model_path.read_bytes() == before  # untouched, not half-written
    resumed = SNet.load(model_path)
    np.testing.assert_array_equal(resumed.S_, first.S_)

    # A restart resumes from the checkpoint and predicts with it at once.
    listener.messages['snet/status'].clear()
    listener.messages['snet/prediction'].clear()
    _start_learner(node_procs, model_path)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('resumed'), 20,
                      'the resumed learner', node_procs)
    status = json_status(listener.got('snet/status'))
    assert status['n_trainings'] == 1 and status['model_actions'] == 81
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    msg = _msgs(triplets, n=1)[0]
    _publish(listener, pub, [msg])
    listener.wait_for(lambda: listener.got('snet/prediction'), 20, 'a prediction', node_procs)
    pred = np.frombuffer(bytes(listener.got('snet/prediction')[0].data), dtype='<f4')
    expected = first.predict(triplets.I0[:1], triplets.actions[:1])[0]
    np.testing.assert_allclose(pred, expected, atol=1e-5)


def test_ctrl_c_saves_the_model(node_procs, listener, json_status, triplets, tmp_path):
    model_path = tmp_path / 'model.npz'
    _start_learner(node_procs, model_path, train_every=150, min_triplets=150)
    pub = _setup(listener)
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    _publish(listener, pub, _msgs(triplets, n=150))
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_trainings') == 1,
                      60, 'the automatic training', node_procs)
    listener.wait_for(model_path.exists, 10, 'the checkpoint', node_procs)
    model_path.unlink()
    assert node_procs.stop('learner', sig=signal.SIGINT) == 0
    assert SNet.load(model_path).n_actions_ == 81


def test_buffer_is_bounded_and_bad_triplets_are_counted(node_procs, listener, json_status,
                                                        triplets, tmp_path):
    _start_learner(node_procs, tmp_path / 'model.npz', buffer_size=50)
    pub = _setup(listener)
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    _publish(listener, pub, _msgs(triplets, n=120))
    bad = _msgs(triplets, n=1)[0]
    bad.encoding = 'mono8'
    wrong_shape = encode(Header(), np.zeros(9), np.zeros(9), 0, np.zeros(4), (3, 3), 81, 0.5)
    _publish(listener, pub, [bad, wrong_shape])
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_received') == 122,
                      20, '122 received triplets', node_procs)
    status = json_status(listener.got('snet/status'))
    assert status['n_buffer'] == 50 == status['buffer_size']
    assert status['n_malformed'] == 1 and status['n_shape_mismatch'] == 1
    # Train on the buffer, then send action ids the model does not know: identity, no score.
    assert _call(listener, 'snet/train', node_procs).success
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_trainings') == 1,
                      60, 'the training', node_procs)
    actions = json_status(listener.got('snet/status'))['model_actions']
    _publish(listener, pub, _msgs(triplets, n=3, action_offset=actions + 5))
    listener.wait_for(
        lambda: json_status(listener.got('snet/status')).get('n_unknown_actions') == 3, 20,
        'unknown actions counted', node_procs)
    assert node_procs.alive('learner')
