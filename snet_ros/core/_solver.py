# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The SNet solvers: joint L-BFGS-B (the default), alternating blocks, and Algorithm 1.

Model (paper eq. 3), for a triplet ``(x, y, a)`` with ``x = i0``, ``y = i1`` and action id ``a``::

    y' = S^T P^a S x,        P^a = sum_j M[a, j] P_j,

with ``S`` (ns, Ns), ``M`` (Nm, nm), ``P`` (nm, ns, ns), all nonnegative. The objective is

    L(S, M, P) = 1/2 sum_n || S^T P^{a_n} S x_n - y_n ||^2.

Why it is fast
--------------
Given ``S``, only the codes ``o0 = S x`` and ``o1 = S y`` matter to the P and M blocks, through
the per-action statistics ``A_a = sum o0 o0^T``, ``B_a = sum o0 o1^T`` (ns x ns each) and the Gram
matrix ``G = S S^T``::

    L = 1/2 sum_a [ tr(G P^a A_a P^a^T) - 2 tr(P^a B_a) ] + 1/2 ||Y||^2.

Both blocks are then convex quadratics whose Hessians are known in closed form, so they are solved
by accelerated projected gradient (FISTA with restart) with the exact Lipschitz constant:

- P block: the Hessian is ``K (x) G`` with ``K[(j,t),(k,t')] = sum_a M[a,j] M[a,k] A_a[t,t']``,
  so ``L_P = lambda_max(K) * lambda_max(G)`` (eigenvalues of a Kronecker product multiply).
- M block: the rows of ``M`` decouple; row ``a`` has Hessian
  ``H_a[j,k] = tr(G P_j A_a P_k^T)`` and step ``1 / lambda_max(H_a)``.

Neither step touches the images, so both are almost free. The S block is quartic in ``S``; it takes
projected gradient steps with a backtracking line search that enforces the sufficient-decrease
condition of projected gradient,
``L(S+) <= L(S) + <grad, S+ - S> + ||S+ - S||^2 / (2 eta)``, which guarantees descent.

Gauge: ``(S, P) -> (S / c, c^2 P)`` and ``(M, P) -> (M / c, c P)`` leave every prediction
unchanged; after their blocks ``S`` and ``M`` are rescaled to fixed Frobenius norms and ``P``
compensates, so
the rescaling never changes the loss (Algorithm 1's normalisation, without its side effect).
"""

from dataclasses import dataclass, field
import time

import numpy as np

from ._threads import scipy_blas_single_threaded

__all__ = ['SolverData', 'SolverState', 'SolverSettings', 'prepare_data', 'init_state', 'run',
           'predict_codes', 'predict_images', 'loss_and_grad_S', 'loss_and_grads']


@dataclass
class SolverData:
    """Triplets sorted by action and stacked as ``Z^T = [X; Y]^T - mean``, for the image products.

    Only two products of the images are needed per evaluation of the S loss and gradient: the
    codes ``[O0; O1] = Z S^T`` and the back-projection ``C^T Z`` (see :func:`loss_and_grad_S`).
    Stacking ``X`` and ``Y`` makes each a single BLAS call. The images are kept transposed,
    pixels by samples, because OpenBLAS runs both products (``S Z^T`` and ``Z^T C``) fastest
    with that operand layout and one copy, not two, halves the memory
    (``bench/bench_scaling.py`` times the two products). The copy takes
    ``2 n Ns`` numbers of ``dtype``.

    The images are centred on their mean pixel values first; the mean's share is added back
    exactly in float64 (``Z S^T = Zc S^T + 1 (S mean)^T``), so the large common mean never goes
    through the low-precision product. That keeps float32 storage (half the memory and memory
    traffic of float64) accurate to float32's rounding, ~1e-7 relative, on the codes.

    Attributes
    ----------
    ZT : ndarray of shape (Ns, 2 n), dtype ``dtype``, C-contiguous
        Centred ``X`` (columns ``:n``) beside centred ``Y`` (columns ``n:``), grouped by action.
    mean : ndarray of float64 of shape (Ns,)
        The pixel means removed from the images.
    bounds : ndarray of int of shape (n_actions + 1,)
        Action ``a`` owns rows ``bounds[a]:bounds[a + 1]`` of ``X`` and of ``Y``.
    order : ndarray of int of shape (n,)
        ``X = I0[order]``.
    yy : float
        ``sum(Y ** 2)``, the constant term of the loss.
    """

    ZT: np.ndarray
    mean: np.ndarray
    bounds: np.ndarray
    order: np.ndarray
    yy: float

    @property
    def n_samples(self):
        return self.ZT.shape[1] // 2

    @property
    def n_pixels(self):
        return self.ZT.shape[0]

    @property
    def n_actions(self):
        return len(self.bounds) - 1

    @property
    def X(self):
        """Action-sorted ``I0`` in float64, shape (n, Ns) (a new array)."""
        return self.ZT[:, :self.n_samples].T.astype(np.float64) + self.mean

    @property
    def Y(self):
        """Action-sorted ``I1`` in float64, shape (n, Ns) (a new array)."""
        return self.ZT[:, self.n_samples:].T.astype(np.float64) + self.mean

    def codes(self, S):
        """``(O0, O1) = (X S^T, Y S^T)`` in float64, each C-contiguous (n, ns); one product."""
        both = np.empty((self.ZT.shape[1], S.shape[0]))
        both[...] = (S.astype(self.ZT.dtype) @ self.ZT).T
        both += S @ self.mean
        n = self.n_samples
        return both[:n], both[n:]

    def back_project(self, C):
        """``C^T [X; Y]`` for ``C`` of shape (2 n, ns), in float64, shape (ns, Ns); one product."""
        out = np.empty((C.shape[1], self.ZT.shape[0]))
        out[...] = (self.ZT @ C.astype(self.ZT.dtype)).T
        out += np.outer(C.sum(axis=0), self.mean)
        return out


def prepare_data(I0, I1, actions, n_actions, dtype=np.float64):
    """Sort triplets by action, centre and stack them; see :class:`SolverData`.

    ``dtype`` is the storage and product precision of the images. ``SNet.fit`` passes float32
    for the training set (centring keeps the float32 products' rounding far below the fit's
    own tolerance; ``test/core`` checks the loss against float64); validation sets stay
    float64 so that the recorded validation RMSE equals ``SNet.rmse`` to rounding. All
    reductions, codes and losses are float64.
    """
    order = np.argsort(actions, kind='stable')
    counts = np.bincount(actions, minlength=n_actions)
    bounds = np.concatenate([[0], np.cumsum(counts)])
    n, n_pixels = I0.shape
    I0 = np.asarray(I0, dtype=np.float64)
    I1 = np.asarray(I1, dtype=np.float64)
    mean = 0.5 * (I0.mean(axis=0) + I1.mean(axis=0))
    ZT = np.empty((n_pixels, 2 * n), dtype=dtype)
    for images, cols in ((I0, slice(0, n)), (I1, slice(n, 2 * n))):
        centred = images[order]             # one float64 temporary per half, centred in place
        centred -= mean
        ZT[:, cols] = centred.T
    return SolverData(ZT, mean, bounds, order, float(np.einsum('ij,ij->', I1, I1)))


@dataclass
class SolverSettings:
    """Iteration counts, stopping rule and gauge of the solver (see ``SNet`` for meanings)."""

    max_iter: int = 500
    patience: int = 10
    tol: float = 1e-4
    # the plateau rule (see run); window 0 turns it off
    plateau_window: int = 0
    plateau_tol: float = 0.0
    p_steps: int = 30
    m_steps: int = 30
    s_steps: int = 10
    s_norm: float = 3.0
    m_norm: float = 9.0
    plain: bool = False
    alternating: bool = False   # the previous fast scheme: exact P, M solves + L-BFGS-B on S
    # The joint solver's first iterations run alternating blocks instead (with start_s_steps
    # L-BFGS iterations on S): from the random start the joint quasi-Newton steps commit to a
    # poor basin on structured scenes (dstripes ExpXY), the block steps do not, and once the
    # fields have formed the joint steps converge faster (bench/bench_solver.py).
    alternating_start: int = 0
    start_s_steps: int = 10
    maxcor: int = 30            # L-BFGS memory of the joint solver (see minimise_joint)


@dataclass
class SolverState:
    """The parameters being optimised and the S block's step-size memory."""

    S: np.ndarray
    M: np.ndarray
    P: np.ndarray
    eta_S: float = 1.0
    history: list = field(default_factory=list)
    stop_reason: str = ''       # set by run: 'plateau', 'patience', 'time_budget' or 'max_iter'


def init_state(n_pixels, n_actions, n_sensors, n_motors, rng, noise=0.01,
               init='partition', s_norm=3.0, m_norm=9.0, images=None):
    """Build the starting point.

    ``init='partition'`` puts each pixel in one random receptive field and each action in one
    random movement field, plus uniform noise of relative size ``noise``; ``'uniform'`` draws every
    entry uniformly. The partition start matters: from a uniform start the fields have no reason
    to differ and the descent sits at the patch-mean solution for a long time.
    ``init='correlation'`` partitions the pixels by k-means on their correlation over ``images``
    (n, Ns) instead of at random (:func:`._init_fields.correlation_partition`); the movement
    fields start as with ``'partition'``.
    """
    if init in ('partition', 'correlation'):
        S = noise * rng.random((n_sensors, n_pixels))
        if init == 'correlation':
            if images is None:
                msg = "init='correlation' needs the training images"
                raise ValueError(msg)
            from ._init_fields import correlation_partition
            labels = correlation_partition(images, n_sensors, rng)
        else:
            labels = rng.integers(0, n_sensors, n_pixels)
        S[labels, np.arange(n_pixels)] += 1.0
        M = noise * rng.random((n_actions, n_motors))
        M[np.arange(n_actions), rng.integers(0, n_motors, n_actions)] += 1.0
    elif init == 'uniform':
        S = rng.random((n_sensors, n_pixels))
        M = rng.random((n_actions, n_motors))
    else:
        msg = f"init must be 'partition', 'correlation' or 'uniform', got {init!r}"
        raise ValueError(msg)
    S *= s_norm / np.linalg.norm(S)
    M *= m_norm / np.linalg.norm(M)
    P = np.zeros((n_motors, n_sensors, n_sensors))
    return SolverState(S, M, P)


# -- the model's pieces ---------------------------------------------------------------------------

def action_predictors(M, P):
    """``P^a = sum_j M[a, j] P_j`` for every action, shape (Nm, ns, ns)."""
    return (M @ P.reshape(P.shape[0], -1)).reshape(M.shape[0], P.shape[1], P.shape[2])


def _per_action(codes, Pa, bounds, transpose):
    """Row ``n`` of ``codes`` times ``P^{a_n}^T`` (``transpose=True``) or ``P^{a_n}``, (n, ns).

    Equal-sized action segments (the simulated protocols) go through one batched matmul; any
    other layout loops over the segments.
    """
    counts = np.diff(bounds)
    mats = Pa.transpose(0, 2, 1) if transpose else Pa
    if counts.size and np.all(counts == counts[0]):
        ns = codes.shape[1]
        return np.matmul(codes.reshape(counts.size, counts[0], ns), mats).reshape(codes.shape)
    out = np.empty_like(codes)
    for a in np.flatnonzero(counts):
        lo, hi = bounds[a], bounds[a + 1]
        out[lo:hi] = codes[lo:hi] @ mats[a]
    return out


def _per_action_gram(L, R, bounds):
    """``sum_{n in a} l_n r_n^T`` for every action, shape (Nm, ns_L, ns_R)."""
    counts = np.diff(bounds)
    if counts.size and np.all(counts == counts[0]):
        k = counts[0]
        return np.matmul(L.reshape(counts.size, k, -1).transpose(0, 2, 1),
                         R.reshape(counts.size, k, -1))
    out = np.zeros((counts.size, L.shape[1], R.shape[1]))
    for a in np.flatnonzero(counts):
        lo, hi = bounds[a], bounds[a + 1]
        out[a] = L[lo:hi].T @ R[lo:hi]
    return out


def stats_from_codes(O0, O1, data):
    """Per-action ``A_a = sum o0 o0^T`` and ``B_a = sum o0 o1^T``, each (Nm, ns, ns)."""
    return _per_action_gram(O0, O0, data.bounds), _per_action_gram(O0, O1, data.bounds)


def code_stats(S, data):
    """Per-action statistics ``A_a = sum o0 o0^T`` and ``B_a = sum o0 o1^T``."""
    return stats_from_codes(*data.codes(S), data)


def loss_from_stats(G, Pa, A, B, yy):
    """Return the objective from the code statistics (no image is touched).

    Written with matrix products only (no einsum): the online learner calls it several times
    per triplet, where einsum's overhead would dominate.
    """
    quad = float(np.vdot(G @ Pa @ A, Pa))
    lin = float(np.vdot(Pa, B.transpose(0, 2, 1)))
    return 0.5 * (quad - 2.0 * lin + yy)


def _grad_action_predictors(G, Pa, A, B):
    """dL/dP^a, shape (Nm, ns, ns)."""
    return G @ Pa @ A - B.transpose(0, 2, 1)


def grad_P(P, M, G, A, B):
    """dL/dP_j = sum_a M[a, j] dL/dP^a, shape (nm, ns, ns)."""
    dPa = _grad_action_predictors(G, action_predictors(M, P), A, B)
    return (M.T @ dPa.reshape(M.shape[0], -1)).reshape(P.shape)


def grad_M(M, P, G, A, B):
    """dL/dM[a, j] = <dL/dP^a, P_j>, shape (Nm, nm)."""
    dPa = _grad_action_predictors(G, action_predictors(M, P), A, B)
    return np.einsum('art,jrt->aj', dPa, P, optimize=True)


def predict_codes(S, Pa, X, bounds):
    """``U = P^a S x`` per row of action-sorted ``X``; returns ``(O0, U)`` of shape (n, ns)."""
    O0 = X @ S.T
    U = np.empty_like(O0)
    for a in range(len(bounds) - 1):
        lo, hi = bounds[a], bounds[a + 1]
        if hi > lo:
            U[lo:hi] = O0[lo:hi] @ Pa[a].T
    return O0, U


def predict_images(S, Pa, X, bounds):
    """Predicted images ``S^T P^a S x`` for action-sorted ``X``, shape (n, Ns)."""
    return predict_codes(S, Pa, X, bounds)[1] @ S


def loss_from_codes(O0, O1, Pa, G, data):
    """Return the loss from the codes (no image is touched).

    ``1/2 sum_n (u^T G u - 2 u^T o1) + 1/2 ||Y||^2`` with ``u = P^a o0``.
    Returns ``(loss, U, UG)`` so that the gradient can reuse the pieces.
    """
    U = _per_action(O0, Pa, data.bounds, transpose=True)
    UG = U @ G
    quad = float(np.einsum('ij,ij->', UG, U))
    lin = float(np.einsum('ij,ij->', U, O1))
    return 0.5 * (quad - 2.0 * lin + data.yy), U, UG


def loss_and_grad_S(S, Pa, data, with_grad=True):
    """Objective and its gradient with respect to ``S``, from two image products.

    With ``u = P^a S x``, ``r = S^T u - y`` and ``G = S S^T``, expand the residual instead of
    forming it (it is n x Ns, the codes are n x ns)::

        L      = 1/2 sum_n u^T G u - 2 u^T (S y) + y^T y
        dL/dS  = sum_n u r^T + (P^a^T S r) x^T
               = (U^T U) S + V^T X - U^T Y,     v = P^a^T (G u - S y),

    so one product gives the codes ``[S X^T; S Y^T]`` and one gives ``[V; -U]^T [X; Y]``: two
    tall (2n x Ns) x (Ns x ns) products per evaluation instead of five n x Ns x ns products and
    three n x Ns temporaries of the residual form. Cost per evaluation ``4 n Ns ns`` multiply-adds
    plus ``O(n ns^2)``.
    """
    O0, O1 = data.codes(S)
    G = S @ S.T
    loss, U, UG = loss_from_codes(O0, O1, Pa, G, data)
    if not with_grad:
        return loss, None
    UG -= O1                                        # S r_n, row-wise
    C = np.empty((2 * U.shape[0], U.shape[1]))
    C[:U.shape[0]] = _per_action(UG, Pa, data.bounds, transpose=False)
    np.negative(U, out=C[U.shape[0]:])
    grad = data.back_project(C)
    grad += (U.T @ U) @ S
    return loss, grad


def loss_and_grads(S, M, P, data):
    """Objective and its gradients with respect to ``S``, ``M`` and ``P`` from the same codes.

    The S part is :func:`loss_and_grad_S`. The others follow from
    ``dL/dP^a = sum_{n in a} (G u - S y) (S x)^T`` (per-action Gram of two n x ns code arrays,
    no image product): ``dL/dP_j = sum_a M[a,j] dL/dP^a`` and ``dL/dM[a,j] = <dL/dP^a, P_j>``.
    Returns ``(loss, gS, gM, gP)``.
    """
    O0, O1 = data.codes(S)
    G = S @ S.T
    Pa = action_predictors(M, P)
    loss, U, UG = loss_from_codes(O0, O1, Pa, G, data)
    UG -= O1                                        # S r_n, row-wise
    n = U.shape[0]
    C = np.empty((2 * n, U.shape[1]))
    C[:n] = _per_action(UG, Pa, data.bounds, transpose=False)
    np.negative(U, out=C[n:])
    gS = data.back_project(C)
    gS += (U.T @ U) @ S
    dPa = _per_action_gram(UG, O0, data.bounds)
    flat = dPa.reshape(dPa.shape[0], -1)          # plain matmuls: einsum's path search cost more
    gP = (M.T @ flat).reshape(P.shape)
    gM = flat @ P.reshape(P.shape[0], -1).T
    return loss, gS, gM, gP


# -- the blocks -----------------------------------------------------------------------------------

def _lambda_max_sym(mat):
    return float(np.linalg.eigvalsh(mat)[-1])


def _lipschitz_K(M, A):
    """``lambda_max(K)``, ``K[(j,t),(k,t')] = sum_a M[a,j] M[a,k] A_a[t,t']`` (PSD).

    Dense eigendecomposition up to ``nm ns = 1000``; above that (``ns = 100, nm = 25`` gives a
    2500 x 2500 ``K``) Lanczos on ``v -> K v`` (``O(Nm nm ns^2)`` per product, ``K`` never formed),
    from a fixed start vector so that the result is deterministic, with a 1e-3 relative margin so
    the step stays below ``1 / L``.
    """
    nm, ns = M.shape[1], A.shape[1]
    if nm * ns <= 1000:
        K = np.einsum('aj,ak,ars->jrks', M, M, A, optimize=True).reshape(nm * ns, nm * ns)
        return _lambda_max_sym(K)
    from scipy.sparse.linalg import LinearOperator, eigsh

    def matvec(v):
        V = v.reshape(nm, ns)
        W = np.matmul(A, (M @ V)[:, :, None])[:, :, 0]          # A_a (sum_k M[a,k] V_k)
        return (M.T @ W).ravel()
    op = LinearOperator((nm * ns, nm * ns), matvec=matvec, dtype=np.float64)
    with scipy_blas_single_threaded():
        value = eigsh(op, k=1, which='LA', v0=np.ones(nm * ns), tol=1e-8,
                      return_eigenvectors=False)[0]
    return float(value) * (1.0 + 1e-3)


def _hessians_M(P, G, A):
    """Per-action M-block Hessians ``H_a[j,k] = tr(G P_j A_a P_k^T)``, shape (Nm, nm, nm).

    One (nm ns, ns) x (ns, ns) product per action instead of an (Nm, nm, ns, ns) intermediate,
    whose ``Nm nm ns^2`` floats grow with the square of the field count.
    """
    nm, ns = P.shape[0], P.shape[1]
    GP = (G @ P).reshape(nm * ns, ns)
    flatP = P.reshape(nm, ns * ns)
    H = np.empty((A.shape[0], nm, nm))
    for a in range(A.shape[0]):
        H[a] = (GP @ A[a]).reshape(nm, ns * ns) @ flatP.T
    return H


def solve_P(P, M, G, A, B, yy, n_steps, plain=False):
    """Minimise over ``P >= 0`` with M, S fixed: FISTA with restart, exact Lipschitz step."""
    lip = _lipschitz_K(M, A) * _lambda_max_sym(G)
    if lip <= 0:
        return P
    step = 1.0 / lip
    return _fista(P, lambda Pm: grad_P(Pm, M, G, A, B),
                  lambda Pm: loss_from_stats(G, action_predictors(M, Pm), A, B, yy),
                  step, n_steps, plain)


def solve_M(M, P, G, A, B, n_steps, plain=False):
    """Minimise over ``M >= 0`` with P, S fixed; rows decouple, each with its exact step."""
    H = _hessians_M(P, G, A)
    flatP = P.reshape(P.shape[0], -1)
    g = B.transpose(0, 2, 1).reshape(B.shape[0], -1) @ flatP.T    # tr(P_j B_a)
    lip = np.linalg.eigvalsh(H)[:, -1]
    active = lip > 1e-12 * max(1.0, float(lip.max(initial=0.0)))
    if not np.any(active):
        return M
    Ha, ga, step = H[active], g[active], 1.0 / lip[active][:, None]

    def grad(Mr):
        return (Ha @ Mr[:, :, None])[:, :, 0] - ga

    def loss(Mr):
        return float(0.5 * np.vdot(Mr, (Ha @ Mr[:, :, None])[:, :, 0]) - np.vdot(ga, Mr))

    M = M.copy()
    M[active] = _fista(M[active], grad, loss, step, n_steps, plain)
    return M


def _fista(x, grad, loss, step, n_steps, plain=False):
    """Projected (accelerated) gradient on ``x >= 0`` for a convex quadratic.

    Restarts the momentum whenever the objective goes up (O'Donoghue and Candes, 2015), which
    keeps FISTA's speed and makes the sequence monotone in practice. ``plain=True`` takes
    ``n_steps`` plain projected gradient steps instead.
    """
    x = np.maximum(x, 0.0)
    if plain:
        for _ in range(n_steps):
            x = np.maximum(x - step * grad(x), 0.0)
        return x
    y, t, f_x = x, 1.0, loss(x)
    for _ in range(n_steps):
        x_new = np.maximum(y - step * grad(y), 0.0)
        f_new = loss(x_new)
        if f_new > f_x:          # restart: drop the momentum, take a plain step from x
            x_new = np.maximum(x - step * grad(x), 0.0)
            f_new = loss(x_new)
            t = 1.0
            y = x_new
        else:
            t_new = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * t * t))
            y = x_new + ((t - 1.0) / t_new) * (x_new - x)
            t = t_new
        x, f_x = x_new, f_new
    return x


