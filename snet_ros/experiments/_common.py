# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""What the experiments share: settings, fitting with timings, progress, JSON-friendly arrays."""

import functools
import logging
import math
import time
import warnings

import numpy as np

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.sim import ENVIRONMENT_NAMES, get_environment

__all__ = ['QUICK', 'FULL', 'Progress', 'fit_snet', 'fit_timed', 'trivial_rmse', 'rmse_summary',
           'to_list',
           'mean_sd', 'package_version', 'environment_label', 'load_environment',
           'task_environment']

_LOG = logging.getLogger(__name__)

#: Defaults of the paper (IV-A): 100 triplets per action for training and test, 50 for
#: validation; ten runs.
FULL = {'n_per_action': 100, 'runs': 10, 'max_iter': 500}
#: ``--quick``: small sets, few runs and a cap on SNet iterations, for tests and smoke runs.
QUICK = {'n_per_action': 30, 'runs': 2, 'max_iter': 60, 'tanh_max_iter': 200}


class Progress:
    """Progress messages with elapsed time, sent to ``sink`` (a callable) or the log.

    Library code never prints; the CLI passes ``sink=print_to_stderr``.
    """

    def __init__(self, sink=None, prefix=''):
        self.sink = sink
        self.prefix = prefix
        self.t0 = time.perf_counter()

    def __call__(self, msg):
        text = f'[{time.perf_counter() - self.t0:7.1f} s] {self.prefix}{msg}'
        if self.sink is None:
            _LOG.info('%s', text)
        else:
            self.sink(text)

    def child(self, prefix):
        """Return a Progress with the same clock and sink and a longer prefix."""
        out = Progress(self.sink, self.prefix + prefix)
        out.t0 = self.t0
        return out


def fit_timed(model, train, val=None):
    """Fit ``model`` on Triplets ``train`` (``val`` for early stopping); return seconds taken.

    Convergence warnings are caught (they are recorded by the caller from ``stopped_``).
    """
    validation = None if val is None else (val.I0, val.I1, val.actions)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        model.fit(train.I0, train.I1, train.actions, validation=validation)
    return time.perf_counter() - t0


def fit_snet(train, val, n_sensors=9, n_motors=9, seed=0, max_iter=500):
    """Fit an SNet as in the paper's experiments; return ``(model, seconds)``.

    The fields start from the paper's random partition (``init='partition'``), not SNet's
    default correlation start: the experiments reproduce the paper, and their emergent-field
    findings (contiguous RFs) must not be seeded by the start.

    The stopping rule is pinned to the patience rule alone (``tol=1e-4``, ``patience=10``,
    ``plateau_tol=None``), not SNet's default, which adds the plateau rule: the paper stops
    "when the training error becomes almost constant and the validation error starts to grow",
    which a run of iterations without a validation gain reads most closely, every experiment
    number in the README was measured with it, and the environment experiment reports its
    iteration counts (Fig. 12).
    """
    model = SNet(n_sensors, n_motors, n_actions=int(train.n_actions),
                 retina_shape=tuple(int(v) for v in train.retina_shape), max_iter=int(max_iter),
                 tol=1e-4, patience=10, plateau_tol=None, init='partition',
                 random_state=int(seed))
    return model, fit_timed(model, train, val)


def trivial_rmse(train, test):
    """Test RMSE of the two predictors every learned model is reported beside.

    ``identity`` predicts that nothing moves (``i1' = i0``); ``patch mean`` a flat image at
    ``i0``'s mean intensity. Neither learns anything, so they cost nothing to compute on every
    experiment's own test sets.

    Returns
    -------
    dict
        ``{'identity': float, 'patch mean': float}``
    """
    from snet_ros.core.baselines import IdentityPredictor, PatchMeanPredictor

    n_actions = int(train.n_actions)
    out = {}
    for name, est in (('identity', IdentityPredictor(n_actions=n_actions)),
                      ('patch mean', PatchMeanPredictor(n_actions=n_actions))):
        est.fit(train.I0, train.I1, train.actions)
        out[name] = float(est.rmse(test.I0, test.I1, test.actions))
    return out


def rmse_summary(runs_by_name):
    """``{name: {'rmse_runs', 'rmse_mean', 'rmse_std'}}`` from ``{name: list of RMSEs}``."""
    out = {}
    for name, runs in runs_by_name.items():
        mean, sd = mean_sd(runs)
        out[name] = {'rmse_runs': list(runs), 'rmse_mean': mean, 'rmse_std': sd}
    return out


def to_list(arr, digits=6):
    """Return an array as nested lists of floats rounded to ``digits`` significant places."""
    arr = np.asarray(arr, dtype=np.float64)
    return np.vectorize(lambda v: float(f'{v:.{digits}g}'), otypes=[float])(arr).tolist() \
        if arr.size else arr.tolist()


def mean_sd(values):
    """``(mean, sd)`` of a list; sd is the sample standard deviation (ddof=1), 0 for one value."""
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return math.nan, math.nan
    sd = float(v.std(ddof=1)) if v.size > 1 else 0.0
    return float(v.mean()), sd


def package_version():
    """Return the installed snet_ros version, or the one in setup.py for a source checkout."""
    try:
        from importlib.metadata import PackageNotFoundError, version
        try:
            return version('snet_ros')
        except PackageNotFoundError:
            pass
    except ImportError:  # pragma: no cover
        pass
    from pathlib import Path
    import re
    setup = Path(__file__).resolve().parents[2] / 'setup.py'
    if setup.is_file():
        m = re.search(r"version='([^']+)'", setup.read_text())
        if m:
            return m.group(1)
    return 'unknown'


@functools.lru_cache(maxsize=8)
def _builtin_environment(name, size, seed):
    env = get_environment(name, size=size, random_state=seed)
    env.setflags(write=False)
    return env


def load_environment(spec, size=1024, seed=0):
    """:func:`snet_ros.sim.get_environment`, cached for built-in names (read-only array)."""
    if isinstance(spec, str) and spec in ENVIRONMENT_NAMES:
        return _builtin_environment(spec, int(size), int(seed))
    return get_environment(spec, size=size, random_state=seed)


def task_environment(spec, env):
    """Return what a worker task gets for the environment ``spec`` already loaded as ``env``.

    A built-in name (each worker makes or reads it once and caches it); otherwise the image
    itself, so that a Dask worker on another machine needs no copy of the user's file.
    """
    if isinstance(spec, str) and spec in ENVIRONMENT_NAMES:
        return spec
    return np.asarray(env)


def environment_label(spec):
    """Return a short, JSON-friendly name for an environment spec (name or path)."""
    if isinstance(spec, np.ndarray):
        return f'array {spec.shape[0]}x{spec.shape[1]}'
    return str(spec)
