# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Simulated environments, the ActXY/ActRZ protocols and an oracle predictor (paper IV-A)."""

from .environments import (
    ENVIRONMENT_NAMES,
    GENERATED_NAMES,
    PHOTO_NAMES,
    get_environment,
    load_environment,
    make_environment,
    photo_path,
)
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

__all__ = ['ACT_RZ', 'ACT_XY', 'ENVIRONMENT_NAMES', 'GENERATED_NAMES', 'PHOTO_NAMES',
           'PROTOCOL_NAMES', 'ForwardCamera', 'ForwardGeometry', 'OracleWarpPredictor',
           'Protocol', 'get_environment', 'get_protocol', 'load_environment',
           'make_environment', 'make_splits', 'make_triplets', 'photo_path',
           'sample_retina']