def step_S(state, Pa, data, n_steps):
    """Projected gradient steps on ``S >= 0`` with backtracking; returns the final loss.

    Each step starts from twice the last accepted step size and halves it until the
    sufficient-decrease condition of projected gradient holds, so every step descends.
    """
    S = state.S
    loss, grad = loss_and_grad_S(S, Pa, data)
    eta = state.eta_S
    for k in range(n_steps):
        if k > 0:
            loss, grad = loss_and_grad_S(S, Pa, data)
        eta *= 2.0
        for _ in range(60):
            S_new = np.maximum(S - eta * grad, 0.0)
            D = S_new - S
            loss_new, _ = loss_and_grad_S(S_new, Pa, data, with_grad=False)
            bound = loss + float(np.sum(grad * D)) + float(np.sum(D * D)) / (2.0 * eta)
            if loss_new <= bound:
                break
            eta *= 0.5
        else:  # no decrease possible at any step: S is stationary
            state.eta_S = eta
            return loss
        S, loss = S_new, loss_new
    state.S, state.eta_S = S, eta
    return loss


def minimise_S(state, Pa, data, n_steps):
    """Bound-constrained L-BFGS (L-BFGS-B) on ``S >= 0``; returns the final loss.

    The S block is quartic and badly conditioned (images share a large mean, so a few directions
    carry most of the curvature): plain projected gradient crawls there. L-BFGS-B's quasi-Newton
    model adapts to that curvature, and its line search (strong Wolfe) keeps every step a descent
    step. ``n_steps`` bounds its iterations.
    """
    from scipy.optimize import Bounds, minimize
    shape = state.S.shape

    def fun(flat):
        loss, grad = loss_and_grad_S(flat.reshape(shape), Pa, data)
        return loss, grad.ravel()

    with scipy_blas_single_threaded():
        res = minimize(fun, state.S.ravel(), jac=True, method='L-BFGS-B',
                       bounds=Bounds(0.0, np.inf),
                       options={'maxiter': n_steps, 'maxcor': 10, 'ftol': 1e-12,
                                'gtol': 1e-12})
    state.S = np.maximum(res.x.reshape(shape), 0.0)
    return float(res.fun)


