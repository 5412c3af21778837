# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""kill -9 *while* a checkpoint is being written: the previous file survives, no temp remains.

The write is slowed by the test-only hook of :func:`snet_ros.core.persistence
.write_bytes_atomic`: while the file named by ``SNET_ROS_TEST_WRITE_PAUSE_FILE`` exists, every
atomic write sleeps (for the seconds it holds) between the complete temporary file and the
rename. The test waits for that temporary file to appear, then kills the node with SIGKILL.
The temporary file a kill leaves is removed the next time the file is loaded or saved by any
process (its writer's pid, in its name, is gone): here, when the restarted node resumes.
The nodes are driven black-box, through their topics, services and parameters.
"""

import signal
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from snet_ros.core.persistence import WRITE_PAUSE_ENV
from snet_ros.core.selection import load_model
from snet_ros.io.quantiser import MotionQuantiser
from snet_ros.io.triplet_msg import encode
from snet_ros.sim import ACT_XY, make_environment, make_triplets

pytestmark = pytest.mark.slow
SHAPE = (7, 7)


def _temps(folder, name):
    return sorted(folder.glob(f'.{name}.*.tmp'))


def _pid_alive(pid):
    try:
        stat = open(f'/proc/{pid}/stat').read()
    except FileNotFoundError:
        return False
    return stat.rsplit(')', 1)[1].split()[0] != 'Z'


def _wait(predicate, timeout, what, procs):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    logs = '\n'.join(f'--- {n}\n{procs.log(n)[-3000:]}' for n in procs.procs)
    pytest.fail(f'timed out after {timeout} s waiting for {what}\n{logs}')


def test_kill_9_while_the_learner_writes_its_checkpoint(node_procs, listener, json_status,
                                                        tmp_path):
    env = make_environment('texture', size=96, random_state=0)
    triplets = make_triplets(env, ACT_XY, n_per_action=3, retina_shape=SHAPE, random_state=0)
    model_path, pause = tmp_path / 'model.npz', tmp_path / 'pause'
    params = {'model_path': str(model_path), 'train_every': 100000, 'min_triplets': 10,
              'n_sensors': 4, 'n_motors': 4, 'max_iter': 10, 'status_period_s': 0.3}
    node_procs.start('learner', 'learner_node', params, env={WRITE_PAUSE_ENV: str(pause)})
    listener.record(String, 'snet/status')
    pub = listener.node.create_publisher(Image, 'snet/triplets', QoSProfile(depth=500))
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    for k in range(len(triplets)):
        header = Header(frame_id='camera')
        header.stamp.sec, header.stamp.nanosec = 1000 + k // 2, (k % 2) * 500_000_000
        pub.publish(encode(header, triplets.I0[k], triplets.I1[k], int(triplets.actions[k]),
                           np.zeros(4), SHAPE, 81, 0.5))
        time.sleep(0.002)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_buffer')
                      == len(triplets), 20, 'the buffered triplets', node_procs)
    train = listener.node.create_client(Trigger, 'snet/train')
    assert train.wait_for_service(timeout_sec=20)
    train.call_async(Trigger.Request())
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_trainings') == 1,
                      60, 'the first training and its checkpoint', node_procs)
    before = model_path.read_bytes()
    first = load_model(model_path)
    assert not _temps(tmp_path, 'model.npz')

    # The next checkpoint pauses between its complete temporary file and the rename.
    pause.write_text('60')
    save = listener.node.create_client(Trigger, 'snet/save')
    assert save.wait_for_service(timeout_sec=20)
    save.call_async(Trigger.Request())
    _wait(lambda: _temps(tmp_path, 'model.npz'), 30, 'the checkpoint write', node_procs)
    worker_pid = json_status(listener.got('snet/status'))['worker_pid']
    node_procs.stop('learner', sig=signal.SIGKILL)
    _wait(lambda: not _pid_alive(worker_pid), 10, 'the fit worker to die', node_procs)

    # The previous checkpoint is intact; the killed write left only its temporary file.
    assert model_path.read_bytes() == before
    assert _temps(tmp_path, 'model.npz')
    pause.unlink()

    # A restart resumes from the previous checkpoint and removes the stale temporary file.
    listener.messages['snet/status'].clear()
    node_procs.start('learner2', 'learner_node', params, env={WRITE_PAUSE_ENV: str(pause)})
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('resumed'), 30,
                      'the resumed learner', node_procs)
    assert json_status(listener.got('snet/status'))['n_trainings'] == 1
    assert not _temps(tmp_path, 'model.npz')
    np.testing.assert_array_equal(load_model(model_path).S_, first.S_)


def test_kill_9_while_the_collector_writes_its_quantiser(node_procs, listener, json_status,
                                                         tmp_path):
    # A previous quantiser that has seen only "diagonal" moves (all four axes in step): the
    # random flight soon makes a new bin combination, and the collector saves the grown table.
    v = np.linspace(-1.0, 1.0, 41)[:, None]
    previous = MotionQuantiser(n_bins=4, unknown='new').fit(v * [0.08, 0.08, 0.5, 0.3])
    q_path, pause = tmp_path / 'quantiser.npz', tmp_path / 'pause'
    previous.save(q_path)
    before = q_path.read_bytes()
    pause.write_text('60')
    listener.record(String, 'snet/collector_status')
    params = {'retina_height': 7, 'retina_width': 7, 'quantiser_path': str(q_path),
              'status_period_s': 0.3}
    node_procs.start('collector', 'collector_node', params, env={WRITE_PAUSE_ENV: str(pause)})
    node_procs.start('sim', 'sim_node', {'flight': 'random', 'camera_width': 24,
                                         'camera_height': 24, 'camera_rate_hz': 20.0,
                                         'time_scale': 10.0, 'env_size': 128})
    _wait(lambda: _temps(tmp_path, 'quantiser.npz'), 60, 'the quantiser write', node_procs)
    node_procs.stop('collector', sig=signal.SIGKILL)

    assert q_path.read_bytes() == before
    stale = _temps(tmp_path, 'quantiser.npz')  # what the kill left behind
    assert stale
    pause.unlink()

    # The restarted collector loads the previous quantiser, which clears the stale temp file.
    node_procs.start('collector2', 'collector_node', params, env={WRITE_PAUSE_ENV: str(pause)})
    listener.wait_for(lambda: json_status(listener.got('snet/collector_status')).get(
        'n_triplets', 0) > 0, 60, 'triplets from the restarted collector', node_procs)
    # Checked while it runs: it saves its grown table too, and a stop during such a save may
    # leave a temp of its own (the next start clears it, as here).
    assert not any(path.exists() for path in stale), stale
    node_procs.stop('collector2')
    assert MotionQuantiser.load(q_path).n_actions_ >= previous.n_actions_
