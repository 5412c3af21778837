# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The residual SNet: SNet's fields and predictors learning the change ``i1 - i0``.

On drone flights the paper's SNet, ``i1' = S^T P^a S i0``, loses to "nothing moves": a rank-ns
reconstruction cannot say "almost nothing changed", which is what most ``dt`` steps of a slow
flight show, and with ~500 triplets over ~100 action ids (a median of 2 per id) its per-id
movement fields cannot be learnt. :class:`ResidualSNet` keeps SNet's structure (nonnegative
receptive fields ``S``, movement fields ``M``, canonical predictors ``P_j``) but predicts

    i1' = i0 + S^T (P^a - Q) S i0,      P^a = sum_j M[a, j] P_j,

so that zero predictors are the identity exactly, and a shared ``Q >= 0`` carries the part of
the change all moves have. Optionally (``movement='motion'``) the movement fields are
nonnegative mixtures of smooth features of the continuous move behind each id, ``M = F W``
(:func:`._residual.motion_features`): neighbouring bins of ``(dx, dy, dz, dyaw)`` share
strength, and ids seen rarely or never get their neighbours' prediction.

The fit starts at the identity (all ``P_j`` and ``Q`` zero) and keeps the iteration with the
lowest validation RMSE, the start included.
"""

import logging
import math
import warnings

import numpy as np

from . import _residual
from ._threads import scipy_blas_single_threaded
from .base import PredictorMixin, json_params
from .errors import ConvergenceWarning, ModelFileError
from .persistence import load_npz, save_npz_atomic
from .validation import (
    check_actions,
    check_images,
    check_is_fitted,
    check_random_state,
    check_triplets,
    retina_shape_of,
)

__all__ = ['ResidualSNet', 'action_motion_from']

_LOG = logging.getLogger(__name__)
_KIND = 'snet_ros.ResidualSNet'
_VERSION = 1
# L-BFGS-B iterations on P and Q alone before the joint rounds: at the identity start the
# gradients of S and W vanish (they only act through P), so the joint rounds need a nonzero
# correction to compute their block scales from.
_PQ_STEPS = 60


def action_motion_from(motion, actions, n_actions):
    """Return the mean move of each action id over its triplets, (n_actions, k).

    Ids without a triplet get the zero move.
    """
    motion = np.asarray(motion, dtype=np.float64)
    actions = np.asarray(actions, dtype=np.int64)
    sums = np.zeros((int(n_actions), motion.shape[1]))
    np.add.at(sums, actions, motion)
    counts = np.bincount(actions, minlength=int(n_actions)).astype(np.float64)
    return sums / np.maximum(counts, 1.0)[:, None]


class ResidualSNet(PredictorMixin):
    """SNet predicting the change: ``i1' = i0 + S^T (sum_j M[a, j] P_j - Q) S i0``.

    Parameters
    ----------
    n_sensors : int, default=9
        Receptive fields ``ns`` (rows of ``S``).
    n_motors : int, default=9
        Movement fields ``nm`` (columns of ``M``).
    n_actions : int, optional
        Size of the action space; ``max(actions) + 1`` if None.
    retina_shape : tuple of int, optional
        ``(height, width)``, kept for drawing maps.
    movement : {'free', 'motion'}, default='motion'
        ``'free'``: one nonnegative movement-field row per action id (the paper's ``M``).
        ``'motion'``: ``M = F W`` with ``F`` smooth features of each id's continuous move
        (``action_motion`` in :meth:`fit`) and ``W >= 0`` learnt.
    n_centres : int, default=4
        Gaussian features per motion axis with ``movement='motion'``.
    width : float, default=1.0
        Their width in units of the centre spacing.
    shared : bool, default=True
        Learn the shared ``Q >= 0``; False keeps ``Q = 0`` (then the correction is
        nonnegative).
    alpha : float, default=0.0
        Ridge penalty ``alpha / 2 (||P||^2 + ||Q||^2)`` (in the scale of the summed loss).
    max_iter : int, default=100
        Outer iterations (rounds of ``s_steps`` joint L-BFGS-B iterations, renormalised between).
    patience : int, default=10
    tol : float, default=1e-4
        Stopping rule of :class:`~snet_ros.core.model.SNet`, on the validation RMSE if given.
    s_steps : int, default=20
        Joint L-BFGS-B iterations per outer iteration.
    init : {'correlation', 'partition'}, default='correlation'
        Start of the receptive fields (see :class:`~snet_ros.core.model.SNet`).
    init_noise : float, default=0.01
    random_state : None, int or numpy.random.Generator, default=0
    time_budget_s : float, optional

    Attributes
    ----------
    S_ : ndarray of shape (n_sensors, Ns)
    W_ : ndarray of shape (n_features, n_motors)
        Movement-field weights of the features (``M_ = F_ W_``).
    F_ : ndarray of shape (n_actions, n_features)
        Action features (the identity matrix with ``movement='free'``).
    P_ : ndarray of shape (n_motors, n_sensors, n_sensors)
    Q_ : ndarray of shape (n_sensors, n_sensors)
    action_motion_ : ndarray of shape (n_actions, k) or None
        The move behind each id (``movement='motion'``).
    motion_scale_ : ndarray of shape (k,) or None
    n_pixels_, n_actions_, n_iter_, best_iter_ : int
        ``best_iter_ = 0`` means the identity start was the best.
    stopped_ : bool
    history_ : list of dict
    """

    def __init__(self, n_sensors=9, n_motors=9, *, n_actions=None, retina_shape=None,
                 movement='motion', n_centres=4, width=1.0, shared=True, speed=True, alpha=0.0,
                 max_iter=100, patience=10, tol=1e-4, s_steps=20, init='correlation',
                 init_noise=0.01, random_state=0, time_budget_s=None):
        self.n_sensors = n_sensors
        self.n_motors = n_motors
        self.n_actions = n_actions
        self.retina_shape = retina_shape
        self.movement = movement
        self.n_centres = n_centres
        self.width = width
        self.shared = shared
        self.speed = speed
        self.alpha = alpha
        self.max_iter = max_iter
        self.patience = patience
        self.tol = tol
        self.s_steps = s_steps
        self.init = init
        self.init_noise = init_noise
        self.random_state = random_state
        self.time_budget_s = time_budget_s

    _PARAM_NAMES = ('n_sensors', 'n_motors', 'n_actions', 'retina_shape', 'movement',
                    'n_centres', 'width', 'shared', 'speed', 'alpha', 'max_iter', 'patience',
                    'tol', 's_steps', 'init', 'init_noise', 'random_state', 'time_budget_s')

    def get_params(self):
        """Return the constructor's keyword arguments, JSON-friendly."""
        return json_params(self, self._PARAM_NAMES)

    def _check_params(self, caller):
        for name in ('n_sensors', 'n_motors', 'max_iter', 'patience', 's_steps', 'n_centres'):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                msg = f'{caller}: {name} must be a positive integer, got {value!r}'
                raise ValueError(msg)
        if self.movement not in ('free', 'motion'):
            msg = f"{caller}: movement must be 'free' or 'motion', got {self.movement!r}"
            raise ValueError(msg)
        if self.init not in ('correlation', 'partition'):
            msg = f"{caller}: init must be 'correlation' or 'partition', got {self.init!r}"
            raise ValueError(msg)
        for name in ('alpha', 'tol'):
            if not getattr(self, name) >= 0:
                msg = f'{caller}: {name} must be >= 0, got {getattr(self, name)!r}'
                raise ValueError(msg)
        if not self.width > 0:
            msg = f'{caller}: width must be > 0, got {self.width!r}'
            raise ValueError(msg)

    # -- fitting ----------------------------------------------------------------------------------

    def _features(self, action_motion, caller):
        if self.movement == 'free':
            return np.eye(self.n_actions_), None, None
        if action_motion is None:
            msg = (f"{caller}: movement='motion' needs action_motion (n_actions, k), the move "
                   'behind each action id (e.g. MotionQuantiser.action_motions())')
            raise ValueError(msg)
        return _residual.motion_design(action_motion, self.n_actions_, self.speed,
                                       self.n_centres, self.width, caller)

    def fit(self, I0, I1, actions, validation=None, action_motion=None, callback=None):
        """Fit S, W, P and Q to the triplets ``(I0, I1, actions)``.

        Parameters
        ----------
        I0, I1 : array-like of shape (n, Ns)
        actions : array-like of int of shape (n,)
        validation : tuple (I0_val, I1_val, actions_val), optional
            Drives early stopping and the choice of the kept iteration.
        action_motion : array-like of shape (n_actions, k), optional
            The continuous move behind each action id; needed with ``movement='motion'``.
            Standardised by its per-axis spread over the ids.
        callback : callable, optional
            Called with each iteration's history record.

        Returns
        -------
        self
        """
        caller = 'ResidualSNet.fit'
        self._check_params(caller)
        I0, I1, actions = check_triplets(I0, I1, actions, caller, n_actions=self.n_actions)
        n_actions = int(self.n_actions or actions.max() + 1)
        n_pixels = I0.shape[1]
        if self.n_sensors > n_pixels and self.init == 'correlation':
            msg = (f"{caller}: init='correlation' needs n_sensors <= {n_pixels} pixels, got "
                   f"{self.n_sensors}; use init='partition'")
            raise ValueError(msg)
        self.n_pixels_, self.n_actions_ = n_pixels, n_actions
        F, self.action_motion_, self.motion_scale_ = self._features(action_motion, caller)
        val = None
        if validation is not None:
            if len(validation) != 3:
                msg = f'{caller} (validation): expected (I0_val, I1_val, actions_val)'
                raise ValueError(msg)
            V0, V1, va = check_triplets(*validation, caller, n_pixels=n_pixels,
                                        n_actions=n_actions, suffix='_val')
            val = (V0, V1 - V0, va, _residual.one_hot_t(va, n_actions))
        rng = check_random_state(self.random_state)
        S, W = self._init(I0, F, rng)
        ns, nm = self.n_sensors, self.n_motors
        P, Q = np.zeros((nm, ns, ns)), np.zeros((ns, ns))
        train = (I0, I1 - I0, actions, _residual.one_hot_t(actions, n_actions))
        fitter = _Fitter(F, train, val, float(self.alpha), bool(self.shared))
        best, n_iter, stopped, history = fitter.run(
            [S, W, P, Q], self, callback)
        self.S_, self.W_, self.P_, self.Q_ = best[:4]
        self.best_iter_ = best[4]
        self.F_ = F
        self.n_iter_, self.stopped_, self.history_ = n_iter, stopped, history
        if not stopped:
            msg = (f'ResidualSNet.fit: stopped at max_iter={self.max_iter} before the '
                   'monitored RMSE levelled off; raise max_iter')
            warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        return self

    def _init(self, I0, F, rng):
        ns, nm, n_pixels = self.n_sensors, self.n_motors, I0.shape[1]
        S = self.init_noise * rng.random((ns, n_pixels))
        if self.init == 'correlation':
            from ._init_fields import correlation_partition
            labels = correlation_partition(I0, ns, rng)
        else:
            labels = rng.integers(0, ns, n_pixels)
        S[labels, np.arange(n_pixels)] += 1.0
        S *= math.sqrt(ns) / np.linalg.norm(S)
        nf = F.shape[1]
        W = self.init_noise * rng.random((nf, nm))
        W[np.arange(nf), rng.integers(0, nm, nf)] += 1.0
        W *= math.sqrt(nf) / np.linalg.norm(W)
        return S, W

    # -- prediction -------------------------------------------------------------------------------

    @property
    def M_(self):
        """Movement fields ``F_ W_``, shape (n_actions, n_motors)."""
        check_is_fitted(self, 'S_', 'ResidualSNet.M_')
        return self.F_ @ self.W_

    def predictors(self, actions=None):
        """``P^a = sum_j M[a, j] P_j`` (nonnegative, SNet's flow) for ``actions`` (all if None).

        The correction the model adds is ``S^T (P^a - Q) S i0``; see :meth:`corrections`.
        """
        check_is_fitted(self, 'S_', 'ResidualSNet.predictors')
        D = _residual.action_matrices(self.W_, self.P_, np.zeros_like(self.Q_), self.F_)
        return D if actions is None else D[np.asarray(actions, dtype=np.int64)]

    def corrections(self, actions=None):
        """Return the code-space corrections ``D^a = P^a - Q`` of ``actions`` (all if None)."""
        check_is_fitted(self, 'S_', 'ResidualSNet.corrections')
        D = _residual.action_matrices(self.W_, self.P_, self.Q_, self.F_)
        return D if actions is None else D[np.asarray(actions, dtype=np.int64)]

    def predict(self, I0, actions):
        """Predicted images ``i0 + S^T D^a S i0``, shape (n, Ns)."""
        caller = 'ResidualSNet.predict'
        check_is_fitted(self, 'S_', caller)
        I0 = check_images(I0, 'I0', caller, self.n_pixels_)
        actions = check_actions(actions, 'actions', caller, I0.shape[0], self.n_actions_)
        return _residual.predict(self.S_, self.corrections(), I0, actions)

    def encode(self, I0):
        """Sensor codes ``o = S i``, shape (n, n_sensors)."""
        check_is_fitted(self, 'S_', 'ResidualSNet.encode')
        return check_images(I0, 'I0', 'ResidualSNet.encode', self.n_pixels_) @ self.S_.T

    def parameter_counts(self, threshold=1e-3):
        """``{'all', 'nonzero', 'ge_1e-3'}`` over the learnt S, W, P and Q."""
        check_is_fitted(self, 'S_', 'ResidualSNet.parameter_counts')
        values = np.concatenate([a.ravel() for a in (self.S_, self.W_, self.P_, self.Q_)])
        return {'all': int(values.size), 'nonzero': int(np.count_nonzero(values)),
                'ge_1e-3': int(np.count_nonzero(np.abs(values) >= threshold))}

    @property
    def retina_shape_(self):
        """``(height, width)`` of the retina."""
        check_is_fitted(self, 'S_', 'ResidualSNet.retina_shape_')
        return retina_shape_of(self.retina_shape, self.n_pixels_, 'ResidualSNet')

    # -- persistence ------------------------------------------------------------------------------

    def save(self, path, extra_arrays=None, extra=None):
        """Write the fitted model to ``path`` (npz, atomic, no pickle); see ``SNet.save``."""
        check_is_fitted(self, 'S_', 'ResidualSNet.save')
        arrays = {'S': self.S_, 'W': self.W_, 'F': self.F_, 'P': self.P_, 'Q': self.Q_}
        if self.action_motion_ is not None:
            arrays['action_motion'] = self.action_motion_
            arrays['motion_scale'] = self.motion_scale_
        for name, value in (extra_arrays or {}).items():
            arrays['extra/' + name] = value
        meta = {'n_pixels': self.n_pixels_, 'n_actions': self.n_actions_,
                'n_iter': self.n_iter_, 'best_iter': self.best_iter_,
                'stopped': bool(self.stopped_), 'history': self.history_,
                'user': extra or {}}
        save_npz_atomic(path, arrays, kind=_KIND, version=_VERSION, config=self.get_params(),
                        extra=meta)

    @classmethod
    def load(cls, path, with_extras=False):
        """Read a model written by :meth:`save` (``(model, extra_arrays, extra)`` if asked).

        Raises
        ------
        ModelFileError
            If the file is missing, corrupt, of another kind or version, or its arrays do not
            fit its config.
        """
        arrays, meta = load_npz(path, kind=_KIND, version=_VERSION)
        config, info = meta['config'], meta['extra']
        try:
            model = cls(**config)
            n_pixels, n_actions = int(info['n_pixels']), int(info['n_actions'])
            S, W, F, P, Q = (arrays[k] for k in 'SWFPQ')
        except (KeyError, TypeError) as err:
            msg = f'{path}: incomplete ResidualSNet file ({err})'
            raise ModelFileError(msg) from err
        ns, nm = model.n_sensors, model.n_motors
        expected = {'S': (ns, n_pixels), 'W': (F.shape[1], nm), 'F': (n_actions, F.shape[1]),
                    'P': (nm, ns, ns), 'Q': (ns, ns)}
        for name, arr in zip('SWFPQ', (S, W, F, P, Q)):
            if arr.ndim != len(expected[name]) or arr.shape != expected[name]:
                msg = (f'{path}: array {name} has shape {arr.shape}, expected '
                       f'{expected[name]} for its config')
                raise ModelFileError(msg)
            if not np.all(np.isfinite(arr)) or np.any(arr < 0):
                msg = f'{path}: array {name} has negative, NaN or infinite entries'
                raise ModelFileError(msg)
        model.S_, model.W_, model.F_, model.P_, model.Q_ = (
            np.asarray(a, dtype=np.float64) for a in (S, W, F, P, Q))
        model.action_motion_ = arrays.get('action_motion')
        model.motion_scale_ = arrays.get('motion_scale')
        model.n_pixels_, model.n_actions_ = n_pixels, n_actions
        model.n_iter_ = int(info.get('n_iter', 0))
        model.best_iter_ = int(info.get('best_iter', 0))
        model.stopped_ = bool(info.get('stopped', True))
        model.history_ = list(info.get('history', []))
        if not with_extras:
            return model
        extras = {key[len('extra/'):]: value for key, value in arrays.items()
                  if key.startswith('extra/')}
        return model, extras, info.get('user', {})


class _Fitter:
    """Rounds of block-scaled L-BFGS-B on ``(S, W, P, Q) >= 0`` with early stopping."""

    def __init__(self, F, train, val, alpha, shared):
        self.F, self.train, self.val, self.alpha, self.shared = F, train, val, alpha, shared
        self.n_cells = train[0].shape[0] * train[0].shape[1]

    def loss_grads(self, blocks, data=None, alpha=None):
        X, T, actions, onehot = data or self.train
        S, W, P, Q = blocks
        out = _residual.loss_and_grads(S, W, P, Q, self.F, X, T, actions,
                                       self.alpha if alpha is None else alpha, onehot)
        return out[0], list(out[1:])

    def rmse(self, blocks, data):
        loss, _ = self.loss_grads(blocks, data, alpha=0.0)
        X = data[0]
        return float(np.sqrt(max(2.0 * loss, 0.0) / (X.shape[0] * X.shape[1])))

    def _scales(self, blocks, grads, free):
        """``1 / sqrt(curvature along the gradient)`` per block (a Rayleigh quotient)."""
        scales = []
        for k, (x, g) in enumerate(zip(blocks, grads)):
            norm = float(np.linalg.norm(g))
            if not free[k] or norm == 0:
                scales.append(1.0)
                continue
            d = g / norm
            eps = 1e-4 * max(float(np.linalg.norm(x)), 1e-3)
            moved = [b + eps * d if i == k else b for i, b in enumerate(blocks)]
            g2 = self.loss_grads(moved)[1][k]
            curv = float(np.sum((g2 - g) * d)) / eps
            scales.append(1.0 / math.sqrt(curv) if curv > 0 and math.isfinite(curv) else 1.0)
        return scales

    def minimise(self, blocks, free, n_steps):
        """L-BFGS-B on the ``free`` blocks from ``blocks``; returns the new blocks and loss."""
        from scipy.optimize import Bounds, minimize
        loss0, grads0 = self.loss_grads(blocks)
        scales = self._scales(blocks, grads0, free)
        idx = [k for k in range(4) if free[k]]
        shapes = [blocks[k].shape for k in idx]
        x0 = np.concatenate([blocks[k].ravel() / scales[k] for k in idx])

        def full(x):
            parts = _residual.unpack(x, shapes)
            out = list(blocks)
            for k, part in zip(idx, parts):
                out[k] = part * scales[k]
            return out

        def fun(x):
            loss, grads = self.loss_grads(full(x))
            return loss, np.concatenate([grads[k].ravel() * scales[k] for k in idx])

        with scipy_blas_single_threaded():
            res = minimize(fun, x0, jac=True, method='L-BFGS-B', bounds=Bounds(0.0, np.inf),
                           options={'maxiter': n_steps, 'maxcor': 20, 'ftol': 1e-15,
                                    'gtol': 1e-15})
        return [np.maximum(b, 0.0) for b in full(res.x)], float(res.fun)

    def run(self, blocks, est, callback):
        import time
        start = time.perf_counter()
        s_norm = math.sqrt(est.n_sensors)
        w_norm = float(np.linalg.norm(blocks[1]))
        free = [True, True, True, self.shared]
        history = []
        monitored = self.val if self.val is not None else self.train
        best_metric = self.rmse(blocks, monitored)
        best = [b.copy() for b in blocks] + [0]
        record = {'iter': 0, 'train_rmse': self.rmse(blocks, self.train), 'time_s': 0.0}
        if self.val is not None:
            record['val_rmse'] = best_metric
        history.append(record)
        reference, since_best, stopped, it = best_metric, 0, False, 0
        blocks, _ = self.minimise(blocks, [False, False, True, self.shared], _PQ_STEPS)
        for it in range(1, int(est.max_iter) + 1):
            blocks, loss = self.minimise(blocks, free, int(est.s_steps))
            S, W, P, Q = blocks
            c = np.linalg.norm(W) / w_norm          # gauge: predictions unchanged
            if c > 0:
                W /= c
                P *= c
            c = np.linalg.norm(S) / s_norm
            if c > 0:
                S /= c
                P *= c * c
                Q *= c * c
            record = {'iter': it, 'train_rmse': self.rmse(blocks, self.train),
                      'time_s': time.perf_counter() - start}
            metric = record['train_rmse']
            if self.val is not None:
                metric = record['val_rmse'] = self.rmse(blocks, self.val)
            history.append(record)
            if callback is not None:
                callback(record)
            if metric < best_metric:
                best_metric, best = metric, [b.copy() for b in blocks] + [it]
            if metric < reference * (1.0 - est.tol):
                reference, since_best = metric, 0
            else:
                since_best += 1
                if since_best >= est.patience:
                    stopped = True
                    break
            if est.time_budget_s is not None and record['time_s'] >= est.time_budget_s:
                stopped = True
                break
        return best, it, stopped, history