def _block_scales(state, data):
    """Change of variables ``(S, M, P) = (cS xS, cM xM, cP xP)`` for the joint L-BFGS-B.

    L-BFGS starts from a scalar Hessian model, which cannot serve three blocks whose curvatures
    differ by orders of magnitude. Each block is scaled by ``1 / sqrt(L_block)``: the exact top
    curvature of the P block (``lambda_max(K) lambda_max(G)``) and of the M block
    (``max_a lambda_max(H_a)``), and for S the curvature along its gradient, from one extra
    gradient (a Rayleigh quotient, a lower bound on ``L_S``). Returns ``(cS, cM, cP)`` and the
    loss and gradients at the start, which the first L-BFGS evaluation reuses.
    """
    S, M, P = state.S, state.M, state.P
    first = loss_and_grads(S, M, P, data)
    O0, O1 = data.codes(S)
    A = _per_action_gram(O0, O0, data.bounds)
    G = S @ S.T
    lip_P = _lipschitz_K(M, A) * _lambda_max_sym(G)
    lip_M = float(np.max(np.linalg.eigvalsh(_hessians_M(P, G, A))[:, -1], initial=0.0))
    gS = first[1]
    norm = float(np.linalg.norm(gS))
    lip_S = 0.0
    if norm > 0:
        D = gS / norm
        eps = 1e-4 * float(np.linalg.norm(S))
        lip_S = float(np.sum((loss_and_grad_S(S + eps * D, action_predictors(M, P), data)[1]
                              - gS) * D)) / eps
    scales = [1.0 / np.sqrt(v) if v > 0 and np.isfinite(v) else 1.0
              for v in (lip_S, lip_M, lip_P)]
    return scales, first


