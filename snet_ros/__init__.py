# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""snet_ros: a robot grows its own artificial retina and a predictive model of its camera.

Layers (imports run one way only): ``nodes -> io -> core``.

- :mod:`snet_ros.core`: the Sensorimotor Network (SNet), baselines and metrics; pure numpy/scipy.
- :mod:`snet_ros.sim`: the paper's simulated environment and the XY / RZ protocols; no ROS.
- :mod:`snet_ros.io`: sensor streams to triplets (images, motion, pairing, quantisation) and
  recordings (bags, CSV); no rclpy.
- :mod:`snet_ros.nodes`: thin ROS 2 nodes over the layers above.
"""

__version__ = '0.1.0'
