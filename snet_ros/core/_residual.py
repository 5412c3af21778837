# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The math of the residual SNet: ``i1' = i0 + S^T (P^a - Q) S i0`` and its gradients.

Model, for a triplet ``(x, y, a)`` with ``x = i0``, ``y = i1``::

    y' = x + S^T D^a S x,     D^a = P^a - Q,     P^a = sum_j M[a, j] P_j,     M = F W,

with ``S`` (ns, Ns), ``W`` (nf, nm), ``P`` (nm, ns, ns) and ``Q`` (ns, ns) nonnegative and ``F``
(Nm, nf) fixed nonnegative action features (one-hot ids: ``F = I`` and ``M = W``, the paper's
free movement fields; or features of the continuous move behind each id, see
:func:`motion_features`). With every ``P_j`` and ``Q`` zero the model is the identity
predictor exactly: the correction only has to learn what changes, and a fit that starts there
and stops early on validation can only move away from "nothing moves" where the data say so.
``Q`` is shared by all actions: the part of the change every move has (texture blurring, the
mean moving to the edges) is learnt from all triplets at once.

With ``t = y - x``, ``o0 = S x``, ``u = D^a o0`` and ``G = S S^T`` the objective is SNet's
with ``y`` replaced by ``t`` and ``P^a`` by ``D^a`` (see :mod:`._solver`)::

    L = 1/2 sum_n ||S^T u_n - t_n||^2 + alpha/2 (||P||^2 + ||Q||^2)
    E_a   = dL/dD^a = sum_{n in a} (G u_n - S t_n) o0_n^T
    dL/dP_j = sum_a M[a, j] E_a + alpha P_j,   dL/dQ = -sum_a E_a + alpha Q,
    dL/dM[a, j] = <E_a, P_j>,                  dL/dW = F^T dL/dM,
    dL/dS = (U^T U) S + V^T X - U^T T,         v_n = D^a^T (G u_n - S t_n).