def minimise_joint(state, data, n_steps, maxcor=30):
    """Bound-constrained L-BFGS on all of ``(S, M, P) >= 0`` at once; returns the final loss.

    Alternating blocks zig-zag along the valleys that couple S with P and M (the gauge moves
    them together); one quasi-Newton model over all blocks follows the coupled valley, in fewer
    evaluations (``bench/bench_solver.py`` compares it with the alternating blocks). The blocks
    are rescaled first (:func:`_block_scales`). A single long run drifts along the gauge orbit
    (the norms of S and M double over 500 iterations, spoiling the scaling), so the run is
    restarted after ``n_steps`` iterations, after the caller renormalises. The strong-Wolfe line
    search of L-BFGS-B makes every accepted step a descent step. ``maxcor`` pairs of memory:
    more pairs save evaluations, but ``setulb``'s work grows with ``maxcor`` times the parameter
    count, so large problems keep fewer (``SNet`` picks; ``bench/bench_scaling.py --plateau``
    measures the trade).
    """
    from scipy.optimize import Bounds, minimize
    (cS, cM, cP), first = _block_scales(state, data)
    shapes = (state.S.shape, state.M.shape, state.P.shape)
    sizes = np.cumsum([0] + [int(np.prod(sh)) for sh in shapes])
    scales = (cS, cM, cP)
    x0 = np.concatenate([state.S.ravel() / cS, state.M.ravel() / cM, state.P.ravel() / cP])

    def unpack(x):
        return [x[sizes[k]:sizes[k + 1]].reshape(shapes[k]) * scales[k] for k in range(3)]

    def fun(x):
        if x is x0 or np.array_equal(x, x0):
            loss, *grads = first
        else:
            loss, *grads = loss_and_grads(*unpack(x), data)
        return loss, np.concatenate([g.ravel() * c for g, c in zip(grads, scales)])

    with scipy_blas_single_threaded():
        res = minimize(fun, x0, jac=True, method='L-BFGS-B', bounds=Bounds(0.0, np.inf),
                       options={'maxiter': n_steps, 'maxcor': maxcor, 'ftol': 1e-15,
                                'gtol': 1e-15})
    state.S, state.M, state.P = (np.maximum(v, 0.0) for v in unpack(res.x))
    return float(res.fun)


