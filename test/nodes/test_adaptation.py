# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Adaptation over the real nodes.

The sim switches environment mid-run, the online learner recovers.

sim (xy flight over 'texture'), collector and learner (``mode: online``, from scratch) run as
three processes over DDS. After the learner has learnt the first environment, the test sets the
sim's ``environment`` parameter to 'dstripes' through the parameter service. The per-frame
residual RMSE (``snet/exafference`` ``point.y``, each prediction made before the model learnt
that triplet) jumps and then comes back down. The criterion is asserted: within 10% of an SNet
fitted offline on the new environment's triplets of the same run, over the last 200 triplets
(which neither model learnt from before predicting them), and reached before those 200.
"""

import json
import warnings

from geometry_msgs.msg import PointStamped
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import String

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.io.triplet_msg import decode

pytestmark = pytest.mark.slow

DT_NS = 500_000_000
N_BEFORE = 700      # scored triplets in the first environment
N_AFTER = 900       # triplets after the switch
WINDOW = 25         # rolling window of the RMSE curve, triplets


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _set_environment(listener, procs, name):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(listener.node, 'sim')
    assert client.wait_for_services(timeout_sec=10)
    future = client.set_parameters([Parameter('environment', value=name)])
    listener.wait_for(future.done, 10, 'set_parameters', procs)
    return future.result().results[0]


def recovery_triplets(curve, target, tolerance=0.10):
    """Index (triplets after the switch) of the end of the first window within the target."""
    for k in range(WINDOW, len(curve) + 1):
        if np.mean(curve[k - WINDOW:k]) <= (1 + tolerance) * target:
            return k
    return None


def test_online_learner_recovers_after_the_sim_switches_environment(node_procs, listener,
                                                                    json_status, tmp_path):
    listener.record(Image, 'snet/triplets', QoSProfile(depth=500))
    listener.record(PointStamped, 'snet/exafference', QoSProfile(depth=500))
    listener.record(String, 'snet/status')
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    listener.record(String, 'sim/environment', latched)
    node_procs.start('sim', 'sim_node', {
        'flight': 'xy', 'camera_width': 32, 'camera_height': 32, 'camera_rate_hz': 20.0,
        'time_scale': 10.0, 'max_step_px': 6.0, 'n_levels': 3, 'env_size': 256,
        'environment': 'texture'})
    node_procs.start('collector', 'collector_node', {'retina_height': 9, 'retina_width': 9,
                                                     'warmup': 50})
    node_procs.start('learner', 'learner_node', {
        'mode': 'online', 'model_path': str(tmp_path / 'online.npz'), 'n_sensors': 6,
        'n_motors': 6, 'online_warmup': 100, 'online_s_every': 25, 'buffer_size': 1000,
        'forgetting': 0.995, 'status_period_s': 0.5})

    def n_scored():
        return len(listener.got('snet/exafference'))

    listener.wait_for(lambda: n_scored() >= N_BEFORE, 150, f'{N_BEFORE} scored triplets',
                      node_procs)
    # A bad name is refused by the parameter callback, with the reason.
    result = _set_environment(listener, node_procs, 'no_such_place')
    assert not result.successful and 'must be one of' in result.reason
    assert _set_environment(listener, node_procs, 'dstripes').successful
    listener.wait_for(lambda: json.loads(listener.got('sim/environment')[-1].data)[
        'environment'] == 'dstripes', 10, 'the switch', node_procs)
    since = json.loads(listener.got('sim/environment')[-1].data)['since_ns']
    listener.wait_for(
        lambda: sum(_stamp_ns(m) >= since for m in listener.got('snet/exafference')) >= N_AFTER,
        150, f'{N_AFTER} triplets after the switch', node_procs)
    status = json_status(listener.got('snet/status'))
    for name in ('sim', 'collector', 'learner'):
        assert node_procs.alive(name), node_procs.log(name)
    node_procs.stop_all()

    triplets = {_stamp_ns(m): decode(m) for m in listener.got('snet/triplets')}
    scored = sorted((_stamp_ns(m), m.point.y) for m in listener.got('snet/exafference'))
    before = np.array([e for t, e in scored if t < since])
    after_t = [t for t, _ in scored if t >= since]
    after = np.array([e for t, e in scored if t >= since])
    tail = [triplets[t] for t in after_t[-200:] if t in triplets]
    patch = float(np.sqrt(np.mean([np.mean((tr.i0.mean() - tr.i1) ** 2) for tr in tail])))

    level_before = float(np.sqrt(np.mean(before[-100:] ** 2)))
    level_after = float(np.sqrt(np.mean(after[-200:] ** 2)))
    jump = float(np.sqrt(np.mean(after[:WINDOW] ** 2)))
    curve = after ** 2
    print(f'\nonline learner over the nodes: RMSE {level_before:.4f} on texture before the '
          f'switch, {jump:.4f} in the first {WINDOW} triplets on dstripes, {level_after:.4f} '
          f'over the last 200 (patch mean {patch:.4f}); {status["mean_update_batch"]:.2f} '
          f'triplets per update call, {status.get("n_dropped_pending")} dropped')
    # Reference: an SNet fitted offline on the new environment's triplets (all but the last
    # 200), scored on the last 200, which the online learner predicted before learning them.
    fit_t = [t for t in after_t[:-200] if t in triplets and t - DT_NS >= since]
    test_t = [t for t in after_t[-200:] if t in triplets]
    n_actions = max(tr.n_actions for tr in triplets.values())
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        offline = SNet(6, 6, n_actions=n_actions, max_iter=100, random_state=0).fit(
            np.stack([triplets[t].i0 for t in fit_t]), np.stack([triplets[t].i1 for t in fit_t]),
            np.array([triplets[t].action for t in fit_t]))
    reference = offline.rmse(np.stack([triplets[t].i0 for t in test_t]),
                             np.stack([triplets[t].i1 for t in test_t]),
                             np.array([triplets[t].action for t in test_t]))
    k_ref = recovery_triplets(curve, reference ** 2, tolerance=0.21)   # 10% on the RMSE
    print(f'offline SNet on {len(fit_t)} dstripes triplets: RMSE {reference:.4f} on the last '
          f'200; the online curve is within 10% of it after {k_ref} triplets')
    blocks = [float(np.sqrt(np.mean(after[i:i + 50] ** 2))) for i in range(0, len(after), 50)]
    print('RMSE per 50 triplets after the switch: ' + ' '.join(f'{b:.3f}' for b in blocks))
    assert jump > 1.15 * level_after         # the switch shows
    assert level_after < patch               # and the new environment is learnt
    # The criterion: as good as the offline SNet to within 10%, and reached in time.
    assert level_after <= 1.10 * reference, (level_after, reference)
    assert k_ref is not None and k_ref <= N_AFTER - 200, k_ref
