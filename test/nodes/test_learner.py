# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner node: checkpoints, shutdown, the buffer and online mode.

Checkpoints survive kill -9 (the fit worker dies with it), Ctrl-C saves and stops the worker,
the buffer is bounded; online mode learns and grows new actions.
"""

import signal
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from snet_ros.core.model import SNet
from snet_ros.io.triplet_msg import encode
from snet_ros.sim import ACT_XY, make_environment, make_triplets

SHAPE = (7, 7)


@pytest.fixture(scope='module')
def triplets():
    env = make_environment('texture', size=96, random_state=0)
    return make_triplets(env, ACT_XY, n_per_action=4, retina_shape=SHAPE, random_state=0)


def _pid_alive(pid):
    try:
        stat = open(f'/proc/{pid}/stat').read()
    except FileNotFoundError:
        return False
    return stat.rsplit(')', 1)[1].split()[0] != 'Z'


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
                'n_sensors': 4, 'n_motors': 4, 'max_iter': 20, 'status_period_s': 0.3,
                'forms': 'paper'}     # these tests read the checkpoint as the paper's SNet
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
                                    Parameter('patience', value=100000),
                                    Parameter('plateau_tol', value=0.0)])
    listener.wait_for(future.done, 10, 'set_parameters', node_procs)
    assert all(r.successful for r in future.result().results)
    assert _call(listener, 'snet/train', node_procs).success
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('training'), 20,
                      'the second training to run', node_procs)
    time.sleep(1.0)
    worker_pid = json_status(listener.got('snet/status'))['worker_pid']
    assert _pid_alive(worker_pid)
    node_procs.stop('learner', sig=signal.SIGKILL)
    assert model_path.read_bytes() == before  # untouched, not half-written
    # the fit worker process dies with the learner
    listener.wait_for(lambda: not _pid_alive(worker_pid), 10, 'the worker to exit', node_procs)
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
    worker_pid = json_status(listener.got('snet/status'))['worker_pid']
    assert node_procs.stop('learner', sig=signal.SIGINT) == 0
    assert SNet.load(model_path).n_actions_ == 81
    assert not _pid_alive(worker_pid)  # stopped by the learner's shutdown
    # the exit log line is written while ROS still runs, so it reaches rosout too
    log = node_procs.log('learner')
    assert 'on exit: saved to' in log and 'Failed to publish log message' not in log, log[-3000:]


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


# -- online mode ----------------------------------------------------------------------------------

KEEP = [0, 4, 8, 36, 40, 44, 72, 76, 80]   # 9 of the 81 ActXY moves, as ids 0..8


@pytest.fixture(scope='module')
def stripes():
    env = make_environment('dstripes', size=96, random_state=0)
    data = make_triplets(env, ACT_XY, n_per_action=40, retina_shape=SHAPE, random_state=0)
    keep = np.isin(data.actions, KEEP)
    order = np.random.default_rng(0).permutation(int(keep.sum()))
    actions = np.searchsorted(KEEP, data.actions[keep])[order]
    return data.I0[keep][order], data.I1[keep][order], actions


def _online_msgs(I0, I1, actions, start, n_actions):
    out = []
    for k in range(len(actions)):
        header = Header(frame_id='camera')
        header.stamp.sec, header.stamp.nanosec = divmod((start + k) * 500_000_000, 10**9)
        motion = np.array([actions[k] % 3, actions[k] // 3, 0, 0], dtype=np.float64)
        out.append(encode(header, I0[k], I1[k], int(actions[k]), motion, SHAPE, n_actions,
                          0.5))
    return out


def _start_online(procs, model_path, **params):
    return _start_learner(procs, model_path, mode='online', online_warmup=30,
                          online_s_every=20, buffer_size=500, checkpoint_every=100, **params)


def _predictions(listener):
    return {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec:
            np.frombuffer(bytes(m.data), dtype='<f4') for m in listener.got('snet/prediction')}


def test_online_mode_learns_from_each_triplet_checkpoints_and_resumes(
        node_procs, listener, json_status, stripes, tmp_path):
    from snet_ros.core.online import OnlineSNet

    I0, I1, actions = stripes
    n = len(actions)
    model_path = tmp_path / 'online.npz'
    _start_online(node_procs, model_path, online_refine_every=10)
    pub = _setup(listener)
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    _publish(listener, pub, _online_msgs(I0, I1, actions, 0, 9), pause=0.01)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_updated') == n,
                      60, f'{n} triplets learnt', node_procs)
    # every triplet gets a prediction, and the publisher keeps a burst's worth of them
    listener.wait_for(lambda: len(listener.got('snet/prediction')) == n, 10,
                      f'{n} predictions', node_procs)
    status = json_status(listener.got('snet/status'))
    assert status['n_predicted'] == n
    assert status['mode'] == 'online' and status['online']['ready']
    # Frames are scored once the first online model is ready: after the 30-triplet warm-up plus
    # the worker's first fit, which on a loaded 2-core machine lets ~100 of 360 triplets pass.
    assert status['n_trainings'] == 0 and status['n_scored'] >= n // 2
    # Each prediction was made before the model learnt its triplet (test-then-train).
    preds = _predictions(listener)
    last = range(n - 100, n)
    pred = np.stack([preds[k * 500_000_000] for k in last])
    rmse = float(np.sqrt(np.mean((pred - I1[n - 100:]) ** 2)))
    patch = float(np.sqrt(np.mean((I0[n - 100:].mean(axis=1, keepdims=True)
                                   - I1[n - 100:]) ** 2)))
    print(f"\nonline, last 100 of {n} triplets: RMSE {rmse:.4f}, patch mean {patch:.4f}; "
          f"update p50 {status['update_ms_p50']:.2f} ms, p99 {status['update_ms_p99']:.2f} ms "
          f"per call ({status['mean_update_batch']:.2f} triplets per call)")
    assert rmse < 0.8 * patch
    # idle-time refinement (online_refine_every, off by default) ran between updates
    assert status['n_refine_rounds'] >= 1 and status['refine_ms_p50'] > 0

    # snet/save writes the online model (buffer included); a restart resumes from it.
    assert _call(listener, 'snet/save', node_procs).success
    saved = OnlineSNet.load(model_path)
    assert saved.n_seen_ == n and saved.n_actions_ == 9
    assert not _call(listener, 'snet/train', node_procs).success   # refused online
    node_procs.stop('learner', sig=signal.SIGKILL)
    listener.messages['snet/status'].clear()
    _start_online(node_procs, model_path)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('resumed'), 30,
                      'the resumed online learner', node_procs)
    status = json_status(listener.got('snet/status'))
    assert status['online']['source'] == 'online checkpoint'
    assert status['online']['n_seen'] == n and status['model_actions'] == 9


def test_online_mode_gives_a_new_action_id_its_own_row(node_procs, listener, json_status,
                                                       stripes, tmp_path):
    from snet_ros.core.online import OnlineSNet

    I0, I1, actions = stripes
    model_path = tmp_path / 'online.npz'
    _start_online(node_procs, model_path)
    pub = _setup(listener)
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    first = actions[:150] != 8                   # action 8 has not been seen yet: ids 0..7
    kept = np.flatnonzero(first)
    _publish(listener, pub, _online_msgs(I0[kept], I1[kept], np.minimum(actions[kept], 7),
                                         0, 8), pause=0.01)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('model_actions') == 8,
                      60, 'an 8-action online model', node_procs)
    # Mid-stream the collector's quantiser adds id 8 (and says n_actions = 9).
    new = np.flatnonzero(actions == 8)[:5]
    _publish(listener, pub, _online_msgs(I0[new], I1[new], actions[new], 1000, 9), pause=0.2)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('model_actions') == 9,
                      30, 'the grown model', node_procs)
    status = json_status(listener.got('snet/status'))
    assert status['n_grown_actions'] == 1
    assert status['online']['grown_actions'][0]['action'] == 8
    assert status['n_unknown_actions'] >= 1          # predicted as identity until it had a row
    assert node_procs.alive('learner')
    assert _call(listener, 'snet/save', node_procs).success
    model = OnlineSNet.load(model_path)
    assert model.M_.shape[0] == 9 and model.grown_actions_[0]['action'] == 8
