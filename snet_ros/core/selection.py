# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Which forward model to keep: SNet-family candidates, chosen by validation RMSE.

Replay (``snet_ros.tools.replay``) and the learner's batch fit (``snet_ros.nodes._fit_worker``)
both fit the same candidates and keep the one with the lowest validation RMSE, through
:func:`fit_and_select`:

- ``snet_<k>``: the paper's SNet (``i1' = S^T P^a S i0``, :class:`~snet_ros.core.model.SNet`
  at its defaults) with ``k`` receptive fields;
- ``residual_<k>``: :class:`~snet_ros.core.residual.ResidualSNet`, the same fields learning the
  change, ``i1' = i0 + S^T (P^a - Q) S i0``, with movement fields built from the continuous
  move behind each id when it is known (``movement='motion'``), else one per id;
- ``local``: :class:`~snet_ros.core.local.LocalResidual`, the change at each pixel as
  move-weighted local filters of ``i0`` (it uses the retina layout, which SNet does not).

No form wins everywhere: on the paper's synthetic protocols every move changes the whole
image and the paper's form is the one to keep; on a slow flight most of the image stays, and
the residual form starts from (and can fall back to) "nothing moves".
"""

import time
import warnings

import numpy as np

from .errors import ModelFileError

__all__ = ['FORMS', 'make_candidates', 'fit_candidates', 'select_best', 'fit_and_select',
           'load_model']

FORMS = ('paper', 'residual', 'local')


def make_candidates(sensors=(9, 16), n_motors=9, *, n_actions=None, retina_shape=None,
                    random_state=0, max_iter=None, forms=FORMS, motion=True, **common):
    """Build the candidate estimators, ``{name: unfitted estimator}``, in a fixed order.

    Parameters
    ----------
    sensors : sequence of int, default=(9, 16)
        Receptive field counts; one candidate per count and form.
    n_motors : int, default=9
    n_actions, retina_shape, random_state
        Passed to every candidate.
    max_iter : int, optional
        Iteration cap of every candidate (their own default if None).
    forms : sequence of {'paper', 'residual', 'local'}, default=FORMS
        ``'local'`` adds one :class:`~snet_ros.core.local.LocalResidual` (it has no
        receptive-field count).
    motion : bool, default=True
        Residual candidates build their movement fields from the moves (``action_motion``
        must then be given to :func:`fit_candidates`); False: one free row per id.
    **common
        Further keyword arguments both estimators take (e.g. ``time_budget_s``).
    """
    from .local import LocalResidual
    from .model import SNet
    from .residual import ResidualSNet
    bad = [f for f in forms if f not in FORMS]
    if bad:
        msg = f'make_candidates (forms): unknown {bad}; expected a subset of {FORMS}'
        raise ValueError(msg)
    cap = {} if max_iter is None else {'max_iter': int(max_iter)}
    kw = dict(n_actions=n_actions, retina_shape=retina_shape, random_state=random_state,
              **cap, **common)
    out = {}
    for form in forms:
        if form == 'local':
            out['local'] = LocalResidual(retina_shape=retina_shape, n_actions=n_actions)
            continue
        for k in dict.fromkeys(int(v) for v in sensors):
            if form == 'paper':
                out[f'snet_{k}'] = SNet(n_sensors=k, n_motors=n_motors, **kw)
            else:
                out[f'residual_{k}'] = ResidualSNet(
                    n_sensors=k, n_motors=n_motors, movement='motion' if motion else 'free',
                    **kw)
    return out


def fit_candidates(candidates, train, validation=None, action_motion=None, callback=None,
                   progress=None, evaluate=None):
    """Fit every candidate on ``train``, stopping early on ``validation``.

    Parameters
    ----------
    candidates : dict of str to estimator
    train : tuple (I0, I1, actions)
    validation : tuple (I0, I1, actions), optional
    action_motion : ndarray of shape (n_actions, k), optional
        Passed to the estimators that take it (:class:`ResidualSNet`).
    callback : callable, optional
        Passed to every ``fit`` (called with each iteration's record).
    progress : callable, optional
        Called with one line of text per fitted candidate.
    evaluate : dict of str to tuple (I0, I1, actions), optional
        Further sets to score (e.g. ``{'test': ...}``), as ``<name>_rmse``.

    Returns
    -------
    fitted : dict of str to estimator
        The candidates whose fit succeeded.
    results : dict of str to dict
        ``train_rmse``, ``val_rmse`` (None without validation), ``fit_time_s``, ``n_iter``,
        ``best_iter``, ``form``, ``warnings``; or ``error`` for a failed fit.
    """
    from .local import LocalResidual
    from .residual import ResidualSNet
    progress = progress or (lambda text: None)
    fitted, results = {}, {}
    for name, model in candidates.items():
        kwargs = {'validation': validation}
        if callback is not None:
            kwargs['callback'] = callback
        if isinstance(model, (ResidualSNet, LocalResidual)):
            kwargs['action_motion'] = action_motion
        tic = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always')
            try:
                model.fit(*train, **kwargs)
            except (ValueError, np.linalg.LinAlgError, FloatingPointError) as err:
                results[name] = {'error': ' '.join(str(err).split())}
                progress(f'{name}: fit failed: {results[name]["error"]}')
                continue
        res = {'form': _form(model),
               'fit_time_s': round(time.perf_counter() - tic, 3),
               'n_iter': int(getattr(model, 'n_iter_', 0)),
               'best_iter': int(getattr(model, 'best_iter_', 0)),
               'train_rmse': model.rmse(*train),
               'val_rmse': None if validation is None else model.rmse(*validation)}
        for set_name, data in (evaluate or {}).items():
            res[f'{set_name}_rmse'] = None if data is None else model.rmse(*data)
        res['warnings'] = sorted({' '.join(str(w.message).split()) for w in caught})
        fitted[name], results[name] = model, res
    return fitted, results


def _form(model):
    from .local import LocalResidual
    from .residual import ResidualSNet
    if isinstance(model, ResidualSNet):
        return 'residual'
    return 'local' if isinstance(model, LocalResidual) else 'paper'


def select_best(results, names=None):
    """Pick the name with the lowest validation RMSE (training RMSE if none has one).

    Parameters
    ----------
    results : dict of str to dict
        Per candidate, ``val_rmse`` and ``train_rmse`` (None or missing when not measured);
        entries with ``error`` are skipped.
    names : iterable of str, optional
        Only these are eligible (all if None).

    Returns
    -------
    name : str or None
        None if no eligible candidate has a finite RMSE. Ties go to the earlier name.
    key : str
        ``'val_rmse'`` or ``'train_rmse'``: what the choice was made on.
    """
    eligible = [n for n in (results if names is None else names)
                if n in results and 'error' not in results[n]]

    def finite(name, key):
        value = results[name].get(key)
        return value is not None and np.isfinite(value)
    for key in ('val_rmse', 'train_rmse'):
        scored = [n for n in eligible if finite(n, key)]
        if scored:
            return min(scored, key=lambda n: results[n][key]), key
    return None, None


def fit_and_select(candidates, train, validation=None, action_motion=None, callback=None,
                   progress=None, evaluate=None):
    """:func:`fit_candidates`, then :func:`select_best`; returns ``(name, fitted, results)``."""
    fitted, results = fit_candidates(candidates, train, validation, action_motion, callback,
                                     progress, evaluate)
    name, _ = select_best(results)
    return name, fitted, results


def load_model(path, with_extras=False):
    """Read an SNet, ResidualSNet or LocalResidual file, whichever ``path`` holds.

    Returns the model, or ``(model, extra_arrays, extra)`` if ``with_extras``.

    Raises
    ------
    ModelFileError
        If the file is neither (the message names the file and what it holds).
    """
    from .local import LocalResidual
    from .model import SNet
    from .persistence import read_kind
    from .residual import ResidualSNet
    kind = read_kind(path)
    for cls in (SNet, ResidualSNet, LocalResidual):
        if kind == f'snet_ros.{cls.__name__}':
            return cls.load(path, with_extras=with_extras)
    msg = (f"{path}: holds a {kind!r}, expected a 'snet_ros.SNet', "
           "'snet_ros.ResidualSNet' or 'snet_ros.LocalResidual' model")
    raise ModelFileError(msg)
