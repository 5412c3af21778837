# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Sim, collector and learner as colcon-built executables in three processes over DDS.

One run (module fixture) flies the sim's xy protocol, trains the learner once, then switches the
sim's external object on and off; the tests read what the learner published.
"""

from geometry_msgs.msg import PointStamped
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import String

from snet_ros.core.model import SNet
from snet_ros.io.triplet_msg import decode

pytestmark = pytest.mark.slow

DT_NS = 500_000_000
N_EVAL = 160  # scored triplets collected after the first training


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _image(msg):
    return np.frombuffer(bytes(msg.data), dtype='<f4').reshape(msg.height, msg.width)


@pytest.fixture
def flight_run(node_procs, listener, installed, tmp_path, json_status):
    bin_dir, env = installed
    model_path = tmp_path / 'model.npz'
    for topic in ('snet/triplets', 'snet/prediction'):
        listener.record(Image, topic)
    listener.record(PointStamped, 'snet/exafference')
    listener.record(PointStamped, 'sim/object', QoSProfile(depth=500))
    listener.record(String, 'snet/status')
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    listener.record(Image, 'snet/rf_map', latched)
    # 0.5 s of flight per frame at 20 frames/s: 20 triplets per second of wall time.
    node_procs.start('sim', None, executable=bin_dir / 'sim', env=env, params={
        'flight': 'xy', 'camera_width': 32, 'camera_height': 32, 'camera_rate_hz': 20.0,
        'time_scale': 10.0, 'max_step_px': 6.0, 'n_levels': 3, 'env_size': 256,
        'object_enabled': True, 'object_start_s': 150.0, 'object_on_s': 5.0,
        'object_off_s': 5.0, 'object_size_px': 12, 'object_speed_px_s': 20.0})
    node_procs.start('collector', None, executable=bin_dir / 'collector', env=env, params={
        'retina_height': 9, 'retina_width': 9, 'warmup': 50,
        'quantiser_path': str(tmp_path / 'quantiser.npz')})
    node_procs.start('learner', None, executable=bin_dir / 'learner', env=env, params={
        'model_path': str(model_path), 'train_every': 250, 'min_triplets': 250,
        'n_sensors': 6, 'n_motors': 6, 'max_iter': 200, 'buffer_size': 2000,
        'forms': 'paper'})     # the RF-contiguity check below is about the paper's SNet

    def trained():
        return json_status(listener.got('snet/status')).get('n_trainings', 0) >= 1

    listener.wait_for(trained, 150, 'the first training', node_procs)
    n_before = len(listener.got('snet/exafference'))
    listener.wait_for(lambda: len(listener.got('snet/exafference')) >= n_before + N_EVAL, 90,
                      f'{N_EVAL} scored triplets', node_procs)
    for name in ('sim', 'collector', 'learner'):
        assert node_procs.alive(name), node_procs.log(name)
    node_procs.stop_all()
    scores = listener.got('snet/exafference')[n_before:]
    return {
        'triplets': {_stamp_ns(m): decode(m) for m in listener.got('snet/triplets')},
        'predictions': {_stamp_ns(m): _image(m).reshape(-1)
                        for m in listener.got('snet/prediction')},
        'scores': {_stamp_ns(m): m.point.x for m in scores},
        'object': {_stamp_ns(m): m.point.z > 0.5 for m in listener.got('sim/object')},
        'rf_maps': listener.got('snet/rf_map'),
        'status': json_status(listener.got('snet/status')),
        'model_path': model_path,
    }


def test_three_installed_nodes_learn_predict_and_score_exafference(flight_run):
    run = flight_run
    stamps = sorted(run['scores'])
    obj = run['object']
    labels = np.array([obj.get(t, False) or obj.get(t - DT_NS, False) for t in stamps])
    scores = np.array([run['scores'][t] for t in stamps])

    # Predictions on new, object-free frames beat the identity and the patch mean.
    clean = [t for t, lab in zip(stamps, labels) if not lab]
    assert len(clean) >= 30
    I1 = np.stack([run['triplets'][t].i1 for t in clean])
    I0 = np.stack([run['triplets'][t].i0 for t in clean])
    pred = np.stack([run['predictions'][t] for t in clean])
    rmse = float(np.sqrt(np.mean((pred - I1) ** 2)))
    identity = float(np.sqrt(np.mean((I0 - I1) ** 2)))
    patch_mean = float(np.sqrt(np.mean((I0.mean(axis=1, keepdims=True) - I1) ** 2)))
    print(f'\nRMSE on {len(clean)} new frames: SNet {rmse:.4f}, identity {identity:.4f}, '
          f'patch mean {patch_mean:.4f}')
    assert rmse < identity
    assert rmse < patch_mean

    # The exafference score separates frames with the external object from frames without.
    assert 10 <= labels.sum() <= len(labels) - 10
    auc = _roc_auc(scores, labels)
    print(f'exafference ROC AUC {auc:.3f} on {len(labels)} frames ({labels.sum()} with object)')
    assert auc >= 0.9

    # The published RF map is an rgb8 image of the checkpointed model's 9x9 retina (16 px per
    # pixel). Whether one training's RFs are contiguous is a rate, not a certainty (about 9 in
    # 10 at this size): test/experiments/test_contiguity.py asserts it over a fixed number.
    assert run['rf_maps'] and run['rf_maps'][-1].encoding == 'rgb8'
    assert (run['rf_maps'][-1].height, run['rf_maps'][-1].width) == (9 * 16, 9 * 16)
    model = SNet.load(run['model_path'])
    assert model.S_.shape == (6, 81) and model.retina_shape_ == (9, 9)


def _roc_auc(scores, labels):
    """Mann-Whitney AUC: P(score of a positive > score of a negative), ties count half."""
    pos, neg = scores[labels], scores[~labels]
    greater = (pos[:, None] > neg[None, :]).sum()
    ties = (pos[:, None] == neg[None, :]).sum()
    return float((greater + 0.5 * ties) / (len(pos) * len(neg)))
