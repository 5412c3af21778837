# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Pictures of a fitted SNet.

- :mod:`snet_ros.viz.maps`: RF / MF / flow maps and heat maps as uint8 RGB arrays (numpy and
  OpenCV only; cheap enough for the learner node to publish as ``sensor_msgs/Image``).
- :mod:`snet_ros.viz.debug`: the learner's ``snet/debug_image`` (retina, prediction, residual
  and the exafference score in one upscaled RGB image).
- :mod:`snet_ros.viz.figures`: the paper's figures with matplotlib (Agg, imported lazily).

Everything works on plain arrays (``S``, ``M``, ``P``, retina shape, action grid), never on the
estimator object, so this package does not depend on :mod:`snet_ros.core.model`.
"""
