# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The Sensorimotor Network and its baselines, in pure numpy / scipy (no ROS).

- :class:`SNet`: the paper's model, fitted in batch (:mod:`.model`, solver in :mod:`._solver`).
- :class:`OnlineSNet`: the same model learnt one triplet at a time (:mod:`.online`).
- :class:`LinearNNet`, :class:`TanhNNet`, :class:`IdentityPredictor`,
  :class:`PatchMeanPredictor`: the paper's nets and the trivial predictors (:mod:`.baselines`).
- :class:`Triplets`, :func:`split_blocks`, :func:`rmse`: data, splits and the error measure.
- :class:`ExafferenceScorer`: the exafference score of a frame's residual (:mod:`.exafference`).
- :func:`write_bytes_atomic`, :func:`save_npz_atomic`, :func:`load_npz`: model files.
"""

from .baselines import IdentityPredictor, LinearNNet, PatchMeanPredictor, TanhNNet
from .errors import ConvergenceWarning, ModelFileError, NotFittedError
from .exafference import ExafferenceScore, ExafferenceScorer, residual_rmse
from .metrics import rmse, rmse_per_action, rmse_per_pixel
from .model import SNet
from .online import OnlineSNet
from .persistence import load_npz, save_npz_atomic, write_bytes_atomic
from .splits import Split, split_blocks
from .triplets import Triplets

__all__ = [
    'SNet', 'OnlineSNet',
    'LinearNNet', 'TanhNNet', 'IdentityPredictor', 'PatchMeanPredictor',
    'Triplets', 'Split', 'split_blocks',
    'rmse', 'rmse_per_action', 'rmse_per_pixel',
    'ExafferenceScorer', 'ExafferenceScore', 'residual_rmse',
    'ConvergenceWarning', 'ModelFileError', 'NotFittedError',
    'load_npz', 'save_npz_atomic', 'write_bytes_atomic',
]
