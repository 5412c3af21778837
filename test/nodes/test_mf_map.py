# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner's ``snet/mf_map`` over DDS: laid out over the collector's motion axes.

The quantiser file is the collector's (``quantiser_path``, shared by default under
``$ROS_HOME/snet_ros/``); without one the map keeps the id order.
"""

import warnings

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import Image

from snet_ros.core.model import SNet
from snet_ros.io.quantiser import MotionQuantiser
from snet_ros.viz.maps import mf_axes_map, mf_map


def _image(msg):
    rgb = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.step)
    return rgb[:, :3 * msg.width].reshape(msg.height, msg.width, 3)


@pytest.mark.parametrize('with_quantiser', [True, False])
def test_mf_map_follows_the_collectors_quantiser(node_procs, listener, ros_home, tmp_path,
                                                 with_quantiser):
    levels = [np.linspace(-1, 1, 3), np.linspace(-1, 1, 3), np.array([-1.0, 1.0]), np.zeros(1)]
    grid = np.stack(np.meshgrid(*levels, indexing='ij'), axis=-1).reshape(-1, 4)
    quantiser = MotionQuantiser(n_bins=[3, 3, 2, 1]).fit(grid)
    if with_quantiser:       # where the collector keeps it by default
        (ros_home / 'snet_ros').mkdir(parents=True)
        quantiser.save(ros_home / 'snet_ros' / 'quantiser.npz')
    rng = np.random.default_rng(0)
    n = quantiser.n_actions_
    I0 = rng.uniform(size=(4 * n, 25))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')     # a picture, not a model
        model = SNet(3, 3, n_actions=n, retina_shape=(5, 5), max_iter=3).fit(
            I0, np.roll(I0, 1, axis=1), np.tile(np.arange(n), 4))
    model.save(tmp_path / 'model.npz')
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    listener.record(Image, 'snet/mf_map', latched)
    node_procs.start('learner', 'learner_node', {'model_path': str(tmp_path / 'model.npz')})
    listener.wait_for(lambda: listener.got('snet/mf_map'), 30, 'snet/mf_map', node_procs)
    got = _image(listener.got('snet/mf_map')[-1])
    if with_quantiser:
        want = mf_axes_map(model.M_, quantiser.coder_.table_, quantiser.n_bins_)
    else:
        want = mf_map(model.M_, grid_shape=None)
    np.testing.assert_array_equal(got, want)
