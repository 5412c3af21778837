# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Baseline predictors of the paper's model comparison (section IV-B, Tables I and II).

* :class:`LinearNNet` -- the one-hidden-layer network of eq. (1) with ``f`` the identity
  (the paper's "NNet"), trained to its exact global optimum in closed form.
* :class:`TanhNNet` -- the same network with ``f = tanh`` (the paper's "nNNet"), trained by
  full-batch L-BFGS with early stopping on the validation RMSE.
* :class:`IdentityPredictor` (``i1' = i0``) and :class:`PatchMeanPredictor`
  (``i1' = mean(i0)``) -- parameter-free references any learnt model should beat.

Eq. (1): with ``z = [i0; q; 1]`` (``q`` the one-hot action, length ``Nm``),

    i1' = W2^T [f(W1^T z); 1],   W1 : (Ns + Nm + 1, n_hidden),   W2 : (n_hidden + 1, Ns),

which for ``Ns = 225``, ``Nm = 81``, ``n_hidden = 9`` has 307 * 9 + 10 * 225 = 5013 parameters.
Internally rows of ``I0`` are samples, so the hidden layer is ``H = f(Z @ W1)`` and the output
``H1 @ W2`` with ``Z = [I0, Q, 1]``, ``H1 = [H, 1]``.
"""

from __future__ import annotations

import logging
import os
from typing import Self
import warnings

import numpy as np
from numpy.typing import ArrayLike
import scipy.linalg
import scipy.optimize

from ._threads import scipy_blas_single_threaded
from .base import PredictorMixin, json_params
from .errors import ConvergenceWarning
from .metrics import rmse
from .persistence import load_npz, save_npz_atomic
from .validation import (
    check_actions,
    check_images,
    check_is_fitted,
    check_random_state,
    check_triplets,
)

__all__ = ['LinearNNet', 'TanhNNet', 'IdentityPredictor', 'PatchMeanPredictor']

logger = logging.getLogger(__name__)

_FORMAT_VERSION = 1
# Pre-activation std of each hidden unit when TanhNNet starts from the linear optimum: small
# enough that tanh is close to linear (tanh(x) = x (1 - x^2 / 3 + ...)), large enough that the
# gradient is not squeezed by 1/eps-sized output weights.
_LINEAR_INIT_SCALE = 0.3


# ---------------------------------------------------------------------------------------------
# the math: private functions on arrays

def _forward(W1, W2, I0, actions, activation):
    """Eq. (1) for a batch; return ``(H, I1_pred)``, H of shape (n, n_hidden)."""
    n_pixels = I0.shape[1]
    A = I0 @ W1[:n_pixels] + W1[n_pixels:-1][actions] + W1[-1]
    H = np.tanh(A) if activation == 'tanh' else A
    return H, H @ W2[:-1] + W2[-1]


def _fit_linear_nnet(I0, I1, actions, n_actions, n_hidden):
    """Exact global minimiser of eq. (1) with ``f`` the identity; return ``(W1, W2)``.

    The network's map is affine, ``i1' = B^T i0 + c_q``, of rank <= n_hidden after removing
    the output bias. Over all such maps the squared error splits (Pythagoras) into the
    unconstrained OLS error plus ``||Yc_hat - Xc C||^2``, whose rank-constrained minimiser is
    the projection of the centred OLS fitted values ``Yc_hat`` onto their top ``n_hidden``
    principal directions ``V`` (Eckart-Young): reduced-rank regression.

    The one-hot columns of ``q`` are collinear with the bias, so the OLS is solved with the
    action offsets eliminated: centre ``I0`` and ``I1`` within each action, solve
    ``B = lstsq(I0_w, I1_w)``, then ``c_a = mean_a(I1) - mean_a(I0) B``. Actions absent from
    the data get the offset of the pooled means.

    The factorisation is ``W1 = [B V; (c - mean(I1)) V; 0]``, ``W2 = [V^T; mean(I1)]``, so the
    hidden units are the centred fitted values' principal components.
    """
    n, n_pixels = I0.shape
    counts = np.bincount(actions, minlength=n_actions)
    seen = counts > 0
    order = np.argsort(actions, kind='stable')
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])[seen]
    mean0 = np.zeros((n_actions, n_pixels))
    mean1 = np.zeros((n_actions, n_pixels))
    mean0[seen] = np.add.reduceat(I0[order], starts, axis=0) / counts[seen, None]
    mean1[seen] = np.add.reduceat(I1[order], starts, axis=0) / counts[seen, None]
    # OLS of the within-action centred data through a thin QR, U = Q R: the solutions of
    # min ||U B - Y_w|| are those of min ||R B - Q^T Y_w||, so the min-norm lstsq on the small
    # R gives the min-norm OLS even when U is rank deficient, and the fitted values' Gram
    # matrix is (R B)^T (R B) without forming U B.
    Q, R = scipy.linalg.qr(I0 - mean0[actions], mode='economic', check_finite=False)
    QtY = Q.T @ (I1 - mean1[actions])
    B = scipy.linalg.lstsq(R, QtY, lapack_driver='gelsd', check_finite=False)[0]
    y_mean = I1.mean(axis=0)
    offsets = np.empty((n_actions, n_pixels))
    offsets[seen] = mean1[seen] - mean0[seen] @ B
    offsets[~seen] = y_mean - I0.mean(axis=0) @ B
    # centred fitted values: within part U B plus the between part mean1[a] - y_mean; the
    # within part sums to zero over each action, so the two are orthogonal
    RB = R @ B
    between = mean1[seen] - y_mean
    gram = RB.T @ RB + (between * counts[seen, None]).T @ between
    eigval, eigvec = np.linalg.eigh(gram)
    k = min(n_hidden, n_pixels)
    V = np.zeros((n_pixels, n_hidden))
    V[:, :k] = eigvec[:, ::-1][:, :k]
    W1 = np.vstack([B @ V, (offsets - y_mean) @ V, np.zeros((1, n_hidden))])
    W2 = np.vstack([V.T, y_mean])
    return W1, W2


def _tanh_loss_grad(theta, I0, actions, n_actions, Y, n_hidden, yy=None, I0_t=None):
    """Loss ``L = 1/2 sum_(k,p) (i1'_(k,p) - i1_(k,p))^2`` of eq. (1), f = tanh, and dL/dtheta.

    ``theta`` is ``[W1.ravel(), W2.ravel()]``. ``yy = sum(Y**2)`` and ``I0_t``, a contiguous
    copy of ``I0.T``, may be passed precomputed (they speed up repeated calls).

    Backpropagation with the residual ``R = H1 W2 - Y`` (``H1 = [H, 1]``): ``dW2 = H1^T R``,
    ``dA = (R W2[:-1]^T) * (1 - H^2)``, ``dW1 = [I0, Q, 1]^T dA``. ``R`` (n x Ns) is never
    formed: with ``G = H1^T H1`` and ``C = H1^T Y``, ``L = 1/2 (yy - 2 <W2, C> + <W2, G W2>)``,
    ``dW2 = G W2 - C`` and ``R W2[:-1]^T = H1 (W2 W2[:-1]^T) - Y W2[:-1]^T``. The one-hot
    ``Q`` is never formed either: its rows of ``W1`` are gathered by action id, and their
    gradient is a per-action sum (``bincount``).
    """
    n_pixels = I0.shape[1]
    n_in = n_pixels + n_actions + 1
    W1 = theta[:n_in * n_hidden].reshape(n_in, n_hidden)
    W2 = theta[n_in * n_hidden:].reshape(n_hidden + 1, Y.shape[1])
    if yy is None:
        yy = float(np.vdot(Y, Y))
    if I0_t is None:
        I0_t = np.ascontiguousarray(I0.T)
    H = np.tanh(I0 @ W1[:n_pixels] + W1[n_pixels:-1][actions] + W1[-1])
    H1 = np.hstack([H, np.ones((H.shape[0], 1))])
    C = H1.T @ Y
    GW2 = (H1.T @ H1) @ W2
    loss = 0.5 * max(yy - 2.0 * float(np.vdot(W2, C)) + float(np.vdot(W2, GW2)), 0.0)
    W2h = W2[:-1]
    dA = (H1 @ (W2 @ W2h.T) - Y @ W2h.T) * (1.0 - H * H)
    g_act = np.stack([np.bincount(actions, weights=dA[:, j], minlength=n_actions)
                      for j in range(n_hidden)], axis=1)
    g1 = np.vstack([I0_t @ dA, g_act, dA.sum(axis=0)])
    return loss, np.concatenate([g1.ravel(), (GW2 - C).ravel()])


def _init_from_linear(I0, I1, actions, n_actions, n_hidden):
    """Start tanh's net from the linear optimum, scaled into tanh's near-linear regime.

    Hidden unit j's input weights are scaled by ``eps_j = s / std_j`` (its pre-activation's
    std over the data becomes ``s``; the linear optimum's hidden units have zero mean), and the
    output layer is then the least-squares solution given the hidden activations. As
    ``tanh(eps a) / eps -> a`` this starts within ``O(s^2)`` of the linear optimum's error.
    """
    W1, _ = _fit_linear_nnet(I0, I1, actions, n_actions, n_hidden)
    A, _ = _forward(W1, np.zeros((n_hidden + 1, I1.shape[1])), I0, actions, 'linear')
    std = A.std(axis=0)
    eps = np.where(std > 1e-12, _LINEAR_INIT_SCALE / np.maximum(std, 1e-300), 1.0)
    W1 = W1 * eps
    H1 = np.hstack([np.tanh(A * eps), np.ones((I0.shape[0], 1))])
    W2 = scipy.linalg.lstsq(H1, I1, check_finite=False)[0]
    return W1, W2


def _init_random(n_in, n_hidden, n_out, y_mean, rng):
    """Glorot-uniform weights, zero hidden biases, output bias at the mean target image."""
    r1 = np.sqrt(6.0 / (n_in - 1 + n_hidden))
    r2 = np.sqrt(6.0 / (n_hidden + n_out))
    W1 = np.vstack([rng.uniform(-r1, r1, (n_in - 1, n_hidden)), np.zeros((1, n_hidden))])
    W2 = np.vstack([rng.uniform(-r2, r2, (n_hidden, n_out)), y_mean[None, :]])
    return W1, W2


def _fit_tanh_nnet(I0, I1, actions, n_actions, W1, W2, validation, max_iter, tol, patience,
                   check_every):
    """Full-batch L-BFGS-B on eq. (1) with f = tanh, in chunks, early-stopped on validation.

    Returns ``(W1, W2, n_iter, history, reason)``; ``reason`` is ``'converged'``,
    ``'early_stopped'`` or ``'max_iter'``.
    """
    n_hidden = W1.shape[1]
    n_w1 = W1.size
    shape1, shape2 = W1.shape, W2.shape
    I0_t = np.ascontiguousarray(I0.T)
    n = I0.shape[0]
    options = {'maxiter': check_every, 'maxfun': 4 * check_every + 20, 'ftol': tol,
               'gtol': tol * n, 'maxcor': 20}

    def unpack(theta):
        return theta[:n_w1].reshape(shape1), theta[n_w1:].reshape(shape2)

    def evaluate(theta, n_iter, loss):
        w1, w2 = unpack(theta)
        entry = {'iter': int(n_iter), 'loss': float(loss),
                 'train_rmse': float(np.sqrt(2.0 * loss / I1.size))}
        if validation is not None:
            entry['val_rmse'] = rmse(_forward(w1, w2, validation[0], validation[2], 'tanh')[1],
                                     validation[1])
        return entry

    theta = np.concatenate([W1.ravel(), W2.ravel()])
    yy = float(np.vdot(I1, I1))
    loss0 = _tanh_loss_grad(theta, I0, actions, n_actions, I1, n_hidden, yy, I0_t)[0]
    history = [evaluate(theta, 0, loss0)]
    best_theta, best_val, stale = theta, history[0].get('val_rmse', np.inf), 0
    n_iter, reason = 0, 'max_iter'
    while n_iter < max_iter:
        options['maxiter'] = min(check_every, max_iter - n_iter)
        with scipy_blas_single_threaded():     # see core/_threads
            res = scipy.optimize.minimize(_tanh_loss_grad, theta, jac=True,
                                          args=(I0, actions, n_actions, I1, n_hidden, yy, I0_t),
                                          method='L-BFGS-B', options=options)
        theta = res.x
        n_iter += max(int(res.nit), 1)
        entry = evaluate(theta, n_iter, res.fun)
        history.append(entry)
        if validation is not None:
            if entry['val_rmse'] < best_val:
                best_theta, best_val, stale = theta, entry['val_rmse'], 0
            else:
                stale += 1
                if stale >= patience:
                    reason = 'early_stopped'
                    break
        else:
            best_theta = theta
        # status 1 is "iteration/evaluation limit reached"; anything else means L-BFGS is done
        # (ftol/gtol met, or no further decrease found by the line search)
        if res.status != 1:
            reason = 'converged'
            logger.debug('TanhNNet: L-BFGS-B stopped after %d iterations: %s', n_iter,
                         res.message)
            break
    W1, W2 = unpack(best_theta)
    return W1.copy(), W2.copy(), n_iter, history, reason


# ---------------------------------------------------------------------------------------------
# estimators

def _check_n_actions(n_actions, caller):
    if n_actions is not None and (not isinstance(n_actions, (int, np.integer)) or n_actions < 1):
        msg = f'{caller}: n_actions must be None or a positive int, got {n_actions!r}'
        raise ValueError(msg)


class _ReferencePredictor(PredictorMixin):
    """Shared boundary checks of the parameter-free references."""

    def __init__(self, n_actions=None):
        self.n_actions = n_actions

    def fit(self, I0: ArrayLike, I1: ArrayLike, actions: ArrayLike,
            validation: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None) -> Self:
        """Record the data's shapes (nothing is learnt); return self."""
        caller = f'{type(self).__name__}.fit'
        _check_n_actions(self.n_actions, caller)
        I0, I1, actions = check_triplets(I0, I1, actions, caller, n_actions=self.n_actions)
        self.n_pixels_ = I0.shape[1]
        self.n_actions_ = int(self.n_actions if self.n_actions is not None
                              else actions.max() + 1)
        self.n_iter_ = 0
        self.history_ = []
        return self

    def _check_predict(self, I0, actions):
        caller = f'{type(self).__name__}.predict'
        check_is_fitted(self, 'n_pixels_', caller)
        I0 = check_images(I0, 'I0', caller, self.n_pixels_)
        check_actions(actions, 'actions', caller, I0.shape[0], self.n_actions_)
        return I0

    def parameter_counts(self, threshold: float = 1e-3) -> dict[str, int]:
        """No learnt parameters: ``{'all': 0, 'nonzero': 0, 'ge_1e-3': 0}``."""
        return {'all': 0, 'nonzero': 0, 'ge_1e-3': 0}


class IdentityPredictor(_ReferencePredictor):
    """Predict no change: ``i1' = i0`` (the error of not predicting at all).

    Parameters
    ----------
    n_actions : int, default=None
        Number of actions; None -> ``actions.max() + 1`` at fit. Only used to check ids.
    """

    def predict(self, I0: ArrayLike, actions: ArrayLike) -> np.ndarray:
        """Return ``I0`` as float64, shape (n, Ns)."""
        return self._check_predict(I0, actions).copy()


class PatchMeanPredictor(_ReferencePredictor):
    """Predict a flat image at the current mean intensity: ``i1'_p = mean_p'(i0_p')``.

    Parameters
    ----------
    n_actions : int, default=None
        Number of actions; None -> ``actions.max() + 1`` at fit. Only used to check ids.
    """

    def predict(self, I0: ArrayLike, actions: ArrayLike) -> np.ndarray:
        """Return each row's mean broadcast over the pixels, shape (n, Ns)."""
        I0 = self._check_predict(I0, actions)
        return np.repeat(I0.mean(axis=1, keepdims=True), I0.shape[1], axis=1)


class _NNet(PredictorMixin):
    """What both networks of eq. (1) share: predict, parameter counts, save/load."""

    _activation = 'linear'
    _kind = None
    _PARAM_NAMES = ()

    def get_params(self):
        """Return the constructor's keyword arguments, JSON-friendly (a Generator seed: None).

        ``type(net)(**net.get_params())`` is an unfitted copy that fits to the same network.
        """
        return json_params(self, self._PARAM_NAMES)

    def _check_fit_args(self, I0, I1, actions, validation):
        caller = f'{type(self).__name__}.fit'
        if not isinstance(self.n_hidden, (int, np.integer)) or self.n_hidden < 1:
            msg = f'{caller}: n_hidden must be a positive int, got {self.n_hidden!r}'
            raise ValueError(msg)
        _check_n_actions(self.n_actions, caller)
        I0, I1, actions = check_triplets(I0, I1, actions, caller, n_actions=self.n_actions)
        n_actions = int(self.n_actions if self.n_actions is not None else actions.max() + 1)
        if validation is not None:
            if len(validation) != 3:
                msg = (f'{caller} (validation): expected (I0_val, I1_val, actions_val), '
                       f'got {len(validation)} items')
                raise ValueError(msg)
            validation = check_triplets(*validation, caller, n_pixels=I0.shape[1],
                                        n_actions=n_actions, suffix='_val')
        return I0, I1, actions, n_actions, validation

    def predict(self, I0: ArrayLike, actions: ArrayLike) -> np.ndarray:
        """Predicted post-action images by eq. (1).

        Parameters
        ----------
        I0 : ndarray of shape (n, Ns)
        actions : ndarray of int of shape (n,)

        Returns
        -------
        I1_pred : ndarray of shape (n, Ns)
        """
        caller = f'{type(self).__name__}.predict'
        check_is_fitted(self, 'W1_', caller)
        I0 = check_images(I0, 'I0', caller, self.n_pixels_)
        actions = check_actions(actions, 'actions', caller, I0.shape[0], self.n_actions_)
        return _forward(self.W1_, self.W2_, I0, actions, self._activation)[1]

    def parameter_counts(self, threshold: float = 1e-3) -> dict[str, int]:
        """Count the weights of ``W1_`` and ``W2_`` (bias terms included), as in Tables I and II.

        Returns
        -------
        dict
            ``{'all': int, 'nonzero': int, 'ge_1e-3': int}``; "ge" counts
            ``abs(value) >= threshold`` (the key keeps its name for any threshold).
        """
        check_is_fitted(self, 'W1_', f'{type(self).__name__}.parameter_counts')
        w = np.concatenate([self.W1_.ravel(), self.W2_.ravel()])
        return {'all': int(w.size), 'nonzero': int(np.count_nonzero(w)),
                'ge_1e-3': int(np.count_nonzero(np.abs(w) >= threshold))}

    def _config(self):
        return {k: v for k, v in vars(self).items() if not k.endswith('_')}

    def save(self, path: str | os.PathLike) -> None:
        """Write the fitted network to ``path`` (npz, kind ``snet_ros.<class>``, version 1)."""
        check_is_fitted(self, 'W1_', f'{type(self).__name__}.save')
        config = {k: (int(v) if isinstance(v, np.integer) else v)
                  for k, v in self._config().items()}
        if isinstance(config.get('random_state'), np.random.Generator):
            config['random_state'] = None
        save_npz_atomic(path, {'W1': self.W1_, 'W2': self.W2_}, kind=self._kind,
                        version=_FORMAT_VERSION, config=config,
                        extra={'n_iter': int(self.n_iter_), 'history': self.history_,
                               'stop_reason': getattr(self, 'stop_reason_', None)})

    @classmethod
    def load(cls, path: str | os.PathLike) -> Self:
        """Read a network written by :meth:`save`; raises ModelFileError on a bad file."""
        from .errors import ModelFileError
        arrays, meta = load_npz(path, kind=cls._kind, version=_FORMAT_VERSION)
        try:
            est = cls(**meta['config'])
            W1 = np.asarray(arrays['W1'], dtype=np.float64)
            W2 = np.asarray(arrays['W2'], dtype=np.float64)
        except (KeyError, TypeError) as err:
            msg = f'{path}: incomplete {cls._kind} file ({err})'
            raise ModelFileError(msg) from err
        if (W1.ndim != 2 or W2.ndim != 2 or W2.shape[0] != W1.shape[1] + 1
                or W1.shape[0] <= W2.shape[1] + 1):
            msg = f'{path}: inconsistent shapes W1 {W1.shape}, W2 {W2.shape}'
            raise ModelFileError(msg)
        est.W1_, est.W2_ = W1, W2
        est.n_pixels_ = W2.shape[1]
        est.n_actions_ = W1.shape[0] - W2.shape[1] - 1
        est.n_iter_ = int(meta['extra'].get('n_iter', 0))
        est.history_ = list(meta['extra'].get('history', []))
        if meta['extra'].get('stop_reason') is not None:
            est.stop_reason_ = meta['extra']['stop_reason']
        return est


class LinearNNet(_NNet):
    """Linear one-hidden-layer network of eq. (1) (``f`` = identity), the paper's NNet.

    Trained to the exact global minimum of ``sum_k ||i1'_k - i1_k||^2`` in closed form by
    reduced-rank regression (see ``_fit_linear_nnet``); no iterations, so no early stopping.

    Parameters
    ----------
    n_hidden : int, default=9
        Hidden units (the rank of the centred map).
    n_actions : int, default=None
        Number of actions Nm; None -> ``actions.max() + 1`` at fit.

    Attributes
    ----------
    W1_ : ndarray of shape (Ns + Nm + 1, n_hidden)
        Input weights; rows are the pixels, the actions, then the bias.
    W2_ : ndarray of shape (n_hidden + 1, Ns)
        Output weights; the last row is the output bias.
    n_pixels_, n_actions_ : int
    n_iter_ : int
        Always 0 (closed form).
    history_ : list of dict
        One entry ``{'iter', 'train_rmse'[, 'val_rmse']}``.
    """

    _activation = 'linear'
    _kind = 'snet_ros.LinearNNet'
    _PARAM_NAMES = ('n_hidden', 'n_actions')

    def __init__(self, n_hidden: int = 9, n_actions: int | None = None) -> None:
        self.n_hidden = n_hidden
        self.n_actions = n_actions

    def fit(self, I0: ArrayLike, I1: ArrayLike, actions: ArrayLike,
            validation: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None) -> Self:
        """Fit by reduced-rank regression; ``validation`` is only scored. Return self.

        Parameters
        ----------
        I0, I1 : ndarray of shape (n, Ns)
        actions : ndarray of int of shape (n,)
        validation : tuple (I0_val, I1_val, actions_val), optional
        """
        I0, I1, actions, n_actions, validation = self._check_fit_args(I0, I1, actions,
                                                                      validation)
        W1, W2 = _fit_linear_nnet(I0, I1, actions, n_actions, int(self.n_hidden))
        self.W1_, self.W2_ = W1, W2
        self.n_pixels_, self.n_actions_, self.n_iter_ = I0.shape[1], n_actions, 0
        entry = {'iter': 0, 'train_rmse': rmse(_forward(W1, W2, I0, actions, 'linear')[1], I1)}
        if validation is not None:
            entry['val_rmse'] = rmse(_forward(W1, W2, validation[0], validation[2],
                                              'linear')[1], validation[1])
        self.history_ = [entry]
        return self


class TanhNNet(_NNet):
    """One-hidden-layer tanh network of eq. (1) (``f = tanh``), the paper's nNNet.

    Minimises ``L = 1/2 sum_k ||i1'_k - i1_k||^2`` over ``(W1, W2)`` by full-batch L-BFGS-B
    with the analytic gradient, run in chunks of ``check_every`` iterations. Stopping rules,
    whichever comes first:

    * early stopping (with ``validation``): the validation RMSE has not improved for
      ``patience`` chunks; the parameters with the best validation RMSE are kept;
    * convergence: L-BFGS-B meets ``(L_k - L_k+1) / max(|L_k|, |L_k+1|, 1) <= tol`` or
      ``max_i |dL/dtheta_i| <= tol * n`` (or its line search can no longer decrease L);
    * ``max_iter`` L-BFGS iterations in total: a ConvergenceWarning.

    Parameters
    ----------
    n_hidden : int, default=9
    n_actions : int, default=None
        Number of actions Nm; None -> ``actions.max() + 1`` at fit.
    max_iter : int, default=3000
        Total L-BFGS-B iterations.
    tol : float, default=1e-7
    patience : int, default=25
        Chunks without validation improvement before stopping. The validation RMSE of this
        net has long flat stretches (on ExpXY it sat still from about iteration 260 to 460,
        then fell again), so a short patience stops a tanh net that is still learning and
        makes it a weak baseline.
    check_every : int, default=20
        L-BFGS-B iterations per chunk (between validation checks).
    random_state : None, int or numpy.random.Generator, default=0
        Used by ``init='random'``.
    init : {'linear', 'random'}, default='random'
        'linear': the LinearNNet optimum with hidden pre-activations scaled to std 0.3 (tanh's
        near-linear regime) and the output layer refit by least squares, so training starts
        essentially at the linear network's error. 'random': Glorot-uniform weights.
        The linear start is a near-stationary point of the tanh loss, which L-BFGS barely
        leaves: on simulated ExpXY/ExpRZ data it ends at the linear net's error, while
        'random' reaches a marginally lower validation error in a few hundred iterations.

    Attributes
    ----------
    W1_ : ndarray of shape (Ns + Nm + 1, n_hidden)
    W2_ : ndarray of shape (n_hidden + 1, Ns)
    n_pixels_, n_actions_ : int
    n_iter_ : int
        L-BFGS-B iterations run.
    stop_reason_ : str
        'converged', 'early_stopped' or 'max_iter'.
    history_ : list of dict
        Per chunk ``{'iter', 'loss', 'train_rmse'[, 'val_rmse']}``; entry 0 is the start.
    """

    _activation = 'tanh'
    _kind = 'snet_ros.TanhNNet'
    _PARAM_NAMES = ('n_hidden', 'n_actions', 'max_iter', 'tol', 'patience', 'check_every',
                    'random_state', 'init')

    def __init__(self, n_hidden: int = 9, n_actions: int | None = None, max_iter: int = 3000,
                 tol: float = 1e-7, patience: int = 25, check_every: int = 20,
                 random_state: int | np.random.Generator | None = 0, init: str = 'random') -> None:
        self.n_hidden = n_hidden
        self.n_actions = n_actions
        self.max_iter = max_iter
        self.tol = tol
        self.patience = patience
        self.check_every = check_every
        self.random_state = random_state
        self.init = init

    def fit(self, I0: ArrayLike, I1: ArrayLike, actions: ArrayLike,
            validation: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None) -> Self:
        """Train by L-BFGS-B; ``validation=(I0_val, I1_val, actions_val)`` early-stops.

        Parameters
        ----------
        I0, I1 : ndarray of shape (n, Ns)
        actions : ndarray of int of shape (n,)
        validation : tuple (I0_val, I1_val, actions_val), optional

        Returns
        -------
        self
        """
        caller = 'TanhNNet.fit'
        for name in ('max_iter', 'patience', 'check_every'):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                msg = f'{caller}: {name} must be a positive int, got {value!r}'
                raise ValueError(msg)
        if not (isinstance(self.tol, (int, float)) and self.tol >= 0):
            msg = f'{caller}: tol must be a non-negative number, got {self.tol!r}'
            raise ValueError(msg)
        if self.init not in ('linear', 'random'):
            msg = f"{caller}: init must be 'linear' or 'random', got {self.init!r}"
            raise ValueError(msg)
        rng = check_random_state(self.random_state)
        I0, I1, actions, n_actions, validation = self._check_fit_args(I0, I1, actions,
                                                                      validation)
        n_hidden = int(self.n_hidden)
        if self.init == 'linear':
            W1, W2 = _init_from_linear(I0, I1, actions, n_actions, n_hidden)
        else:
            W1, W2 = _init_random(I0.shape[1] + n_actions + 1, n_hidden, I1.shape[1],
                                  I1.mean(axis=0), rng)
        W1, W2, n_iter, history, reason = _fit_tanh_nnet(
            I0, I1, actions, n_actions, W1, W2, validation, int(self.max_iter),
            float(self.tol), int(self.patience), int(self.check_every))
        self.W1_, self.W2_ = W1, W2
        self.n_pixels_, self.n_actions_ = I0.shape[1], n_actions
        self.n_iter_, self.history_, self.stop_reason_ = n_iter, history, reason
        if reason == 'max_iter':
            msg = (f'TanhNNet.fit: stopped at max_iter={self.max_iter} L-BFGS-B iterations '
                   'before convergence or early stopping')
            warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        return self
