# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Exafference score: how much of a frame's change the robot's own movement does not explain.

For a frame with residual ``r = i1 - i1'`` (``Ns`` pixels, ``i1'`` the model's prediction) the
score is

    s = rmse(r) / L,    rmse(r) = sqrt(mean(r ** 2)),

with ``L`` a running estimate of the residual RMSE of *self-caused* frames. ``L`` starts at a
level the caller sets (the learner uses the validation RMSE of the last training, or the online
model's prequential RMSE); without one, the first frame sets ``L = rmse(r)`` (score 1). Each
frame with ``s < threshold`` then updates

    L <- (1 - alpha) * L + alpha * rmse(r),

and frames at or above the threshold (probably something else moving) leave ``L`` alone, so a
passing object cannot teach the scorer that it is normal. ``s`` is about 1 for frames the
movement explains and large when something the movement does not explain changed the image.
"""

import math
from typing import NamedTuple, Optional

import numpy as np

__all__ = ['ExafferenceScore', 'ExafferenceScorer', 'residual_rmse']


def residual_rmse(residual) -> float:
    """``sqrt(mean(residual ** 2))`` of one frame's residual, array-like of shape (Ns,)."""
    r = np.asarray(residual, dtype=np.float64)
    if r.size == 0:
        msg = 'residual_rmse (residual): got an empty array'
        raise ValueError(msg)
    if not np.all(np.isfinite(r)):
        msg = 'residual_rmse (residual): contains NaN or inf'
        raise ValueError(msg)
    return float(np.sqrt(np.mean(r ** 2)))


class ExafferenceScore(NamedTuple):
    """One scored frame.

    Attributes
    ----------
    score : float
        ``rmse / level``.
    rmse : float
        Residual RMSE of the frame.
    level : float
        The self-caused level ``L`` the frame was divided by (before its own update).
    updated : bool
        Whether the frame updated ``L`` (``score < threshold``).
    """

    score: float
    rmse: float
    level: float
    updated: bool


def _check_alpha(alpha):
    alpha = float(alpha)
    if not 0.0 <= alpha <= 1.0:
        msg = f'ExafferenceScorer (alpha): expected a value in [0, 1], got {alpha!r}'
        raise ValueError(msg)
    return alpha


def _check_threshold(threshold):
    threshold = float(threshold)
    if not (math.isfinite(threshold) and threshold > 0.0):
        msg = f'ExafferenceScorer (threshold): expected a finite value > 0, got {threshold!r}'
        raise ValueError(msg)
    return threshold


class ExafferenceScorer:
    """Running self-caused residual level ``L`` and the score ``rmse(r) / L`` of each frame.

    Parameters
    ----------
    alpha : float in [0, 1], default=0.05
        Update rate of ``L`` (0 keeps the start level; 1 follows the last self-caused frame).
    threshold : float > 0, default=3.0
        Frames scoring at or above it do not update ``L``.
    level : float, optional
        Start level; ``None`` (or <= 0) lets the first scored frame set it.

    Attributes
    ----------
    level_ : float or None
        The current ``L``.
    n_updates_ : int
        Frames that updated ``L`` since the level was last set.
    """

    def __init__(self, alpha: float = 0.05, threshold: float = 3.0,
                 level: Optional[float] = None):
        self.alpha = _check_alpha(alpha)
        self.threshold = _check_threshold(threshold)
        self.set_level(level)

    def set_level(self, level: Optional[float]) -> None:
        """Restart ``L`` from ``level`` (``None`` or <= 0: from the next frame's RMSE)."""
        ok = level is not None and math.isfinite(float(level)) and float(level) > 0.0
        self.level_ = float(level) if ok else None
        self.n_updates_ = 0

    def configure(self, alpha: float, threshold: float) -> None:
        """Change ``alpha`` and ``threshold`` (checked) without touching ``L``."""
        self.alpha = _check_alpha(alpha)
        self.threshold = _check_threshold(threshold)

    def score(self, residual, update: bool = True) -> ExafferenceScore:
        """Score one frame's residual (array-like of shape (Ns,)) and update ``L``.

        With ``update=False`` the frame is scored against ``L`` but never changes it (the
        learner uses that for a frame predicted by a model that was replaced meanwhile).
        An all-zero residual with no level yet gives ``L = 1`` rather than a division by 0.
        """
        err = residual_rmse(residual)
        level = self.level_ if self.level_ is not None else (err or 1.0)
        s = err / level
        updated = bool(update and s < self.threshold)
        if updated:
            self.level_ = (1.0 - self.alpha) * level + self.alpha * err
            self.n_updates_ += 1
        elif self.level_ is None and update:
            self.level_ = level
        return ExafferenceScore(float(s), err, float(level), updated)
