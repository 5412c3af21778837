# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The Sensorimotor Network (SNet) estimator, with a scikit-learn-like API."""

from __future__ import annotations

from collections.abc import Callable
import logging
import math
import os
from typing import Any, Self
import warnings

import numpy as np
from numpy.typing import ArrayLike

from . import _solver
from .base import PredictorMixin, json_params
from .errors import ConvergenceWarning, ModelFileError
from .persistence import check_history, load_npz, model_file_errors, save_npz_atomic
from .validation import (
    check_images,
    check_is_fitted,
    check_random_state,
    check_triplets,
    retina_shape_of,
)

__all__ = ['SNet']

_LOG = logging.getLogger(__name__)
_KIND = 'snet_ros.SNet'
# Default iterations per outer iteration of each solver (see ``s_steps``).
_S_STEPS = {'fast': 40, 'alternating': 10, 'plain': 1}
# Above this many parameters the joint solver restarts L-BFGS-B less often (s_steps 100) and
# keeps less curvature memory (maxcor 10): each restart costs scipy O(n_params) of Python bound
# handling and each step O(maxcor n_params), which small problems do not notice next to the
# image products but large ones do (measured by ``bench/bench_scaling.py --plateau``).
_LARGE_PROBLEM = 20_000
_S_STEPS_LARGE = 100
_MAXCOR = 30
_MAXCOR_LARGE = 10
# The plateau rule's tolerance is plateau_tol for an iteration as costly as one of the paper's
# problem (8100 triplets, 15x15 pixels, 9 RFs, 40 joint steps) and grows in proportion to the
# iteration's image work (triplets x pixels x RFs x steps) above it, up to this cap: a large
# problem's iteration costs that much more time for its gain (see plateau_tol).
_PLATEAU_REF_COST = 8100 * 225 * 9 * 40
_PLATEAU_TOL_MAX = 5e-3
# Alternating iterations before the joint ones after a random start (see alternating_start).
_ALTERNATING_START = 10
_VERSION = 1


def _content_ranks(images, chunk=8192):
    """Rank of each row of ``images`` in byte order; equal rows share a rank."""
    images = np.ascontiguousarray(images)
    rows = images.view(np.dtype((np.void, images.dtype.itemsize * images.shape[1]))).ravel()
    order = np.argsort(rows, kind='stable')
    new = np.ones(len(order), dtype=np.int64)
    for start in range(1, len(order), chunk):      # in chunks: no copy of all the images
        stop = min(start + chunk, len(order))
        new[start:stop] = rows[order[start:stop]] != rows[order[start - 1:stop - 1]]
    ranks = np.empty(len(order), dtype=np.int64)
    ranks[order] = np.cumsum(new)
    return ranks


def _canonical_order(I0, I1, actions):
    """Row order that sorts triplets by action, then by the content of I0, then of I1.

    Any permutation of the same triplets gets the same sorted data (identical triplets are
    interchangeable), so the fit that follows is the same to the last bit.
    """
    return np.lexsort((_content_ranks(I1), _content_ranks(I0), actions))


