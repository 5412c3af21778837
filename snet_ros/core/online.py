# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Online SNet: update S, M and P from each new triplet with bounded memory and forgetting.

The batch solver (:mod:`snet_ros.core._solver`) minimises the loss of eq. (3) over a fixed set of
triplets. Online, the target is the exponentially forgotten loss over the stream seen so far::

    L_t(S, M, P) = 1/2 sum_{i <= t, t - i < N_b} lambda^(t - i) || S^T P^{a_i} S x_i - y_i ||^2,

with ``lambda`` the forgetting factor and ``N_b`` the buffer size (a triplet older than ``N_b``
has weight below ``lambda^N_b`` and is dropped).

Design
------
- **Replay buffer** (ring of the last ``N_b`` triplets, with their stream index): it holds all
  the data the S block needs. A triplet's weight ``lambda^(t - i)`` is recomputed from its index,
  so forgetting costs nothing per triplet. Since the model is linear in ``x``, the weighted loss
  is the plain loss on ``(sqrt(w) x, sqrt(w) y)``, and the S block reuses the batch solver's
  L-BFGS-B (:func:`snet_ros.core._solver.minimise_S`) on that rescaled buffer.
- **Code statistics** ``A_a = sum w o0 o0^T`` and ``B_a = sum w o0 o1^T`` (``o = S x``, ns x ns
  per action), kept equal to the buffer's with the current S: every triplet ages them by
  ``lambda`` and adds a rank-1 term, an evicted triplet subtracts its own. They are recomputed
  from the buffer after each S step (which also clears rounding drift). With them the P and M
  blocks are exact convex quadratics that never touch an image, so each triplet gets a few
  FISTA steps on P and M (O(Nm nm ns^2) each, independent of Ns and of the stream length).
- **S every** ``s_every`` **triplets**: ``s_steps`` L-BFGS-B iterations on the weighted buffer,
  O(N_b Ns ns) per evaluation.

Memory bound (float64)::

    buffer: 2 N_b Ns + 2 N_b          statistics: 2 Nm ns^2 + Nm
    parameters: ns Ns + Nm nm + nm ns^2

Sizes are in float64 words (``N_b = 3000`` by default; with the default ``lambda = 0.9995``
the oldest triplet kept has weight ``lambda^N_b``, about 0.22). The buffer dominates, and
nothing grows with the number of triplets seen (``history_`` keeps the last 1000 records).
The pixel-space alternative (``x x^T`` per action, ``Nm Ns^2`` words) grows with the square
of the pixel count, so code-space statistics and a bounded buffer are what scales;
``memory_bytes`` reports the real figure and ``bench/bench_online.py`` measures it.

