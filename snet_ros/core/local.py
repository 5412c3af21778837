# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""A local residual forward model: each pixel's change from its neighbourhood and the move.

Unlike SNet, which assumes nothing about the sensor layout, :class:`LocalResidual` uses the
retina's rows and columns: it predicts

    i1'[p] = i0[p] + sum_f F[a, f] <K_{b(p), f}, patch_p(i0)>,

where ``patch_p(i0)`` is the ``(2 r + 1) x (2 r + 1)`` neighbourhood of pixel ``p`` (edge
pixels repeated beyond the border), ``F`` the smooth features of the move behind action ``a``
(:func:`snet_ros.core._residual.motion_features`) and ``K_{b, f}`` one kernel per motion
feature and horizontal band ``b(p)`` of the image (bands: the sky, horizon and ground of a
forward camera move differently). A small move of the camera shifts, expands or rotates the
image locally, and the change it causes at a pixel is, to first order, a fixed local filter
of ``i0`` weighted by the move; sharing that filter across the pixels of a band gives
``n_bands x n_features x (2 r + 1)^2`` weights (1575 at the defaults), learnt in closed form
by ridge regression from the ~10^5 pixel values of a few hundred triplets, where SNet's
per-action movement fields see a median of 2 triplets each. With all kernels zero it is the
identity predictor, and the ridge penalty, chosen on the validation set, shrinks towards it.
"""


import numpy as np

from . import _residual
from .base import PredictorMixin, json_params
from .errors import ModelFileError
from .persistence import load_npz, save_npz_atomic
from .validation import (
    check_actions,
    check_images,
    check_is_fitted,
    check_triplets,
    retina_shape_of,
)

__all__ = ['LocalResidual']

_KIND = 'snet_ros.LocalResidual'
_VERSION = 1
# Triplets per chunk of the regression's sums and of predict (bounds their memory).
_CHUNK = 512


class LocalResidual(PredictorMixin):
    """``i1' = i0 + (move-weighted local filters of i0)``, fitted by ridge regression.

    Parameters
    ----------
    retina_shape : tuple of int, optional
        ``(height, width)``; square if None and ``Ns`` is a perfect square.
    n_actions : int, optional
    radius : int, default=2
        Kernel half-size ``r``: ``(2 r + 1)^2`` taps.
    n_bands : int, default=3
        Horizontal bands of the image with kernels of their own (1: shared by all pixels).
    n_centres, width, speed
        Motion features, as :class:`~snet_ros.core.residual.ResidualSNet`.
    alphas : sequence of float, default=(1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1)
        Ridge penalties to try, relative to the mean diagonal of the normal matrix; the one
        with the lowest validation RMSE is kept (the middle one without validation).

    Attributes
    ----------
    kernels_ : ndarray of shape (n_bands, n_features, (2 r + 1)^2)
    F_ : ndarray of shape (n_actions, n_features)
    action_motion_, motion_scale_ : ndarray or None
    alpha_ : float
        The chosen relative penalty.
    n_pixels_, n_actions_, n_iter_, best_iter_ : int
        ``n_iter_`` penalties tried, ``best_iter_`` the chosen one's index.
    stopped_ : bool
        Always True (closed form).
    history_ : list of dict
        Per penalty: ``iter``, ``alpha``, ``train_rmse``, ``val_rmse``.
    """

    def __init__(self, retina_shape=None, n_actions=None, *, radius=2, n_bands=3, n_centres=4,
                 width=1.0, speed=True, alphas=(1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1)):
        self.retina_shape = retina_shape
        self.n_actions = n_actions
        self.radius = radius
        self.n_bands = n_bands
        self.n_centres = n_centres
        self.width = width
        self.speed = speed
        self.alphas = alphas

    _PARAM_NAMES = ('retina_shape', 'n_actions', 'radius', 'n_bands', 'n_centres', 'width',
                    'speed', 'alphas')

    def get_params(self):
        """Return the constructor's keyword arguments, JSON-friendly."""
        params = json_params(self, self._PARAM_NAMES)
        params['alphas'] = [float(a) for a in self.alphas]
        return params

    def _check_params(self, caller):
        for name in ('n_bands', 'n_centres'):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                msg = f'{caller}: {name} must be a positive integer, got {value!r}'
                raise ValueError(msg)
        if not isinstance(self.radius, (int, np.integer)) or self.radius < 0:
            msg = f'{caller}: radius must be a nonnegative integer, got {self.radius!r}'
            raise ValueError(msg)
        alphas = np.asarray(self.alphas, dtype=np.float64).ravel()
        if alphas.size == 0 or not np.all(alphas > 0):
            msg = f'{caller}: alphas must be positive numbers, got {self.alphas!r}'
            raise ValueError(msg)

    def _shape(self, n_pixels, caller):
        return retina_shape_of(self.retina_shape, n_pixels, caller)

    # -- the pieces -------------------------------------------------------------------------------

    def _patches(self, I0):
        """Neighbourhoods of every pixel, (n, Ns, (2 r + 1)^2), edges repeated."""
        H, W = self.retina_shape_
        r = int(self.radius)
        img = I0.reshape(-1, H, W)
        pad = np.pad(img, ((0, 0), (r, r), (r, r)), mode='edge')
        taps = [pad[:, r + dy:r + dy + H, r + dx:r + dx + W]
                for dy in range(-r, r + 1) for dx in range(-r, r + 1)]
        return np.stack(taps, axis=-1).reshape(I0.shape[0], H * W, -1)

    def _bands(self):
        H, W = self.retina_shape_
        return np.repeat(np.arange(H) * int(self.n_bands) // H, W)

    def _features(self, action_motion, caller):
        if action_motion is None:   # no moves known: a constant and one feature per id
            return np.hstack([np.ones((self.n_actions_, 1)), np.eye(self.n_actions_)]), \
                None, None
        return _residual.motion_design(action_motion, self.n_actions_, self.speed,
                                       self.n_centres, self.width, caller)

    def _normal_equations(self, I0, T, actions):
        """Return ``A = Z^T Z`` and ``b = Z^T t`` of the regression, never forming ``Z``.

        Summed over chunks of triplets, so that memory stays ``O(chunk Ns (2 r + 1)^2)``.
        """
        bands = self._bands()
        nb, nf = int(self.n_bands), self.F_.shape[1]
        K = (2 * int(self.radius) + 1) ** 2
        A = np.zeros((nb, nf * K, nf * K))
        b = np.zeros((nb, nf * K))
        for lo in range(0, I0.shape[0], _CHUNK):
            patches = self._patches(I0[lo:lo + _CHUNK])        # (n, Ns, K)
            f = self.F_[actions[lo:lo + _CHUNK]]               # (n, nf)
            for band in range(nb):
                Pb = patches[:, bands == band]                 # (n, p_b, K)
                C = np.einsum('npo,npq->noq', Pb, Pb)          # per-triplet patch Gram
                A[band] += np.einsum('nf,ng,noq->fogq', f, f, C,
                                     optimize=True).reshape(nf * K, -1)
                pt = np.einsum('npo,np->no', Pb, T[lo:lo + _CHUNK, bands == band])
                b[band] += np.einsum('nf,no->fo', f, pt).ravel()
        return A, b

    def _change(self, I0, actions, kernels):
        bands = self._bands()
        per_action = np.einsum('af,bfo->abo', self.F_, kernels)     # (Nm, nb, K)
        out = np.empty(I0.shape)
        for lo in range(0, I0.shape[0], _CHUNK):
            patches = self._patches(I0[lo:lo + _CHUNK])
            k = per_action[actions[lo:lo + _CHUNK]][:, bands]      # (n, Ns, K)
            out[lo:lo + _CHUNK] = np.einsum('npo,npo->np', patches, k)
        return out

    # -- fitting ----------------------------------------------------------------------------------

    def fit(self, I0, I1, actions, validation=None, action_motion=None, callback=None):
        """Fit the kernels by ridge regression, the penalty chosen on ``validation``.

        Parameters
        ----------
        I0, I1 : array-like of shape (n, Ns)
        actions : array-like of int of shape (n,)
        validation : tuple (I0_val, I1_val, actions_val), optional
        action_motion : array-like of shape (n_actions, k), optional
            The move behind each id; without it each id gets a feature of its own.
        callback : callable, optional
            Called with the record of each penalty tried.

        Returns
        -------
        self
        """
        caller = 'LocalResidual.fit'
        self._check_params(caller)
        I0, I1, actions = check_triplets(I0, I1, actions, caller, n_actions=self.n_actions)
        self.n_pixels_ = I0.shape[1]
        self.n_actions_ = int(self.n_actions or actions.max() + 1)
        self.retina_shape_ = self._shape(self.n_pixels_, caller)
        self.F_, self.action_motion_, self.motion_scale_ = self._features(action_motion, caller)
        val = None
        if validation is not None:
            if len(validation) != 3:
                msg = f'{caller} (validation): expected (I0_val, I1_val, actions_val)'
                raise ValueError(msg)
            val = check_triplets(*validation, caller, n_pixels=self.n_pixels_,
                                 n_actions=self.n_actions_, suffix='_val')
        A, b = self._normal_equations(I0, I1 - I0, actions)
        nb, nf = A.shape[0], self.F_.shape[1]
        K = (2 * int(self.radius) + 1) ** 2
        alphas = [float(a) for a in np.asarray(self.alphas, dtype=np.float64).ravel()]
        self.history_, best = [], None
        for i, alpha in enumerate(alphas):
            kernels = np.empty((nb, nf, K))
            for band in range(nb):
                ridge = alpha * max(float(np.mean(np.diag(A[band]))), 1e-12)
                kernels[band] = np.linalg.solve(A[band] + ridge * np.eye(nf * K),
                                                b[band]).reshape(nf, K)
            record = {'iter': i + 1, 'alpha': alpha,
                      'train_rmse': self._rmse_with(kernels, I0, I1, actions)}
            metric = None
            if val is not None:
                metric = record['val_rmse'] = self._rmse_with(kernels, *val)
            self.history_.append(record)
            if callback is not None:
                callback(record)
            chosen = (metric is not None and (best is None or metric < best[0])) or \
                (metric is None and i == len(alphas) // 2)
            if chosen:
                best = (metric, kernels, i + 1, alpha)
        _, self.kernels_, self.best_iter_, self.alpha_ = best
        self.n_iter_, self.stopped_ = len(alphas), True
        return self

    def _rmse_with(self, kernels, I0, I1, actions):
        pred = I0 + self._change(I0, actions, kernels)
        return float(np.sqrt(np.mean((pred - I1) ** 2)))

    # -- prediction -------------------------------------------------------------------------------

    def predict(self, I0, actions):
        """Predicted images, shape (n, Ns)."""
        caller = 'LocalResidual.predict'
        check_is_fitted(self, 'kernels_', caller)
        I0 = check_images(I0, 'I0', caller, self.n_pixels_)
        actions = check_actions(actions, 'actions', caller, I0.shape[0], self.n_actions_)
        return I0 + self._change(I0, actions, self.kernels_)

    def operators(self, actions):
        """Return the linear maps ``i0 -> i1'`` of ``actions`` as (n, Ns, Ns) matrices."""
        check_is_fitted(self, 'kernels_', 'LocalResidual.operators')
        actions = np.asarray(actions, dtype=np.int64)
        eye = np.eye(self.n_pixels_)
        return np.stack([(eye + self._change(eye, np.full(self.n_pixels_, a),
                                             self.kernels_)).T for a in actions])

    # SNet-like views, so that snet-inspect can draw a LocalResidual: every pixel is its own
    # receptive field, the motion features are the movement fields and the per-action operator
    # is the predictor.
    @property
    def S_(self):
        """Identity receptive fields (one per pixel), shape (Ns, Ns)."""
        check_is_fitted(self, 'kernels_', 'LocalResidual.S_')
        return np.eye(self.n_pixels_)

    @property
    def M_(self):
        """The motion features as movement fields, shape (n_actions, n_features)."""
        check_is_fitted(self, 'kernels_', 'LocalResidual.M_')
        return self.F_

    def predictors(self, actions=None):
        """``operators(actions)`` (all ids if None), clipped at 0 like SNet's ``P^a``."""
        ids = np.arange(self.n_actions_) if actions is None else actions
        return np.maximum(self.operators(ids), 0.0)

    def parameter_counts(self, threshold=1e-3):
        """``{'all', 'nonzero', 'ge_1e-3'}`` over the kernels."""
        check_is_fitted(self, 'kernels_', 'LocalResidual.parameter_counts')
        v = self.kernels_.ravel()
        return {'all': int(v.size), 'nonzero': int(np.count_nonzero(v)),
                'ge_1e-3': int(np.count_nonzero(np.abs(v) >= threshold))}

    # -- persistence ------------------------------------------------------------------------------

    def save(self, path, extra_arrays=None, extra=None):
        """Write the fitted model to ``path`` (npz, atomic, no pickle)."""
        check_is_fitted(self, 'kernels_', 'LocalResidual.save')
        arrays = {'kernels': self.kernels_, 'F': self.F_}
        if self.action_motion_ is not None:
            arrays['action_motion'] = self.action_motion_
            arrays['motion_scale'] = self.motion_scale_
        for name, value in (extra_arrays or {}).items():
            arrays['extra/' + name] = value
        meta = {'n_pixels': self.n_pixels_, 'n_actions': self.n_actions_,
                'retina_shape_': list(self.retina_shape_), 'alpha': self.alpha_,
                'n_iter': self.n_iter_, 'best_iter': self.best_iter_,
                'history': self.history_, 'user': extra or {}}
        save_npz_atomic(path, arrays, kind=_KIND, version=_VERSION, config=self.get_params(),
                        extra=meta)

    @classmethod
    def load(cls, path, with_extras=False):
        """Read a model written by :meth:`save` (``(model, extra_arrays, extra)`` if asked)."""
        arrays, meta = load_npz(path, kind=_KIND, version=_VERSION)
        config, info = meta['config'], meta['extra']
        try:
            model = cls(**config)
            kernels, F = arrays['kernels'], arrays['F']
            n_pixels, n_actions = int(info['n_pixels']), int(info['n_actions'])
            shape = tuple(int(v) for v in info['retina_shape_'])
        except (KeyError, TypeError) as err:
            msg = f'{path}: incomplete LocalResidual file ({err})'
            raise ModelFileError(msg) from err
        K = (2 * int(model.radius) + 1) ** 2
        expected = {'kernels': (int(model.n_bands), F.shape[-1], K),
                    'F': (n_actions, F.shape[-1])}
        for name, arr in (('kernels', kernels), ('F', F)):
            if arr.shape != expected[name] or not np.all(np.isfinite(arr)):
                msg = (f'{path}: array {name} has shape {arr.shape} (expected '
                       f'{expected[name]}) or non-finite entries')
                raise ModelFileError(msg)
        if shape[0] * shape[1] != n_pixels:
            msg = f'{path}: retina {shape} does not have {n_pixels} pixels'
            raise ModelFileError(msg)
        model.kernels_, model.F_ = np.asarray(kernels, np.float64), np.asarray(F, np.float64)
        model.action_motion_ = arrays.get('action_motion')
        model.motion_scale_ = arrays.get('motion_scale')
        model.n_pixels_, model.n_actions_, model.retina_shape_ = n_pixels, n_actions, shape
        model.alpha_ = float(info.get('alpha', 0.0))
        model.n_iter_ = int(info.get('n_iter', 0))
        model.best_iter_ = int(info.get('best_iter', 0))
        model.stopped_ = True
        model.history_ = list(info.get('history', []))
        if not with_extras:
            return model
        extras = {key[len('extra/'):]: value for key, value in arrays.items()
                  if key.startswith('extra/')}
        return model, extras, info.get('user', {})
