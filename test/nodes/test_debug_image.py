# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``snet/debug_image`` over DDS: composed only while subscribed, sized and laid out for a viewer.

The learner resumes a model fitted here, so it predicts and scores from the first triplet; the
panels of the received image are cropped out with :func:`snet_ros.viz.debug.debug_layout` and
compared with the triplet's ``i1`` and the model's own prediction.
"""

import warnings

import numpy as np
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String

from snet_ros.core.model import SNet
from snet_ros.io.triplet_msg import encode
from snet_ros.sim import ACT_XY, make_environment, make_triplets
from snet_ros.viz.debug import debug_layout

SHAPE = (7, 7)


@pytest.fixture(scope='module')
def fitted(tmp_path_factory):
    env = make_environment('texture', size=96, random_state=0)
    data = make_triplets(env, ACT_XY, n_per_action=3, retina_shape=SHAPE, random_state=0)
    model = SNet(4, 4, n_actions=81, retina_shape=SHAPE, max_iter=15, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')     # 15 iterations are enough for a picture
        model.fit(data.I0, data.I1, data.actions)
    path = tmp_path_factory.mktemp('debug_model') / 'model.npz'
    model.save(path)
    return path, model, data


def _msg(data, k):
    header = Header(frame_id='camera')
    header.stamp.sec, header.stamp.nanosec = 1000 + k, 0
    i0 = data.I0[k].astype(np.float32)
    i1 = data.I1[k].astype(np.float32)
    return encode(header, i0, i1, int(data.actions[k]), np.zeros(4), SHAPE, 81, 0.5)


def _gray(values):
    return np.round(np.clip(values, 0, 1) * 255).reshape(SHAPE)


def test_debug_image_appears_only_with_a_subscriber_and_shows_the_three_panels(
        node_procs, listener, json_status, fitted):
    path, model, data = fitted
    listener.record(String, 'snet/status')
    pub = listener.node.create_publisher(Image, 'snet/triplets', QoSProfile(depth=100))
    node_procs.start('learner', 'learner_node', {
        'model_path': str(path), 'train_every': 100000, 'status_period_s': 0.3})
    listener.wait_for(lambda: pub.get_subscription_count() >= 1, 20, 'the learner', node_procs)
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('resumed'), 20,
                      'the resumed model', node_procs)
    for k in range(10):
        pub.publish(_msg(data, k))
    listener.wait_for(lambda: json_status(listener.got('snet/status')).get('n_scored') == 10,
                      20, '10 scored triplets', node_procs)
    assert json_status(listener.got('snet/status'))['n_debug_images'] == 0   # nobody looked

    listener.record(Image, 'snet/debug_image', QoSProfile(depth=20))
    listener.wait_for(lambda: listener.node.count_publishers('snet/debug_image') >= 1, 20,
                      'the debug image publisher', node_procs)

    # the learner sees the subscriber once discovery is done; send until the first image
    def sent_and_seen():
        pub.publish(_msg(data, 10))
        return bool(listener.got('snet/debug_image'))
    listener.wait_for(sent_and_seen, 20, 'a debug image', node_procs)
    k = 11
    pub.publish(_msg(data, k))
    listener.wait_for(lambda: any(m.header.stamp.sec == 1000 + k
                                  for m in listener.got('snet/debug_image')),
                      20, 'the debug image of triplet 11', node_procs)
    msg = next(m for m in listener.got('snet/debug_image') if m.header.stamp.sec == 1000 + k)
    layout = debug_layout(SHAPE)
    assert msg.encoding == 'rgb8' and (msg.height, msg.width) == layout.shape
    assert layout.scale >= 4 and msg.width >= 3 * SHAPE[1] * 4
    rgb = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.step)
    rgb = rgb[:, :3 * msg.width].reshape(msg.height, msg.width, 3)
    s = layout.scale

    def panel(name):
        r0, c0, h, w = layout.panels[name]
        return rgb[r0:r0 + h:s, c0:c0 + w:s].astype(np.int64)   # one pixel per retina pixel

    i1 = data.I1[k].astype(np.float32).astype(np.float64)
    i0 = data.I0[k].astype(np.float32).astype(np.float64)
    pred = model.predict(i0[None, :], data.actions[k:k + 1])[0]
    np.testing.assert_allclose(panel('i1')[..., 0], _gray(i1), atol=1)
    np.testing.assert_allclose(panel('prediction')[..., 1], _gray(pred), atol=1)
    res = panel('residual')
    positive = (i1 - pred).reshape(SHAPE) > 0.02
    assert np.all(res[positive][:, 0] == 255)             # red where i1 is brighter
    assert np.all(res[~positive & ((i1 - pred).reshape(SHAPE) < -0.02)][:, 2] == 255)
    r0, c0, h, w = layout.score_box
    assert (rgb[r0:r0 + h, c0:c0 + w] == 255).any()       # the score is written below
    # the status is periodic: wait for one published after the images were counted
    listener.wait_for(lambda: json_status(listener.got('snet/status'))['n_debug_images'] >= 2,
                      20, 'a status counting the debug images', node_procs)