class SNet(PredictorMixin):
    """Sensorimotor Network: co-developed receptive fields, movement fields and predictors.

    Predicts the image after a move as ``i1' = S^T (sum_j M[q, j] P_j) S i0`` (paper eq. 2-3) and
    is fitted by minimising ``1/2 sum_n ||i1'_n - i1_n||^2`` over ``S, M, P >= 0``, the Frobenius
    norms of S and M held fixed with P compensating (``s_norm``, ``m_norm``). The default solver
    (``solver='fast'``) is not the paper's Algorithm 1 but one bound-constrained L-BFGS-B over S,
    M and P together per iteration; ``solver='plain'`` is Algorithm 1 (sequential projected
    gradient on P, M and S) and ``'alternating'`` its blocks solved further. An iteration of one
    solver is therefore not an iteration of another, nor of the paper's. See
    :mod:`snet_ros.core._solver` for the step rules and ``docs/DEVIATIONS.md`` for what differs
    from the paper.

    Stopping rule, with ``m_k`` the monitored RMSE after iteration ``k`` (validation RMSE when
    ``validation`` is given to ``fit``, else training) and ``b_k = min(m_1, ..., m_k)``: stop
    after iteration ``k`` when either

    - ``b_{k-w} - b_k <= t * b_k``, ``w = plateau_window`` (the plateau rule: the last ``w``
      iterations gained at most a relative ``t``; the alternating start's iterations are not
      counted in the window), with ``t = plateau_tol * max(1, c)``, at most 0.005 (or
      ``plateau_tol`` if that is larger), and ``c`` the iteration's cost relative to the
      paper's 15x15 problem, ``c = (n_triplets * Ns * n_sensors * s_steps) /
      (8100 * 225 * 9 * 40)`` (the image products' work per iteration), or
    - ``m`` has not come below ``r (1 - tol)`` for ``patience`` iterations in a row, ``r`` the
      last ``m`` that did (the patience rule, the only one before; ``plateau_tol=None`` gives it
      back alone, as the paper experiments use it).

    The tolerance scales with the iteration's cost because the time a gain costs does: at
    32x32 / 36 RFs / 16 MFs an iteration does ``c = 45`` times the paper problem's work, and
    the patience rule's fixed per-iteration ``tol`` kept such fits running for many costly
    iterations of a few hundredths of a percent each. At the paper's size and below, ``t`` is
    ``plateau_tol`` itself.

    Parameters
    ----------
    n_sensors : int, default=9
        Number of receptive fields ``ns`` (rows of ``S``).
    n_motors : int, default=9
        Number of movement fields ``nm`` (columns of ``M``).
    n_actions : int, optional
        Size ``Nm`` of the action space; ``max(actions) + 1`` if None.
    retina_shape : tuple of int, optional
        ``(height, width)`` of the retina, kept for drawing maps; square if None and ``Ns`` is a
        perfect square.
    max_iter : int, default=500
        Maximum number of outer iterations (one P, M and S block each).
    patience : int, default=10
        The patience rule (see above): stop once the monitored RMSE has not improved by a
        relative ``tol`` for this many iterations. The best iteration's parameters are kept.
    tol : float, default=1e-4
        Relative improvement that resets ``patience``.
    plateau_window : int, default=3
        Iterations over which the plateau rule measures the gain of the best monitored RMSE.
    plateau_tol : float or None, default=5e-5
        Relative gain over ``plateau_window`` iterations at or below which the plateau rule
        stops, for an iteration of the paper problem's cost (scaled with the cost above it, see
        above; the value used is ``plateau_tol_used_``); None turns the rule off (the patience
        rule alone). ``bench/bench_stopping.py`` compares the two rules on 15x15 ExpXY and
        ExpRZ and on 32x32 / 36 RFs / 16 MFs.
    p_steps, m_steps : int, default=30
        Accelerated projected gradient steps on the (convex, exactly conditioned) P and M blocks
        per iteration with ``solver='alternating'``; before the first iteration of any solver,
        ``4 * p_steps`` on P.
    s_steps : int, optional
        Per iteration: bound-constrained L-BFGS iterations on S, M and P jointly with
        ``solver='fast'`` (default 40, or 100 from 20 000 parameters up; between iterations S
        and M are renormalised and L-BFGS restarts, losing its curvature memory, so too few
        steps restart too often, while each restart costs scipy time in proportion to the
        parameters; from 20 000 parameters up the joint L-BFGS-B also keeps 10 curvature pairs
        instead of 30; ``bench/bench_solver.py`` and ``bench/bench_scaling.py --plateau``
        measure the choice), on S alone with ``'alternating'`` (default 10), and line-searched
        projected gradient steps on S with ``'plain'`` (always 1).
    s_norm, m_norm : float, optional
        Fixed Frobenius norms of S and M; ``sqrt(n_sensors)`` and ``sqrt(n_actions)`` if None, so
        that an average receptive field and an average action's activation have unit norm.
    init : {'correlation', 'partition', 'uniform'}, default='correlation'
        ``'partition'`` starts from a random partition of pixels among RFs and of actions among
        MFs, plus ``init_noise`` (the paper's random start, which the experiments use);
        ``'correlation'`` partitions the pixels by k-means on their correlation over the
        training images instead (neighbouring pixels co-vary; no layout is assumed), the MFs
        as ``'partition'``; ``'uniform'`` draws every entry at random. The correlation start
        skips the escape from the patch-mean solution that the random start pays for: a random
        field averages pixels from all over the image, so all codes start nearly equal, and
        that escape grows with the retina (``bench/bench_scaling.py --target 32|64`` measures
        it; ``bench/bench_init.py`` compares the two starts' end points from 7x7 to 15x15).
    init_noise : float, default=0.01
    solver : {'fast', 'alternating', 'plain'}, default='fast'
        ``'alternating'`` is Algorithm 1 block by block: P, then M, then S, each solved further
        per iteration (accelerated projected gradient with exact Lipschitz steps on P and M,
        L-BFGS-B on S). ``'fast'`` keeps Algorithm 1's projection and norm constraints but
        takes the three blocks together in one block-scaled L-BFGS-B per iteration, which
        follows the valleys that couple the blocks instead of zig-zagging across them, so it
        needs fewer image products to the same plateau (``bench/bench_solver.py``).
        ``'plain'`` is Algorithm 1 with one plain projected gradient step per block and
        iteration (the reference the benchmark compares against).
    alternating_start : int, optional
        With ``solver='fast'``, the first iterations run the alternating blocks: from the random
        start the joint steps can commit to a poor local minimum on structured scenes (vertical
        stripes, ExpXY), while the blocks let the fields form first. None (default): 10 after a
        random start (``'partition'``, ``'uniform'``), 0 after ``'correlation'``, whose fields
        have formed already, so that blocks there only delay the joint steps and can lose the
        start's structure (``bench/bench_init.py`` fits both starts with these defaults).
    warm_start : bool, default=False
        If True and the model is already fitted, ``fit`` starts from the current ``S_``, ``M_``
        and ``P_`` instead of a random start (scikit-learn's meaning); they must fit the data's
        pixel and action counts.
    random_state : None, int or numpy.random.Generator, default=0
    time_budget_s : float, optional
        Stop after this much wall time (the stopping is reported in ``stopped_``).

    Attributes
    ----------
    S_ : ndarray of shape (n_sensors, Ns)
        Receptive fields (rows), nonnegative.
    M_ : ndarray of shape (n_actions, n_motors)
        Movement fields (columns), nonnegative.
    P_ : ndarray of shape (n_motors, n_sensors, n_sensors)
        Canonical predictors; ``P_[j][r, t]`` maps input code ``t`` to output code ``r``.
    n_pixels_, n_actions_ : int
    n_iter_ : int
        Iterations run.
    best_iter_ : int
        Iteration whose parameters were kept.
    stopped_ : bool
        True if the stopping rule (or the time budget) ended the run, False if ``max_iter`` did.
    stop_reason_ : str
        ``'plateau'``, ``'patience'``, ``'time_budget'`` or ``'max_iter'``.
    plateau_tol_used_ : float or None
        The plateau rule's tolerance ``t`` for this fit (None with ``plateau_tol=None``).
    history_ : list of dict
        Per iteration: ``iter``, ``train_rmse``, ``val_rmse`` (with validation), ``time_s``.
    S_init_ : ndarray of shape (n_sensors, Ns)
        The receptive fields this fit started from (after the norm constraint; the warm start's
        ``S_`` with ``warm_start``). Not saved by :meth:`save`.
    M_init_ : ndarray of shape (n_actions, n_motors)
        The movement fields this fit started from, likewise.
    """

    def __init__(self, n_sensors: int = 9, n_motors: int = 9, *, n_actions: int | None = None,
                 retina_shape: tuple[int, int] | None = None, max_iter: int = 500,
                 patience: int = 10, tol: float = 1e-4, plateau_window: int = 3,
                 plateau_tol: float | None = 5e-5, p_steps: int = 30, m_steps: int = 30,
                 s_steps: int | None = None, s_norm: float | None = None,
                 m_norm: float | None = None, init: str = 'correlation',
                 init_noise: float = 0.01, solver: str = 'fast',
                 alternating_start: int | None = None, warm_start: bool = False,
                 random_state: int | np.random.Generator | None = 0,
                 time_budget_s: float | None = None) -> None:
        self.n_sensors = n_sensors
        self.n_motors = n_motors
        self.n_actions = n_actions
        self.retina_shape = retina_shape
        self.max_iter = max_iter
        self.patience = patience
        self.tol = tol
        self.plateau_window = plateau_window
        self.plateau_tol = plateau_tol
        self.p_steps = p_steps
        self.m_steps = m_steps
        self.s_steps = s_steps
        self.s_norm = s_norm
        self.m_norm = m_norm
        self.init = init
        self.init_noise = init_noise
        self.solver = solver
        self.alternating_start = alternating_start
        self.warm_start = warm_start
        self.random_state = random_state
        self.time_budget_s = time_budget_s

    # -- configuration ----------------------------------------------------------------------------

    _PARAM_NAMES = ('n_sensors', 'n_motors', 'n_actions', 'retina_shape', 'max_iter', 'patience',
                    'tol', 'plateau_window', 'plateau_tol', 'p_steps', 'm_steps', 's_steps',
                    's_norm', 'm_norm', 'init', 'init_noise', 'solver', 'alternating_start',
                    'warm_start', 'random_state', 'time_budget_s')

    def get_params(self) -> dict[str, Any]:
        """Return the constructor's keyword arguments as JSON (a Generator seed becomes None)."""
        return json_params(self, self._PARAM_NAMES)

    def _check_params(self, caller):
        for name in ('n_sensors', 'n_motors', 'max_iter', 'patience', 'plateau_window'):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                msg = f'{caller}: {name} must be a positive integer, got {value!r}'
                raise ValueError(msg)
        for name in ('p_steps', 'm_steps', 's_steps'):
            value = getattr(self, name)
            if name == 's_steps' and value is None:
                continue
            if not isinstance(value, (int, np.integer)) or value < 1:
                msg = f'{caller}: {name} must be a positive integer, got {value!r}'
                raise ValueError(msg)
        if self.solver not in _S_STEPS:
            msg = (f"{caller}: solver must be 'fast', 'alternating' or 'plain', "
                   f'got {self.solver!r}')
            raise ValueError(msg)
        if self.init not in ('partition', 'correlation', 'uniform'):
            msg = (f"{caller}: init must be 'partition', 'correlation' or 'uniform', "
                   f"got {self.init!r}")
            raise ValueError(msg)
        if self.alternating_start is not None and (
                not isinstance(self.alternating_start, (int, np.integer))
                or self.alternating_start < 0):
            msg = (f'{caller}: alternating_start must be a nonnegative integer, '
                   f'got {self.alternating_start!r}')
            raise ValueError(msg)
        if not self.tol >= 0:
            msg = f'{caller}: tol must be >= 0, got {self.tol!r}'
            raise ValueError(msg)
        if self.plateau_tol is not None and not (
                isinstance(self.plateau_tol, (int, float, np.floating)) and self.plateau_tol >= 0):
            msg = f'{caller}: plateau_tol must be None or a number >= 0, got {self.plateau_tol!r}'
            raise ValueError(msg)

    def _plateau_tol(self, n_samples, n_pixels, s_steps):
        """Return the plateau rule's tolerance ``t`` for this problem (see the class docstring)."""
        if self.plateau_tol is None:
            return None
        cost = n_samples * n_pixels * self.n_sensors * s_steps / _PLATEAU_REF_COST
        return min(float(self.plateau_tol) * max(1.0, cost), max(_PLATEAU_TOL_MAX,
                                                                  float(self.plateau_tol)))

    def _settings(self, n_actions, n_pixels, n_samples=8100):
        plain = self.solver == 'plain'
        default = _S_STEPS[self.solver]
        n_params = (self.n_sensors * n_pixels + n_actions * self.n_motors
                    + self.n_motors * self.n_sensors ** 2)
        large = n_params >= _LARGE_PROBLEM
        if self.solver == 'fast' and large:
            default = _S_STEPS_LARGE
        s_steps = 1 if plain else int(self.s_steps or default)
        return _solver.SolverSettings(
            max_iter=int(self.max_iter), patience=int(self.patience), tol=float(self.tol),
            plateau_window=0 if self.plateau_tol is None else int(self.plateau_window),
            plateau_tol=self._plateau_tol(n_samples, n_pixels, s_steps) or 0.0,
            p_steps=1 if plain else int(self.p_steps), m_steps=1 if plain else int(self.m_steps),
            s_steps=s_steps, s_norm=float(self.s_norm or math.sqrt(self.n_sensors)),
            m_norm=float(self.m_norm or math.sqrt(n_actions)), plain=plain,
            alternating=self.solver == 'alternating',
            alternating_start=self._alternating_start() if self.solver == 'fast' else 0,
            start_s_steps=_S_STEPS['alternating'], maxcor=_MAXCOR_LARGE if large else _MAXCOR)

    def _alternating_start(self):
        if self.alternating_start is not None:
            return int(self.alternating_start)
        return 0 if self.init == 'correlation' else _ALTERNATING_START

    # -- fitting ----------------------------------------------------------------------------------

    def fit(self, I0: ArrayLike, I1: ArrayLike, actions: ArrayLike,
            validation: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None,
            callback: Callable[[dict[str, Any]], object] | None = None) -> Self:
        """Fit S, M and P to the triplets ``(I0, I1, actions)``.

        Parameters
        ----------
        I0, I1 : array-like of shape (n_triplets, Ns)
            Images before and after the move.
        actions : array-like of int of shape (n_triplets,)
            Action ids in ``[0, n_actions)``.
        validation : tuple (I0_val, I1_val, actions_val), optional
            Triplets whose RMSE drives early stopping.
        callback : callable, optional
            Called with each iteration's history record (a dict).

        Returns
        -------
        self

        Notes
        -----
        The fit depends on the set of triplets, not on their order: they are sorted by action
        and content first (so are the validation triplets), and a shuffled copy of the data
        fits to the same model, bit for bit.
        """
        caller = 'SNet.fit'
        self._check_params(caller)
        I0, I1, actions = check_triplets(I0, I1, actions, caller, n_actions=self.n_actions)
        # The fit depends on the set of triplets, not on their order: the solver sums the
        # images in float32 in the order given and its L-BFGS-B steps amplify the rounding (a
        # bound met one step earlier), so a shuffled copy of the data would end elsewhere.
        order = _canonical_order(I0, I1, actions)
        I0, I1, actions = I0[order], I1[order], actions[order]
        n_actions = int(self.n_actions or actions.max() + 1)
        warm = self.warm_start and getattr(self, 'S_', None) is not None
        if self.init == 'correlation' and self.n_sensors > I0.shape[1] and not warm:
            msg = (f"{caller}: init='correlation' gives each of the n_sensors={self.n_sensors} "
                   f"fields its own pixels, but the images have {I0.shape[1]}; use "
                   "init='partition'")
            raise ValueError(msg)
        val_data = None
        if validation is not None:
            if len(validation) != 3:
                msg = f'{caller} (validation): expected (I0_val, I1_val, actions_val)'
                raise ValueError(msg)
            V0, V1, va = check_triplets(*validation, caller, n_pixels=I0.shape[1],
                                        n_actions=n_actions, suffix='_val')
            order = _canonical_order(V0, V1, va)
            V0, V1, va = V0[order], V1[order], va[order]
            val_data = _solver.prepare_data(V0, V1, va, n_actions)
        rng = check_random_state(self.random_state)
        settings = self._settings(n_actions, I0.shape[1], I0.shape[0])
        # float32 training images: half the memory and bandwidth of the products (see _solver)
        data = _solver.prepare_data(I0, I1, actions, n_actions, dtype=np.float32)
        if warm:
            expected = {'S_': (self.n_sensors, I0.shape[1]), 'M_': (n_actions, self.n_motors),
                        'P_': (self.n_motors, self.n_sensors, self.n_sensors)}
            for name, shape in expected.items():
                if getattr(self, name).shape != shape:
                    msg = (f'{caller} (warm_start): {name} has shape {getattr(self, name).shape}, '
                           f'expected {shape} for these triplets and parameters')
                    raise ValueError(msg)
            state = _solver.SolverState(self.S_.copy(), self.M_.copy(), self.P_.copy())
        else:
            state = _solver.init_state(I0.shape[1], n_actions, self.n_sensors, self.n_motors,
                                       rng, noise=self.init_noise, init=self.init,
                                       s_norm=settings.s_norm, m_norm=settings.m_norm,
                                       images=I0)
        # The start, kept for the paper's "initialisation" panels (Figs. 6 and 7).
        self.S_init_, self.M_init_ = state.S.copy(), state.M.copy()
        (S, M, P, best_iter), n_iter, stopped = _solver.run(
            state, data, settings, val_data, callback=callback, time_budget_s=self.time_budget_s)
        self.S_, self.M_, self.P_ = S, M, P
        self.n_pixels_, self.n_actions_ = I0.shape[1], n_actions
        self.n_iter_, self.best_iter_, self.stopped_ = n_iter, best_iter, stopped
        self.stop_reason_ = state.stop_reason
        self.plateau_tol_used_ = settings.plateau_tol if settings.plateau_window else None
        self.history_ = state.history
        if not stopped:
            msg = (f'SNet.fit: stopped at max_iter={self.max_iter} before the validation RMSE '
                   'levelled off; raise max_iter or patience')
            warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        _LOG.debug('SNet.fit: %d iterations, best %d', n_iter, best_iter)
        return self

    # -- prediction -------------------------------------------------------------------------------

    def _check_predict_input(self, I0, actions, caller):
        check_is_fitted(self, 'S_', caller)
        I0 = check_images(I0, 'I0', caller, self.n_pixels_)
        from .validation import check_actions
        actions = check_actions(actions, 'actions', caller, I0.shape[0], self.n_actions_)
        return I0, actions

    def predictors(self, actions: ArrayLike | None = None) -> np.ndarray:
        """``P^q = sum_j M[q, j] P_j`` for the given action ids (all if None), (n, ns, ns)."""
        check_is_fitted(self, 'S_', 'SNet.predictors')
        M = self.M_ if actions is None else self.M_[np.asarray(actions, dtype=np.int64)]
        return _solver.action_predictors(M, self.P_)

    def predict(self, I0: ArrayLike, actions: ArrayLike) -> np.ndarray:
        """Predicted images after the moves.

        Parameters
        ----------
        I0 : array-like of shape (n, Ns)
        actions : array-like of int of shape (n,)

        Returns
        -------
        ndarray of shape (n, Ns)
        """
        I0, actions = self._check_predict_input(I0, actions, 'SNet.predict')
        order = np.argsort(actions, kind='stable')
        bounds = np.concatenate([[0], np.cumsum(np.bincount(actions,
                                                            minlength=self.n_actions_))])
        pred_sorted = _solver.predict_images(self.S_, self.predictors(), I0[order], bounds)
        pred = np.empty_like(pred_sorted)
        pred[order] = pred_sorted
        return pred

    def encode(self, I0: ArrayLike) -> np.ndarray:
        """Sensor codes ``o = S i``, shape (n, n_sensors)."""
        check_is_fitted(self, 'S_', 'SNet.encode')
        return check_images(I0, 'I0', 'SNet.encode', self.n_pixels_) @ self.S_.T

    # -- inspection -------------------------------------------------------------------------------

    def parameter_counts(self, threshold: float = 1e-3) -> dict[str, int]:
        """Parameter counts of Tables I/II: ``{'all', 'nonzero', 'ge_1e-3'}``.

        ``ge_1e-3`` counts entries with ``abs(value) >= threshold``. Note that S, M and P are
        only defined up to the gauge fixed by ``s_norm`` and ``m_norm``, so that count depends
        on those norms.
        """
        check_is_fitted(self, 'S_', 'SNet.parameter_counts')
        values = np.concatenate([self.S_.ravel(), self.M_.ravel(), self.P_.ravel()])
        return {'all': int(values.size), 'nonzero': int(np.count_nonzero(values)),
                'ge_1e-3': int(np.count_nonzero(np.abs(values) >= threshold))}

    @property
    def retina_shape_(self) -> tuple[int, int]:
        """``(height, width)`` of the retina."""
        check_is_fitted(self, 'S_', 'SNet.retina_shape_')
        return retina_shape_of(self.retina_shape, self.n_pixels_, 'SNet')

    # -- persistence ------------------------------------------------------------------------------

    def save(self, path: str | os.PathLike, extra_arrays: dict[str, np.ndarray] | None = None,
             extra: dict[str, Any] | None = None) -> None:
        """Write the fitted model to ``path`` (npz, atomic, no pickle).

        ``extra_arrays`` (dict of ndarray, stored under ``extra/<name>``) and ``extra`` (JSON
        metadata) let a caller keep what belongs with the model, such as a fitted quantiser.
        """
        check_is_fitted(self, 'S_', 'SNet.save')
        arrays = {'S': self.S_, 'M': self.M_, 'P': self.P_}
        for name, value in (extra_arrays or {}).items():
            arrays['extra/' + name] = value
        meta = {'n_pixels': self.n_pixels_, 'n_actions': self.n_actions_,
                'n_iter': self.n_iter_, 'best_iter': self.best_iter_,
                'stopped': bool(self.stopped_),
                'stop_reason': getattr(self, 'stop_reason_', ''), 'history': self.history_,
                'user': extra or {}}
        save_npz_atomic(path, arrays, kind=_KIND, version=_VERSION, config=self.get_params(),
                        extra=meta)

    @classmethod
    def load(cls, path: str | os.PathLike, with_extras: bool = False
             ) -> Self | tuple[Self, dict[str, np.ndarray], dict[str, Any]]:
        """Read a model written by :meth:`save`.

        Returns the model, or ``(model, extra_arrays, extra)`` if ``with_extras``.

        Raises
        ------
        ModelFileError
            If the file is missing, corrupt, of another kind or version, or its arrays do not
            have the shapes its config implies.
        """
        arrays, meta = load_npz(path, kind=_KIND, version=_VERSION)
        with model_file_errors(path, 'SNet'):
            return cls._from_arrays(path, arrays, meta['config'], meta['extra'], with_extras)

    @classmethod
    def _from_arrays(cls, path, arrays, config, info, with_extras):
        try:
            model = cls(**config)
            model._check_params('SNet.load')
            n_pixels, n_actions = int(info['n_pixels']), int(info['n_actions'])
            S, M, P = arrays['S'], arrays['M'], arrays['P']
        except (KeyError, TypeError, ValueError) as err:
            msg = f'{path}: incomplete SNet file ({err})'
            raise ModelFileError(msg) from err
        ns, nm = model.n_sensors, model.n_motors
        expected = {'S': (ns, n_pixels), 'M': (n_actions, nm), 'P': (nm, ns, ns)}
        for name, arr in (('S', S), ('M', M), ('P', P)):
            if arr.shape != expected[name]:
                msg = (f'{path}: array {name} has shape {arr.shape}, expected '
                       f'{expected[name]} for its config')
                raise ModelFileError(msg)
            if not np.all(np.isfinite(arr)) or np.any(arr < 0):
                msg = f'{path}: array {name} has negative, NaN or infinite entries'
                raise ModelFileError(msg)
        model.S_, model.M_, model.P_ = (np.asarray(a, dtype=np.float64) for a in (S, M, P))
        model.n_pixels_, model.n_actions_ = n_pixels, n_actions
        model.n_iter_ = int(info.get('n_iter', 0))
        model.best_iter_ = int(info.get('best_iter', 0))
        model.stopped_ = bool(info.get('stopped', True))
        model.stop_reason_ = str(info.get('stop_reason', ''))
        model.history_ = check_history(path, info.get('history', []))
        user = info.get('user', {})
        if not isinstance(user, dict):
            msg = f'{path}: user metadata is a {type(user).__name__}, expected an object'
            raise ModelFileError(msg)
        if not with_extras:
            return model
        extras = {key[len('extra/'):]: value for key, value in arrays.items()
                  if key.startswith('extra/')}
        return model, extras, user
