# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""What every predictor in the package shares: ``rmse`` and ``score`` built on ``predict``."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .metrics import rmse

__all__ = ['PredictorMixin', 'json_params']


def json_params(estimator: Any, names: Iterable[str]) -> dict[str, Any]:
    """``estimator``'s constructor arguments ``names`` as a JSON-friendly dict.

    A Generator ``random_state`` becomes None (it cannot be stored) and ``retina_shape`` a list.
    """
    params = {name: getattr(estimator, name) for name in names}
    if isinstance(params.get('random_state'), np.random.Generator):
        params['random_state'] = None
    if params.get('retina_shape') is not None:
        params['retina_shape'] = [int(v) for v in params['retina_shape']]
    return params


class PredictorMixin:
    """Mixin for estimators with ``predict(I0, actions) -> I1'``."""

    def rmse(self, I0: ArrayLike, I1: ArrayLike, actions: ArrayLike) -> float:
        """Test RMSE of eq. (4) on the triplets ``(I0, I1, actions)``."""
        return rmse(self.predict(I0, actions), np.asarray(I1, dtype=np.float64))

    def score(self, I0: ArrayLike, I1: ArrayLike, actions: ArrayLike) -> float:
        """Coefficient of determination R^2 over all pixels (higher is better)."""
        I1 = np.asarray(I1, dtype=np.float64)
        pred = self.predict(I0, actions)
        ss_res = np.sum((I1 - pred) ** 2)
        ss_tot = np.sum((I1 - I1.mean(axis=0)) ** 2)
        return float(1.0 - ss_res / ss_tot) if ss_tot > 0 else float('nan')