def gauge_M(M, P, m_norm):
    """Rescale ``M`` to Frobenius norm ``m_norm`` in place; ``P`` compensates (same output)."""
    c = np.linalg.norm(M) / m_norm
    if c > 0:
        M /= c
        P *= c


def gauge_S(S, P, s_norm):
    """Rescale ``S`` to Frobenius norm ``s_norm`` in place; ``P`` compensates (same output)."""
    c = np.linalg.norm(S) / s_norm
    if c > 0:
        S /= c
        P *= c * c


def validation_rmse(S, Pa, data):
    """RMSE (eq. 4) of the model on ``data``, from its codes (one image product)."""
    O0, O1 = data.codes(S)
    loss = loss_from_codes(O0, O1, Pa, S @ S.T, data)[0]
    return float(np.sqrt(max(2.0 * loss, 0.0) / (data.n_samples * data.n_pixels)))


# -- Algorithm 1 ----------------------------------------------------------------------------------

def run(state, data, settings, val_data=None, callback=None, time_budget_s=None):
    """Iterate from ``state`` until a stopping rule; return ``(best, n_iter, stopped)``.

    The iterations are those of ``settings`` (the joint solver, the alternating blocks or
    Algorithm 1's plain steps). With ``m_k`` the monitored RMSE of iteration ``k`` (validation if
    given, else training) and ``b_k = min(m_1, ..., m_k)``, stop after iteration ``k`` once

    - patience rule: ``m`` has not come below ``r (1 - tol)`` for ``patience`` consecutive
      iterations, where ``r`` is the last ``m`` that did (``r`` starts at infinity);
    - plateau rule (``plateau_window`` ``w > 0``): ``b_{k-w} - b_k <= plateau_tol * b_k`` with
      ``k - w >= max(1, alternating_start)``, i.e. the last ``w`` iterations, all after the
      alternating start, improved the best by at most a relative ``plateau_tol``;
    - or the time budget is spent.

    The parameters of the best iteration are returned (early stopping); ``state.stop_reason``
    says which rule ended the run (``'max_iter'`` if none did).
    """
    n_cells = data.n_samples * data.n_pixels
    start = time.perf_counter()
    A, B = code_stats(state.S, data)
    G = state.S @ state.S.T
    if not np.any(state.P):
        state.P = solve_P(state.P + 1e-3, state.M, G, A, B, data.yy, 4 * settings.p_steps,
                          settings.plain)
    best = None
    best_metric, reference, since_best, stopped = np.inf, np.inf, 0, False
    best_by_iter = []                      # b_k of the plateau rule
    window = int(settings.plateau_window)
    state.stop_reason = 'max_iter'
    it = 0
    for it in range(1, settings.max_iter + 1):
        if settings.plain:
            state.P = solve_P(state.P, state.M, G, A, B, data.yy, settings.p_steps, True)
            state.M = solve_M(state.M, state.P, G, A, B, settings.m_steps, True)
            gauge_M(state.M, state.P, settings.m_norm)
            loss = step_S(state, action_predictors(state.M, state.P), data, settings.s_steps)
            gauge_S(state.S, state.P, settings.s_norm)
            A, B = code_stats(state.S, data)
            G = state.S @ state.S.T
        elif settings.alternating or it <= settings.alternating_start:
            state.P = solve_P(state.P, state.M, G, A, B, data.yy, settings.p_steps)
            state.M = solve_M(state.M, state.P, G, A, B, settings.m_steps)
            gauge_M(state.M, state.P, settings.m_norm)
            s_steps = settings.s_steps if settings.alternating else settings.start_s_steps
            loss = minimise_S(state, action_predictors(state.M, state.P), data, s_steps)
            gauge_S(state.S, state.P, settings.s_norm)
            A, B = code_stats(state.S, data)
            G = state.S @ state.S.T
        else:
            loss = minimise_joint(state, data, settings.s_steps, settings.maxcor)
            gauge_M(state.M, state.P, settings.m_norm)
            gauge_S(state.S, state.P, settings.s_norm)

        train_rmse = float(np.sqrt(max(2.0 * loss, 0.0) / n_cells))
        record = {'iter': it, 'train_rmse': train_rmse,
                  'time_s': time.perf_counter() - start}
        metric = train_rmse
        if val_data is not None:
            metric = validation_rmse(state.S, action_predictors(state.M, state.P), val_data)
            record['val_rmse'] = metric
        state.history.append(record)
        if callback is not None:
            callback(record)
        if metric < best_metric:
            best_metric = metric
            best = (state.S.copy(), state.M.copy(), state.P.copy(), it)
        best_by_iter.append(best_metric)
        if metric < reference * (1.0 - settings.tol):
            reference, since_best = metric, 0
        else:
            since_best += 1
            if since_best >= settings.patience:
                stopped, state.stop_reason = True, 'patience'
                break
        if window > 0 and it - window >= max(1, settings.alternating_start):
            gain = best_by_iter[it - window - 1] - best_metric
            if gain <= settings.plateau_tol * best_metric:
                stopped, state.stop_reason = True, 'plateau'
                break
        if time_budget_s is not None and record['time_s'] >= time_budget_s:
            stopped, state.stop_reason = True, 'time_budget'
            break
    if best is None:
        best = (state.S.copy(), state.M.copy(), state.P.copy(), it)
    return best, it, stopped