"""

import numpy as np

__all__ = ['augment_motion', 'motion_design', 'motion_features', 'one_hot_t', 'unpack',
           'loss_and_grads', 'predict', 'action_matrices']


def augment_motion(action_motion):
    """``(dx, dy, ...)`` with the planar speed ``hypot(dx, dy)`` appended, (Nm, k + 1).

    In the world frame the image effect of a planar move depends on the heading, which the
    move does not carry; its length does not (a forward camera flying forward sees the same
    expansion whatever the heading), so it is given to the features as an axis of its own.
    """
    m = np.asarray(action_motion, dtype=np.float64)
    return np.concatenate([m, np.hypot(m[:, 0], m[:, 1])[:, None]], axis=1)


def motion_features(action_motion, scale, n_centres=4, width=1.0):
    """Nonnegative features of the continuous move behind each action id, (Nm, 1 + k n_centres).

    Per motion axis, Gaussian bumps of ``width`` (in units of the centre spacing) at
    ``n_centres`` points evenly spread over ``[-2, 2]`` standard deviations of the move
    (``scale``, the per-axis spread of the training moves), plus a constant feature. Actions
    whose moves are close on every axis get similar features, so their movement fields
    ``M = F W`` share strength, and an id seen rarely or never still gets the prediction of
    its neighbours.

    Parameters
    ----------
    action_motion : ndarray of shape (Nm, k)
        The move each action id stands for (e.g. the quantiser's bin centres).
    scale : ndarray of shape (k,)
        Per-axis spread used to standardise the moves (positive).
    n_centres : int, default=4
    width : float, default=1.0

    Returns
    -------
    ndarray of shape (Nm, 1 + k * n_centres)
    """
    z = np.asarray(action_motion, dtype=np.float64) / np.asarray(scale, dtype=np.float64)
    centres = np.linspace(-2.0, 2.0, int(n_centres))
    spacing = centres[1] - centres[0] if centres.size > 1 else 2.0
    bumps = np.exp(-0.5 * ((z[:, :, None] - centres) / (width * spacing)) ** 2)
    return np.concatenate([np.ones((z.shape[0], 1)), bumps.reshape(z.shape[0], -1)], axis=1)


def one_hot_t(actions, n_actions):
    """Build the transposed one-hot matrix of ``actions``, sparse (n_actions, n).

    Multiplying by it sums per-triplet terms per action.
    """
    from scipy.sparse import csr_matrix
    n = len(actions)
    return csr_matrix((np.ones(n), (np.asarray(actions), np.arange(n))), shape=(n_actions, n))


def unpack(theta, shapes):
    """Split a flat parameter vector into arrays of ``shapes`` (views)."""
    out, start = [], 0
    for shape in shapes:
        size = int(np.prod(shape))
        out.append(theta[start:start + size].reshape(shape))
        start += size
    return out


def action_matrices(W, P, Q, F):
    """``D^a = sum_j (F W)[a, j] P_j - Q`` for every action id, shape (Nm, ns, ns)."""
    M = F @ W
    Pa = (M @ P.reshape(P.shape[0], -1)).reshape(M.shape[0], P.shape[1], P.shape[2])
    return Pa - Q


def predict(S, D, X, actions):
    """``x + S^T D^a S x`` per row of ``X`` (n, Ns), ``D`` (Nm, ns, ns); shape (n, Ns)."""
    O0 = X @ S.T
    U = np.einsum('nrt,nt->nr', D[actions], O0)
    return X + U @ S


def loss_and_grads(S, W, P, Q, F, X, T, actions, alpha=0.0, onehot_t=None):
    """Objective and gradients ``(L, gS, gW, gP, gQ)`` for targets ``T = Y - X``.

    ``X, T`` (n, Ns), ``actions`` (n,); ``onehot_t`` (Nm, n), the transposed one-hot
    matrix of ``actions`` (dense or sparse), sums the per-triplet terms per action (built here
    if None). Cost: two (n, Ns) x (Ns, ns) products and ``O(n ns^2)``; the per-triplet
    predictors ``D^{a_n}`` are gathered, not looped over.
    """
    O0, O1 = X @ S.T, T @ S.T
    G = S @ S.T
    D = action_matrices(W, P, Q, F)
    Dn = D[actions]                                     # (n, ns, ns)
    U = np.einsum('nrt,nt->nr', Dn, O0)
    UG = U @ G
    loss = 0.5 * (float(np.einsum('ij,ij->', UG, U)) - 2.0 * float(np.einsum('ij,ij->', U, O1))
                  + float(np.einsum('ij,ij->', T, T)))
    loss += 0.5 * alpha * (float(np.vdot(P, P)) + float(np.vdot(Q, Q)))
    R = UG - O1                                          # S r_n, row-wise
    V = np.einsum('nrt,nr->nt', Dn, R)                   # D^a^T S r_n
    gS = (U.T @ U) @ S + V.T @ X - U.T @ T
    if onehot_t is None:
        onehot_t = one_hot_t(actions, D.shape[0])
    E = np.asarray(onehot_t @ (R[:, :, None] * O0[:, None, :]).reshape(len(actions), -1))
    E = E.reshape(D.shape)
    M = F @ W
    flat = E.reshape(E.shape[0], -1)
    gP = (M.T @ flat).reshape(P.shape) + alpha * P
    gQ = -E.sum(axis=0) + alpha * Q
    gM = flat @ P.reshape(P.shape[0], -1).T
    gW = F.T @ gM
    return loss, gS, gW, gP, gQ


def motion_design(action_motion, n_actions, speed, n_centres, width, caller):
    """Check the moves behind the action ids and return ``(F, action_motion, scale)``.

    ``F`` (n_actions, n_features) are the smooth features of each id's move
    (:func:`motion_features`, after :func:`augment_motion` when ``speed``), ``scale`` the per-axis
    standard deviation they were scaled by (1 where an axis does not vary). Shared by
    :class:`~snet_ros.core.residual.ResidualSNet` and :class:`~snet_ros.core.local.LocalResidual`,
    so both read the same moves the same way.
    """
    action_motion = np.asarray(action_motion, dtype=np.float64)
    if action_motion.ndim != 2 or action_motion.shape[0] < n_actions:
        msg = (f'{caller} (action_motion): expected shape ({n_actions}, k), got '
               f'{action_motion.shape}')
        raise ValueError(msg)
    if not np.all(np.isfinite(action_motion)):
        msg = f'{caller} (action_motion): has NaN or infinite values'
        raise ValueError(msg)
    action_motion = action_motion[:n_actions]
    if speed and action_motion.shape[1] >= 2:
        action_motion = augment_motion(action_motion)
    scale = action_motion.std(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    return motion_features(action_motion, scale, n_centres, width), action_motion, scale