New actions
-----------
An action id ``>= n_actions_`` (a move the quantiser had not seen when the model was made) grows
``M`` by one row per new id (ids skipped in between get rows too). A new row starts as the MF
activation of the nearest known action by motion vector when ``motion`` is given and some known
action has one, else as the mean row of the actions seen so far. ``M`` is then rescaled to the
gauge of the new action count, with ``P`` compensating, so known actions' predictions do not
change. Every growth is logged and listed in ``grown_actions_``; ``new_actions='error'`` raises
instead.
"""

from __future__ import annotations

import logging
import math
import os
import time
from typing import TYPE_CHECKING, Any, Self

import numpy as np
from numpy.typing import ArrayLike

from . import _solver
from .base import PredictorMixin, json_params
from .errors import ModelFileError
from .persistence import check_history, load_npz, model_file_errors, save_npz_atomic
from .validation import (
    check_actions,
    check_images,
    check_is_fitted,
    check_random_state,
    check_triplets,
)

if TYPE_CHECKING:
    from .model import SNet

__all__ = ['OnlineSNet']

_LOG = logging.getLogger(__name__)
_KIND = 'snet_ros.OnlineSNet'
_VERSION = 1
_HISTORY_SIZE = 1000


def _add_outer(A, actions, U, V, weights):
    """``A[a_i] += w_i u_i v_i^T`` for every row ``i`` (repeated actions accumulate)."""
    if U.shape[0] == 1:
        A[actions[0]] += weights[0] * np.outer(U[0], V[0])
    else:
        np.add.at(A, actions, np.einsum('n,nr,nt->nrt', weights, U, V))


class OnlineSNet(PredictorMixin):
    """SNet updated from a stream of triplets, with forgetting and a bounded replay buffer.

    Each :meth:`partial_fit` call ages the statistics by ``forgetting`` per triplet, adds the new
    triplets, takes ``p_steps`` and ``m_steps`` accelerated projected gradient steps on the P and
    M blocks of the forgotten loss (see the module docstring), and every ``s_every`` triplets
    ``s_steps`` L-BFGS-B iterations on S over the weighted buffer.

    Unlike :class:`SNet`, the model depends on the order of the triplets: that order is the
    data of a stream (forgetting weighs recent triplets more, and the warm-up and the S steps
    follow the count of triplets seen). Only within one :meth:`partial_fit` call with
    ``forgetting=1`` is the order free, since every buffered triplet then weighs the same.

    Parameters
    ----------
    n_sensors : int, default=9
        Number of receptive fields ``ns``.
    n_motors : int, default=9
        Number of movement fields ``nm``.
    n_actions : int, optional
        Initial size of the action space (it grows when larger ids arrive); the first batch's
        ``max(actions) + 1`` if None.
    retina_shape : tuple of int, optional
        ``(height, width)``, kept for drawing maps.
    forgetting : float, default=0.9995
        ``lambda`` in (0, 1]: a triplet ``k`` triplets old has weight ``lambda^k``
        (``1 / (1 - lambda)`` triplets of effective memory; 1 is a sliding window). The default
        keeps 2000 triplets of memory, about 25 per action of the 81 ActXY actions: a shorter
        memory adapts sooner but holds too few triplets per action to fit P and M well
        (``python -m snet_ros.experiments.adaptation`` measures the recovery).
    buffer_size : int, default=3000
        ``N_b``, the most triplets kept; older ones are dropped.
    p_steps, m_steps : int, default=5
        FISTA steps on P and M per :meth:`partial_fit` call.
    s_every : int, default=50
        Triplets between S steps.
    s_steps : int, default=10
        L-BFGS-B iterations per S step. Fewer, longer S steps learn faster for the same work,
        because L-BFGS-B restarts its curvature memory at every call (the adaptation
        experiment, ``python -m snet_ros.experiments.adaptation``, measures the recovery).
    warmup : int, default=200
        No parameter is updated until the buffer holds this many triplets (a few triplets would
        pull P and M of a batch-fitted model onto them).
    s_norm, m_norm : float, optional
        Fixed Frobenius norms of S and M; ``sqrt(n_sensors)`` and ``sqrt(n_actions_)`` if None
        (the latter follows the action count as it grows), as in :class:`SNet`.
    init : {'partition', 'uniform'}, default='partition'
        Starting point when not made by :meth:`from_batch` (see :class:`SNet`).
    init_noise : float, default=0.01
    new_actions : {'grow', 'error'}, default='grow'
        What an action id ``>= n_actions_`` does: grow ``M`` (see the module docstring) or raise
        ``ValueError``.
    s_block : {'S', 'joint'}, default='S'
        What the periodic step optimises on the buffer: S alone
        (:func:`snet_ros.core._solver.minimise_S`) or S, M and P together
        (:func:`snet_ros.core._solver.minimise_joint`).
    random_state : None, int or numpy.random.Generator, default=0
        Only used for the starting point.

    Attributes
    ----------
    S_ : ndarray of shape (n_sensors, Ns)
    M_ : ndarray of shape (n_actions_, n_motors)
    P_ : ndarray of shape (n_motors, n_sensors, n_sensors)
    code_xx_, code_xy_ : ndarray of shape (n_actions_, n_sensors, n_sensors)
        Forgotten code statistics ``A_a`` and ``B_a`` of the buffer under the current S.
    action_weight_ : ndarray of shape (n_actions_,)
        Forgotten triplet count per action, ``sum_i w_i [a_i = a]`` over the buffer.
    n_pixels_, n_actions_ : int
    n_seen_ : int
        Triplets received so far.
    n_s_steps_ : int
        S steps taken.
    grown_actions_ : list of dict
        ``{'action', 'at_triplet', 'init'}`` for each action added after the start.
    prequential_rmse_ : float
        Forgotten RMSE of predictions made before learning from each triplet (see the property).
    history_ : list of dict
        After each S step: ``n_seen``, ``buffer_rmse`` (weighted RMSE on the buffer),
        ``prequential_rmse``, ``time_s``; the last 1000 records.
    """

    _PARAM_NAMES = ('n_sensors', 'n_motors', 'n_actions', 'retina_shape', 'forgetting',
                    'buffer_size', 'p_steps', 'm_steps', 's_every', 's_steps', 'warmup',
                    's_norm', 'm_norm', 'init', 'init_noise', 'new_actions', 's_block',
                    'random_state')

    def __init__(self, n_sensors: int = 9, n_motors: int = 9, *, n_actions: int | None = None,
                 retina_shape: tuple[int, int] | None = None, forgetting: float = 0.9995,
                 buffer_size: int = 3000, p_steps: int = 5, m_steps: int = 5,
                 s_every: int = 50, s_steps: int = 10, warmup: int = 200,
                 s_norm: float | None = None, m_norm: float | None = None,
                 init: str = 'partition', init_noise: float = 0.01, new_actions: str = 'grow',
                 s_block: str = 'S', random_state: int | np.random.Generator | None = 0) -> None:
        self.n_sensors = n_sensors
        self.n_motors = n_motors
        self.n_actions = n_actions
        self.retina_shape = retina_shape
        self.forgetting = forgetting
        self.buffer_size = buffer_size
        self.p_steps = p_steps
        self.m_steps = m_steps
        self.s_every = s_every
        self.s_steps = s_steps
        self.warmup = warmup
        self.s_norm = s_norm
        self.m_norm = m_norm
        self.init = init
        self.init_noise = init_noise
        self.new_actions = new_actions
        self.s_block = s_block
        self.random_state = random_state

    # -- configuration ----------------------------------------------------------------------------

    def get_params(self) -> dict[str, Any]:
        """Return the constructor's keyword arguments as JSON (a Generator seed becomes None)."""
        params = json_params(self, self._PARAM_NAMES)
        for name in ('n_sensors', 'n_motors', 'buffer_size', 'p_steps', 'm_steps', 's_every',
                     's_steps', 'warmup'):
            params[name] = int(params[name])
        return params

    def _check_params(self, caller):
        for name in ('n_sensors', 'n_motors', 'buffer_size', 'p_steps', 'm_steps', 's_every',
                     's_steps'):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                msg = f'{caller}: {name} must be a positive integer, got {value!r}'
                raise ValueError(msg)
        if not isinstance(self.warmup, (int, np.integer)) or self.warmup < 0:
            msg = f'{caller}: warmup must be an integer >= 0, got {self.warmup!r}'
            raise ValueError(msg)
        if not (isinstance(self.forgetting, (int, float, np.floating))
                and 0.0 < self.forgetting <= 1.0):
            msg = f'{caller}: forgetting must be in (0, 1], got {self.forgetting!r}'
            raise ValueError(msg)
        if self.new_actions not in ('grow', 'error'):
            msg = f"{caller}: new_actions must be 'grow' or 'error', got {self.new_actions!r}"
            raise ValueError(msg)
        if self.s_block not in ('S', 'joint'):
            msg = f"{caller}: s_block must be 'S' or 'joint', got {self.s_block!r}"
            raise ValueError(msg)
        if self.init not in ('partition', 'uniform'):
            msg = f"{caller}: init must be 'partition' or 'uniform', got {self.init!r}"
            raise ValueError(msg)
        for name in ('s_norm', 'm_norm'):
            value = getattr(self, name)
            if value is not None and not value > 0:
                msg = f'{caller}: {name} must be > 0 or None, got {value!r}'
                raise ValueError(msg)

    def _s_norm(self):
        return float(self.s_norm or math.sqrt(self.n_sensors))

    def _m_norm(self):
        return float(self.m_norm or math.sqrt(self.n_actions_))

    # -- state ------------------------------------------------------------------------------------

    def _allocate(self, n_pixels, n_actions, S, M, P):
        """Set the parameters and empty statistics and buffer."""
        # the S step's L-BFGS-B lives in scipy.optimize, whose first import is slow: pay it
        # here, when the model is made, not inside the first S step of a live stream
        import scipy.optimize  # noqa: F401
        ns, nb = self.n_sensors, int(self.buffer_size)
        self.S_, self.M_, self.P_ = S, M, P
        self.n_pixels_, self.n_actions_ = int(n_pixels), int(n_actions)
        self.code_xx_ = np.zeros((n_actions, ns, ns))
        self.code_xy_ = np.zeros((n_actions, ns, ns))
        self.action_weight_ = np.zeros(n_actions)
        self._yy = 0.0
        self._buf_x = np.zeros((nb, n_pixels))
        self._buf_y = np.zeros((nb, n_pixels))
        self._buf_a = np.full(nb, -1, dtype=np.int64)
        self._buf_t = np.full(nb, -1, dtype=np.int64)
        self._buf_count = np.zeros(n_actions, dtype=np.int64)   # triplets per action
        self._buf_len = 0
        self._buf_head = 0          # next slot to write (the oldest once the ring is full)
        self._motion_sum = None     # (n_actions, d) running motion sums, when motion is given
        self._motion_count = np.zeros(n_actions)
        self.n_seen_ = 0
        self.n_s_steps_ = 0
        self._since_s = 0
        self._preq_sum, self._preq_weight = 0.0, 0.0
        self.grown_actions_ = []
        self.history_ = []

    def _init_from_scratch(self, n_pixels, n_actions):
        rng = check_random_state(self.random_state)
        state = _solver.init_state(n_pixels, n_actions, self.n_sensors, self.n_motors, rng,
                                   noise=self.init_noise, init=self.init,
                                   s_norm=self._s_norm(), m_norm=float(
                                       self.m_norm or math.sqrt(n_actions)))
        self._allocate(n_pixels, n_actions, state.S, state.M, state.P)

    @classmethod
    def from_batch(cls, model: SNet | OnlineSNet, I0: ArrayLike | None = None,
                   I1: ArrayLike | None = None, actions: ArrayLike | None = None,
                   **params: Any) -> Self:
        """Start an online model from a fitted :class:`SNet` (or OnlineSNet) ``model``.

        Parameters
        ----------
        model : SNet
            Fitted; its ``S_``, ``M_``, ``P_`` are copied, and ``n_sensors``, ``n_motors``,
            ``retina_shape``, ``s_norm`` and ``m_norm`` default to its own.
        I0, I1 : array-like of shape (n, Ns), optional
        actions : array-like of int of shape (n,), optional
            Triplets (typically the batch training set, in its order) to preload into the buffer
            and statistics, as if streamed, without updating the parameters. Without them the
            buffer starts empty and updates wait for ``warmup`` triplets.
        **params
            Other constructor arguments.
        """
        caller = 'OnlineSNet.from_batch'
        check_is_fitted(model, 'S_', caller)
        S, M, P = (np.array(a, dtype=np.float64) for a in (model.S_, model.M_, model.P_))
        for name in ('n_sensors', 'n_motors', 'retina_shape', 's_norm', 'm_norm'):
            if name not in params and hasattr(model, name):
                params[name] = getattr(model, name)
        if params.get('n_sensors', S.shape[0]) != S.shape[0] or \
                params.get('n_motors', M.shape[1]) != M.shape[1]:
            msg = (f'{caller} (params): n_sensors and n_motors must match the model '
                   f'({S.shape[0]}, {M.shape[1]})')
            raise ValueError(msg)
        params.setdefault('n_actions', int(M.shape[0]))
        online = cls(**params)
        online._check_params(caller)
        online._allocate(S.shape[1], M.shape[0], S, M, P)
        if I0 is not None or I1 is not None or actions is not None:
            if I0 is None or I1 is None or actions is None:
                msg = f'{caller} (I0, I1, actions): give all three or none'
                raise ValueError(msg)
            X, Y, acts = check_triplets(I0, I1, actions, caller, n_pixels=S.shape[1],
                                        n_actions=M.shape[0])
            online._ingest(X, Y, acts)
        return online

    # -- the stream -------------------------------------------------------------------------------

    def partial_fit(self, I0: ArrayLike, I1: ArrayLike, actions: ArrayLike,
                    motion: ArrayLike | None = None) -> Self:
        """Update the model from one triplet or a mini-batch of consecutive triplets.

        A mini-batch of ``n`` enters the buffer and the statistics exactly as ``n`` single calls
        would (the newest has weight 1, the first ``lambda^(n-1)``), but gets one round of
        ``p_steps`` and ``m_steps`` instead of ``n``. Before learning, each triplet is scored
        by the current model (``prequential_rmse_``).

        Parameters
        ----------
        I0, I1 : array-like of shape (n, Ns) or (Ns,)
            Images before and after the move (one triplet may be given as 1-D rows).
        actions : array-like of int of shape (n,), or int
            Action ids; ids ``>= n_actions_`` grow the model (see ``new_actions``).
        motion : array-like of shape (n, d) or (d,), optional
            Motion vectors of the moves, used to initialise the MF of a new action from the
            nearest known action.

        Returns
        -------
        self
        """
        caller = 'OnlineSNet.partial_fit'
        self._check_params(caller)
        if np.ndim(I0) == 1 and np.ndim(I1) == 1 and np.ndim(actions) == 0:
            I0, I1, actions = np.asarray(I0)[None], np.asarray(I1)[None], np.asarray(actions)[None]
            if motion is not None and np.ndim(motion) == 1:
                motion = np.asarray(motion)[None]
        fitted = getattr(self, 'S_', None) is not None
        X, Y, acts = check_triplets(I0, I1, actions, caller,
                                    n_pixels=self.n_pixels_ if fitted else None)
        if motion is not None:
            motion = check_images(motion, 'motion', caller)
            if motion.shape[0] != X.shape[0]:
                msg = (f'{caller} (motion): expected {X.shape[0]} rows like I0, '
                       f'got {motion.shape[0]}')
                raise ValueError(msg)
            if fitted and self._motion_sum is not None and \
                    motion.shape[1] != self._motion_sum.shape[1]:
                msg = (f'{caller} (motion): expected {self._motion_sum.shape[1]} columns, '
                       f'got {motion.shape[1]}')
                raise ValueError(msg)
        if not fitted:
            n_actions = int(self.n_actions or 0)
            if self.new_actions == 'error' and self.n_actions is not None and \
                    acts.max() >= n_actions:
                self._raise_new_action(caller, acts, n_actions)
            self._init_from_scratch(X.shape[1], max(n_actions, int(acts.max()) + 1))
        elif acts.max() >= self.n_actions_:
            if self.new_actions == 'error':
                self._raise_new_action(caller, acts, self.n_actions_)
            self._grow(acts, motion)
        self._track_prequential(X, Y, acts)
        self._ingest(X, Y, acts, motion)
        if self._buf_len >= self.warmup:
            self._update_P_M()
            self._since_s += X.shape[0]
            if self._since_s >= self.s_every:
                self._since_s = 0
                self._solve_on_buffer()
        return self

    @staticmethod
    def _raise_new_action(caller, acts, n_actions):
        msg = (f'{caller} (actions): action id {int(acts.max())} is out of range '
               f"[0, {n_actions}); use new_actions='grow' to add it")
        raise ValueError(msg)

    def _grow(self, acts, motion):
        """Add rows to M and the statistics for the ids ``>= n_actions_`` in ``acts``."""
        old, new = self.n_actions_, int(acts.max()) + 1
        seen = self.action_weight_ > 0
        mean_row = self.M_[seen].mean(axis=0) if np.any(seen) else self.M_.mean(axis=0)
        rows = np.tile(mean_row, (new - old, 1))
        labels = ['mean'] * (new - old)
        known = None
        if motion is not None and self._motion_sum is not None:
            known = np.flatnonzero(self._motion_count > 0)
        for a in range(old, new):
            hits = np.flatnonzero(acts == a)
            if hits.size and known is not None and known.size:
                vec = motion[hits].mean(axis=0)
                means = self._motion_sum[known] / self._motion_count[known, None]
                nearest = int(known[np.argmin(np.sum((means - vec) ** 2, axis=1))])
                rows[a - old] = self.M_[nearest]
                labels[a - old] = f'nearest:{nearest}'
        ns = self.n_sensors
        self.M_ = np.vstack([self.M_, rows])
        self.code_xx_ = np.concatenate([self.code_xx_, np.zeros((new - old, ns, ns))])
        self.code_xy_ = np.concatenate([self.code_xy_, np.zeros((new - old, ns, ns))])
        self.action_weight_ = np.concatenate([self.action_weight_, np.zeros(new - old)])
        self._motion_count = np.concatenate([self._motion_count, np.zeros(new - old)])
        self._buf_count = np.concatenate([self._buf_count, np.zeros(new - old, dtype=np.int64)])
        if self._motion_sum is not None:
            self._motion_sum = np.vstack([self._motion_sum,
                                          np.zeros((new - old, self._motion_sum.shape[1]))])
        self.n_actions_ = new
        _solver.gauge_M(self.M_, self.P_, self._m_norm())
        for a, label in zip(range(old, new), labels):
            self.grown_actions_.append({'action': a, 'at_triplet': int(self.n_seen_),
                                        'init': label})
            _LOG.info('OnlineSNet: new action %d at triplet %d, MF row from %s', a,
                      self.n_seen_, label)

    def _track_prequential(self, X, Y, acts):
        """Score the model on triplets it has not learnt from yet (test-then-train)."""
        codes = X @ self.S_.T
        Pa = _solver.action_predictors(self.M_[acts], self.P_)
        err = np.einsum('nrt,nt->nr', Pa, codes) @ self.S_ - Y
        mse = np.mean(err * err, axis=1)
        lam, n = float(self.forgetting), mse.shape[0]
        decay = lam ** np.arange(n - 1, -1, -1, dtype=np.float64)   # as the loss forgets
        self._preq_sum = lam ** n * self._preq_sum + float(decay @ mse)
        self._preq_weight = lam ** n * self._preq_weight + float(decay.sum())

    @property
    def prequential_rmse_(self) -> float:
        """RMSE of each triplet's prediction made before learning from it.

        Forgotten like the loss: ``sqrt(sum_i lambda^(t-i) mse_i / sum_i lambda^(t-i))``. A rise
        signals a change of environment; no test set is needed.
        """
        check_is_fitted(self, 'S_', 'OnlineSNet.prequential_rmse_')
        if self._preq_weight == 0:
            return math.nan
        return math.sqrt(self._preq_sum / self._preq_weight)

    def _ingest(self, X, Y, acts, motion=None):
        """Age the statistics, drop what leaves the buffer, add the new triplets (no update)."""
        n, nb, lam = X.shape[0], int(self.buffer_size), float(self.forgetting)
        if motion is not None:
            if self._motion_sum is None:
                self._motion_sum = np.zeros((self.n_actions_, motion.shape[1]))
            np.add.at(self._motion_sum, acts, motion)
            np.add.at(self._motion_count, acts, 1.0)
        if n > nb:  # only the last nb can stay; the others would be dropped at once
            X, Y, acts = X[-nb:], Y[-nb:], acts[-nb:]
        stamps = self.n_seen_ + (n - X.shape[0]) + np.arange(X.shape[0])
        self.n_seen_ += n
        if lam < 1.0:
            decay = lam ** n
            self.code_xx_ *= decay
            self.code_xy_ *= decay
            self.action_weight_ *= decay
            self._yy *= decay
        k = X.shape[0]
        n_evict = max(0, self._buf_len + k - nb)
        if n_evict:
            slots = (self._buf_head - self._buf_len + np.arange(n_evict)) % nb   # the oldest
            gone = self._buf_a[slots]
            self._accumulate(self._buf_x[slots], self._buf_y[slots], gone,
                             self._buf_t[slots], sign=-1.0)
            np.subtract.at(self._buf_count, gone, 1)
            # an action with no triplet left has statistics that are rounding noise, not ~0:
            # its M row would get a step 1 / lambda_max(noise); make them exactly 0
            empty = gone[self._buf_count[gone] == 0]
            self.code_xx_[empty] = 0.0
            self.code_xy_[empty] = 0.0
            self.action_weight_[empty] = 0.0
        slots = (self._buf_head + np.arange(k)) % nb
        self._buf_x[slots], self._buf_y[slots] = X, Y
        self._buf_a[slots], self._buf_t[slots] = acts, stamps
        self._buf_head = int((self._buf_head + k) % nb)
        self._buf_len = min(nb, self._buf_len + k)
        np.add.at(self._buf_count, acts, 1)
        self._accumulate(X, Y, acts, stamps, sign=1.0)

    def _weights(self, stamps):
        return float(self.forgetting) ** (self.n_seen_ - 1 - stamps).astype(np.float64)

    def _accumulate(self, X, Y, acts, stamps, sign):
        w = sign * self._weights(stamps)
        O0, O1 = X @ self.S_.T, Y @ self.S_.T
        _add_outer(self.code_xx_, acts, O0, O0, w)
        _add_outer(self.code_xy_, acts, O0, O1, w)
        np.add.at(self.action_weight_, acts, w)
        self._yy += float(np.dot(w, np.einsum('ij,ij->i', Y, Y)))

    def _update_P_M(self):
        """Take a few FISTA steps on P, then on M, of the forgotten loss (from the statistics)."""
        G = self.S_ @ self.S_.T
        A, B = self.code_xx_, self.code_xy_
        P = self.P_
        n_p = int(self.p_steps)
        if not np.any(P):  # from scratch: start inside the orthant, as the batch solver does
            P, n_p = P + 1e-3, 4 * n_p
        self.P_ = _solver.solve_P(P, self.M_, G, A, B, 0.0, n_p)
        self.M_ = _solver.solve_M(self.M_, self.P_, G, A, B, int(self.m_steps))
        _solver.gauge_M(self.M_, self.P_, self._m_norm())

    def buffer_data(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return the buffer in stream order: ``(I0, I1, actions, weights)``.

        ``weights[i] = forgetting^(n_seen_ - 1 - index_i)``, 1 for the newest triplet.
        """
        check_is_fitted(self, 'S_', 'OnlineSNet.buffer_data')
        nb = int(self.buffer_size)
        start = (self._buf_head - self._buf_len) % nb
        slots = (start + np.arange(self._buf_len)) % nb
        return (self._buf_x[slots], self._buf_y[slots], self._buf_a[slots],
                self._weights(self._buf_t[slots]))

    def refine(self, n_rounds: int = 1) -> Self:
        """Spend idle time on the buffer: ``n_rounds`` joint L-BFGS-B rounds, no new data.

        Between triplets (one every ``1 / rate`` s, far longer than a :meth:`partial_fit` call;
        ``bench/bench_online.py`` times it) the learner can keep descending the forgotten loss of
        the triplets it already holds: each round is ``s_steps`` iterations of the batch solver's
        joint step on S, M and P over the weighted buffer. With ``forgetting=1`` and a buffer
        holding a whole training set this is the batch objective; rounds then descend to a local
        minimum of it, which need not be the batch solver's (the adaptation experiment's honesty
        check measures the gap).

        Returns
        -------
        self
        """
        check_is_fitted(self, 'S_', 'OnlineSNet.refine')
        if not isinstance(n_rounds, (int, np.integer)) or n_rounds < 0:
            msg = f'OnlineSNet.refine: n_rounds must be a nonnegative integer, got {n_rounds!r}'
            raise ValueError(msg)
        for _ in range(int(n_rounds)):
            self._solve_on_buffer(block='joint')
        return self

    def _solve_on_buffer(self, block=None):
        """L-BFGS-B on S (or all blocks) over the weighted buffer, then refresh the statistics."""
        block = block or self.s_block
        t0 = time.perf_counter()
        X, Y, acts, w = self.buffer_data()
        root = np.sqrt(w)[:, None]
        # float32 image products as in SNet.fit (about twice as fast; reductions stay float64)
        data = _solver.prepare_data(X * root, Y * root, acts, self.n_actions_, dtype=np.float32)
        state = _solver.SolverState(self.S_.copy(), self.M_.copy(), self.P_.copy())
        if block == 'joint':
            loss = _solver.minimise_joint(state, data, int(self.s_steps))
            _solver.gauge_M(state.M, state.P, self._m_norm())
        else:
            loss = _solver.minimise_S(state, _solver.action_predictors(state.M, state.P), data,
                                      int(self.s_steps))
        _solver.gauge_S(state.S, state.P, self._s_norm())
        self.S_, self.M_, self.P_ = state.S, state.M, state.P
        self.code_xx_, self.code_xy_ = _solver.code_stats(self.S_, data)
        self.action_weight_ = np.bincount(acts, weights=w, minlength=self.n_actions_)
        self._yy = data.yy
        self.n_s_steps_ += 1
        wsum = float(w.sum())
        self.history_.append({
            'n_seen': int(self.n_seen_),
            'buffer_rmse': float(math.sqrt(max(2.0 * loss, 0.0) / (wsum * self.n_pixels_))),
            'prequential_rmse': self.prequential_rmse_,
            'time_s': time.perf_counter() - t0})
        del self.history_[:-_HISTORY_SIZE]

    # -- prediction -------------------------------------------------------------------------------

    def predict(self, I0: ArrayLike, actions: ArrayLike) -> np.ndarray:
        """Predicted images after the moves.

        Parameters
        ----------
        I0 : array-like of shape (n, Ns)
        actions : array-like of int of shape (n,)
            Ids in ``[0, n_actions_)``.

        Returns
        -------
        ndarray of shape (n, Ns)
        """
        caller = 'OnlineSNet.predict'
        check_is_fitted(self, 'S_', caller)
        I0 = check_images(I0, 'I0', caller, self.n_pixels_)
        actions = check_actions(actions, 'actions', caller, I0.shape[0], self.n_actions_)
        Pa = _solver.action_predictors(self.M_, self.P_)
        codes = I0 @ self.S_.T
        return np.einsum('nrt,nt->nr', Pa[actions], codes) @ self.S_

    @property
    def n_buffered_(self) -> int:
        """Triplets in the replay buffer now (at most ``buffer_size``)."""
        return self._buf_len

    @property
    def ready_(self) -> bool:
        """True once updates have started: the buffer reached ``warmup`` or S has been stepped."""
        return self._buf_len >= self.warmup or self.n_s_steps_ > 0

    def to_snet(self) -> SNet:
        """Return a fitted :class:`SNet` holding a copy of the current S, M and P."""
        from .model import SNet
        check_is_fitted(self, 'S_', 'OnlineSNet.to_snet')
        model = SNet(self.n_sensors, self.n_motors, n_actions=self.n_actions_,
                     retina_shape=self.retina_shape, s_norm=self.s_norm, m_norm=self.m_norm,
                     random_state=None if isinstance(self.random_state, np.random.Generator)
                     else self.random_state)
        model.S_, model.M_, model.P_ = self.S_.copy(), self.M_.copy(), self.P_.copy()
        model.n_pixels_, model.n_actions_ = self.n_pixels_, self.n_actions_
        model.n_iter_, model.best_iter_, model.stopped_ = self.n_s_steps_, self.n_s_steps_, True
        model.history_ = [dict(h) for h in self.history_]
        return model

    def memory_bytes(self) -> int:
        """Bytes held by the buffer, statistics and parameters (bounded, see module docstring)."""
        check_is_fitted(self, 'S_', 'OnlineSNet.memory_bytes')
        arrays = (self._buf_x, self._buf_y, self._buf_a, self._buf_t, self.code_xx_,
                  self.code_xy_, self.action_weight_, self.S_, self.M_, self.P_,
                  self._motion_count)
        extra = 0 if self._motion_sum is None else self._motion_sum.nbytes
        return int(sum(a.nbytes for a in arrays) + extra)

    # -- persistence ------------------------------------------------------------------------------

    def save(self, path: str | os.PathLike) -> None:
        """Write the model, its statistics and its buffer to ``path`` (npz, atomic, no pickle).

        Loading it and going on with :meth:`partial_fit` gives the same results as never
        having saved.
        """
        check_is_fitted(self, 'S_', 'OnlineSNet.save')
        X, Y, acts, _ = self.buffer_data()
        nb = int(self.buffer_size)
        start = (self._buf_head - self._buf_len) % nb
        stamps = self._buf_t[(start + np.arange(self._buf_len)) % nb]
        arrays = {'S': self.S_, 'M': self.M_, 'P': self.P_, 'code_xx': self.code_xx_,
                  'code_xy': self.code_xy_, 'action_weight': self.action_weight_,
                  'buffer_I0': X, 'buffer_I1': Y, 'buffer_actions': acts,
                  'buffer_stamps': stamps, 'motion_count': self._motion_count}
        if self._motion_sum is not None:
            arrays['motion_sum'] = self._motion_sum
        meta = {'n_pixels': self.n_pixels_, 'n_actions': self.n_actions_,
                'n_seen': self.n_seen_, 'n_s_steps': self.n_s_steps_,
                'since_s': self._since_s, 'yy': self._yy,
                'prequential': [self._preq_sum, self._preq_weight],
                'grown_actions': self.grown_actions_, 'history': self.history_}
        save_npz_atomic(path, arrays, kind=_KIND, version=_VERSION, config=self.get_params(),
                        extra=meta)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Self:
        """Read a model written by :meth:`save`.

        Raises
        ------
        ModelFileError
            If the file is missing, corrupt, of another kind or version, or inconsistent.
        """
        arrays, meta = load_npz(path, kind=_KIND, version=_VERSION)
        with model_file_errors(path, 'OnlineSNet'):
            return cls._from_arrays(path, arrays, meta['config'], meta['extra'])

    @classmethod
    def _from_arrays(cls, path, arrays, config, info):
        try:
            model = cls(**config)
            n_pixels, n_actions = int(info['n_pixels']), int(info['n_actions'])
            X, Y = arrays['buffer_I0'], arrays['buffer_I1']
            acts, stamps = arrays['buffer_actions'], arrays['buffer_stamps']
            S, M, P = arrays['S'], arrays['M'], arrays['P']
            model._check_params('OnlineSNet.load')
        except (KeyError, TypeError, ValueError) as err:
            msg = f'{path}: incomplete or invalid OnlineSNet file ({err})'
            raise ModelFileError(msg) from err
        ns, nm, nb = model.n_sensors, model.n_motors, int(model.buffer_size)
        n_buf = X.shape[0] if X.ndim == 2 else -1
        expected = {'S': (ns, n_pixels), 'M': (n_actions, nm), 'P': (nm, ns, ns),
                    'code_xx': (n_actions, ns, ns), 'code_xy': (n_actions, ns, ns),
                    'action_weight': (n_actions,), 'buffer_I0': (n_buf, n_pixels),
                    'buffer_I1': (n_buf, n_pixels), 'buffer_actions': (n_buf,),
                    'buffer_stamps': (n_buf,), 'motion_count': (n_actions,)}
        for name, shape in expected.items():
            arr = arrays.get(name)
            if arr is None or arr.shape != shape or not np.all(np.isfinite(arr)):
                got = None if arr is None else arr.shape
                msg = (f'{path}: array {name} has shape {got} or non-finite entries, '
                       f'expected {shape}')
                raise ModelFileError(msg)
        if not 0 <= n_buf <= nb or (n_buf and (acts.min() < 0 or acts.max() >= n_actions)):
            msg = f'{path}: buffer of {n_buf} triplets does not fit buffer_size={nb}'
            raise ModelFileError(msg)
        model._allocate(n_pixels, n_actions, *(np.array(a, dtype=np.float64) for a in (S, M, P)))
        model.code_xx_ = np.array(arrays['code_xx'], dtype=np.float64)
        model.code_xy_ = np.array(arrays['code_xy'], dtype=np.float64)
        model.action_weight_ = np.array(arrays['action_weight'], dtype=np.float64)
        model._buf_x[:n_buf], model._buf_y[:n_buf] = X, Y
        model._buf_a[:n_buf] = acts
        model._buf_t[:n_buf] = stamps
        model._buf_len, model._buf_head = n_buf, n_buf % nb
        model._buf_count = np.bincount(acts.astype(np.int64), minlength=n_actions)
        model._motion_count = np.array(arrays['motion_count'], dtype=np.float64)
        if 'motion_sum' in arrays:
            model._motion_sum = np.array(arrays['motion_sum'], dtype=np.float64)
        try:
            model.n_seen_ = int(info['n_seen'])
            model.n_s_steps_ = int(info['n_s_steps'])
            model._since_s = int(info['since_s'])
            model._yy = float(info['yy'])
            model._preq_sum, model._preq_weight = (float(v) for v in info['prequential'])
        except (KeyError, TypeError, ValueError) as err:
            msg = f'{path}: incomplete OnlineSNet metadata ({err!r})'
            raise ModelFileError(msg) from err
        model.grown_actions_ = list(info.get('grown_actions', []))
        model.history_ = check_history(path, info.get('history', []))
        return model
