# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Files go where ROS puts them: the learner checkpoints under ``$ROS_HOME/snet_ros/``.

``ROS_HOME`` is the test's own folder (the ``ros_home`` fixture); the node runs in ``tmp_path``,
which must stay free of checkpoints.
"""

import numpy as np
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from snet_ros.core.selection import load_model
from snet_ros.io.triplet_msg import encode
from snet_ros.sim import ACT_XY, make_environment, make_triplets

SHAPE = (7, 7)


def test_the_default_checkpoint_lands_under_ros_home_and_is_resumed(node_procs, listener,
                                                                    json_status, ros_home,
                                                                    tmp_path):
    env = make_environment('texture', size=96, random_state=0)
    data = make_triplets(env, ACT_XY, n_per_action=1, retina_shape=SHAPE, random_state=0)
    listener.record(String, 'snet/status')
    pub = listener.node.create_publisher(Image, 'snet/triplets', QoSProfile(depth=100))
    params = {'train_every': 100000, 'n_sensors': 4, 'n_motors': 4, 'max_iter': 10,
              'status_period_s': 0.3}
    node_procs.start('learner', 'learner_node', params)
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    for k in range(len(data)):
        header = Header(frame_id='camera')
        header.stamp.sec = 1000 + k
        pub.publish(encode(header, data.I0[k], data.I1[k], int(data.actions[k]), np.zeros(4),
                           SHAPE, 81, 0.5))
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_buffer')
                      == len(data), 20, 'the buffered triplets', node_procs)
    client = listener.node.create_client(Trigger, 'snet/train')
    assert client.wait_for_service(timeout_sec=20)
    future = client.call_async(Trigger.Request())
    listener.wait_for(future.done, 20, 'snet/train', node_procs)
    assert future.result().success
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_trainings') == 1,
                      60, 'the training', node_procs)
    path = ros_home / 'snet_ros' / 'snet_model.npz'
    listener.wait_for(path.exists, 10, 'the checkpoint under ROS_HOME', node_procs)
    assert load_model(path).n_actions_ == 81
    assert not list(tmp_path.glob('*.npz'))         # nothing in the working directory
    assert json_status(listener.got('snet/status'))['model_path'] == str(path)
    # a restart in another directory finds it: the default does not depend on the cwd
    node_procs.stop('learner')
    listener.messages['snet/status'].clear()
    (tmp_path / 'elsewhere').mkdir()
    node_procs.tmp_path = tmp_path / 'elsewhere'
    node_procs.start('learner', 'learner_node', params)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('resumed'), 20,
                      'the resumed learner', node_procs)
    assert json_status(listener.got('snet/status'))['n_trainings'] == 1
