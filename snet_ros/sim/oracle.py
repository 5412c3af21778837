# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""A reference predictor that knows each action's true geometry (an upper bound for learners)."""

import numpy as np

from ..core.base import PredictorMixin
from ..core.validation import check_actions, check_images, check_is_fitted, check_triplets
from .protocols import get_protocol
from .retina import bilinear, retina_coords

__all__ = ['OracleWarpPredictor']


class OracleWarpPredictor(PredictorMixin):
    """Predict ``i1`` by warping ``i0`` with the action's true transform.

    For retina pixel ``p`` the source point in ``i0`` is the point the protocol samples for
    ``p`` after the move, expressed in ``i0``'s own pixel grid (``i0`` is taken at angle 0 and
    zoom 1). It is read by bilinear interpolation inside ``i0``; pixels whose source falls
    outside ``i0`` are predicted as the mean of ``i0``. With ActXY the prediction is exact on
    the pixels that stay in view, and only the ``|dx|`` columns and ``|dy|`` rows entering the
    view are wrong.

    Parameters
    ----------
    protocol : {'xy', 'rz'} or Protocol
    retina_shape : tuple of int, default=(15, 15)

    Attributes
    ----------
    n_pixels_ : int
    n_actions_ : int
    """

    def __init__(self, protocol='xy', retina_shape=(15, 15)):
        self.protocol = protocol
        self.retina_shape = retina_shape

    def fit(self, I0, I1, actions, validation=None):
        """Check the data (nothing is learnt) and store ``n_pixels_``, ``n_actions_``.

        Parameters
        ----------
        I0, I1 : ndarray of shape (n_triplets, n_pixels)
        actions : ndarray of int of shape (n_triplets,)
        validation : tuple (I0_val, I1_val, actions_val), optional
            Only checked.

        Returns
        -------
        self
        """
        caller = 'OracleWarpPredictor.fit'
        protocol = get_protocol(self.protocol)
        shape = tuple(int(v) for v in self.retina_shape)
        n_pixels = shape[0] * shape[1]
        check_triplets(I0, I1, actions, caller, n_pixels=n_pixels,
                       n_actions=protocol.n_actions)
        if validation is not None:
            check_triplets(*validation, caller, n_pixels=n_pixels,
                           n_actions=protocol.n_actions, suffix='_val')
        self._protocol = protocol
        self._shape = shape
        self.n_pixels_ = n_pixels
        self.n_actions_ = protocol.n_actions
        return self

    def predict(self, I0, actions):
        """Predicted post-action images.

        Parameters
        ----------
        I0 : ndarray of shape (n, n_pixels)
        actions : ndarray of int of shape (n,)

        Returns
        -------
        I1_pred : ndarray of shape (n, n_pixels)
        """
        caller = 'OracleWarpPredictor.predict'
        check_is_fitted(self, 'n_pixels_', caller)
        I0 = check_images(I0, 'I0', caller, self.n_pixels_)
        actions = check_actions(actions, 'actions', caller, I0.shape[0], self.n_actions_)
        h, w = self._shape
        shift, angle, zoom = self._protocol.transforms(actions)
        # The retina centre of i0 is its pixel (w // 2, h // 2); the move shifts it by `shift`.
        centres = shift + np.array([w // 2, h // 2], dtype=np.float64)
        xs, ys = retina_coords(centres, self._shape, angle, zoom, caller=caller)
        images = I0.reshape(-1, h, w)
        pred = bilinear(images, xs, ys, fill=I0.mean(axis=1))
        return pred.reshape(I0.shape[0], -1)

    def parameter_counts(self, threshold=1e-3):
        """Return all counts as 0: the oracle learns no parameters."""
        return {'all': 0, 'nonzero': 0, 'ge_1e-3': 0}
