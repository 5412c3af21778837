# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Simulated environments, the ActXY/ActRZ protocols and an oracle predictor (paper IV-A)."""

from .environments import ENVIRONMENT_NAMES, get_environment, load_environment, make_environment
from .forward_camera import ForwardCamera, ForwardGeometry
from .oracle import OracleWarpPredictor
from .protocols import (
                        ACT_RZ,
                        ACT_XY,
                        PROTOCOL_NAMES,
                        Protocol,
                        get_protocol,
                        make_splits,
                        make_triplets,
)
from .retina import sample_retina

__all__ = ['ACT_RZ', 'ACT_XY', 'ENVIRONMENT_NAMES', 'PROTOCOL_NAMES', 'ForwardCamera',
           'ForwardGeometry', 'OracleWarpPredictor', 'Protocol', 'get_environment',
           'get_protocol', 'load_environment', 'make_environment', 'make_splits',
           'make_triplets', 'sample_retina']
