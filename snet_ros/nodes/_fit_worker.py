# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner's model worker: SNet fits and OnlineSNet updates in a separate process.

The learner node hands every heavy computation to one child process, so its executor thread
only decodes, predicts and publishes, and a retrain cannot delay a prediction (the GIL is not
shared). This module has both sides and imports no ROS:

- :class:`WorkerClient` (in the node): starts ``python -m snet_ros.nodes._fit_worker`` with
  :class:`subprocess.Popen` (fork + exec: the node's rclpy / DDS threads are never forked), talks
  to it over two pipes with :class:`multiprocessing.connection.Connection` framing (pickled
  dicts of numpy arrays), and dispatches the replies from a reader thread.
- :func:`main` (in the child): a request loop. It does not use the ``multiprocessing`` 'spawn'
  context on purpose: that context re-imports the parent's ``__main__`` (the learner node module,
  hence rclpy) in the child; a plain ``python -m`` child imports only ``snet_ros.core``.

The child dies with its parent: ``PR_SET_PDEATHSIG`` (SIGKILL, Linux), a parent-pid check at
every fit iteration and between requests, and end-of-file on its request pipe. It ignores SIGINT
(a Ctrl-C in a terminal reaches the whole process group; the node decides when it stops).

Requests (``{'op': ..., 'id': int, ...}``) and replies (``{'op': ..., 'id': int, 'ok': bool,
...}``, ``'error'`` when not ok):

``fit``
    ``I0, I1`` (n, Ns) float32, ``actions`` (n,), ``val`` index array or None, ``params``
    (SNet keyword arguments), optionally ``motion`` (n, k), the move of every triplet, and
    ``forms``. The paper's SNet of ``params`` and a
    :class:`~snet_ros.core.residual.ResidualSNet` of the same size and a
    :class:`~snet_ros.core.local.LocalResidual` are fitted and the one with the lowest
    validation RMSE kept (:func:`snet_ros.core.selection.fit_and_select`). Reply: ``form``,
    ``n_iter, best_iter, stopped, history``; ``S, M, P`` (paper and residual forms), for the
    residual form also ``W, F, Q``, for the local one ``kernels, F, alpha``, and for both
    ``model_params, action_motion, motion_scale``; ``summary`` (RMSEs against identity and
    patch mean, duration, every candidate's validation RMSE).
``online_start``
    ``params`` (OnlineSNet keyword arguments), optionally ``path`` (resume from an OnlineSNet or
    SNet checkpoint) or ``snet`` (``S, M, P`` and its params) with ``I0, I1, actions`` to preload.
    Reply: ``state`` (see below) or ``model=None`` when it starts from scratch.
``partial_fit``
    ``i0, i1`` (n, Ns), ``action`` (n,), ``motion`` (n, 4): one triplet or a mini-batch;
    ``n_actions``, the action count announced so far (sizes a model made from scratch);
    ``refine_every``: once that many triplets have been learnt since the last refine round
    (0: never), one :meth:`OnlineSNet.refine` round follows the update, in time the worker
    would otherwise spend idle. Reply: ``state``, ``update_ms`` (wall time of the
    ``partial_fit`` call), ``refine_ms`` (of the round, or None) and ``n``.
``save``
    ``path``: :meth:`OnlineSNet.save` (atomic). Reply: ``message``.
``reset``
    Forget the online model.
``stop``
    Exit.

``state`` is ``{'S', 'M', 'P', 'n_actions', 'n_seen', 'ready', 'grown_actions',
'prequential_rmse', 'n_s_steps'}``; ``ready`` once the buffer holds ``warmup`` triplets.
"""

import ctypes
import itertools
import logging
import math
from multiprocessing.connection import Connection
import os
import signal
import subprocess
import sys
import threading
import time
import warnings

import numpy as np

__all__ = ['WorkerClient', 'WorkerError', 'snet_from_reply', 'main']

_LOG = logging.getLogger(__name__)


class WorkerError(RuntimeError):
    """The worker process is gone or did not answer."""


def _rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def snet_from_reply(params, reply, n_pixels, n_actions):
    """Rebuild the fitted model of a worker reply: an SNet, or the form validation chose.

    A ``fit`` reply with ``form='residual'`` or ``'local'`` carries that model's own
    ``model_params`` and arrays; every other reply is an :class:`~snet_ros.core.model.SNet`
    of ``params``.
    """
    from ..core.local import LocalResidual
    from ..core.model import SNet
    from ..core.residual import ResidualSNet

    if reply.get('form') == 'local':
        model = LocalResidual(**reply['model_params'])
        model.kernels_ = np.asarray(reply['kernels'], dtype=np.float64)
        model.F_ = np.asarray(reply['F'], dtype=np.float64)
        model.alpha_ = float(reply['alpha'])
        model.action_motion_ = reply.get('action_motion')
        model.motion_scale_ = reply.get('motion_scale')
        model.retina_shape_ = model._shape(int(n_pixels), 'snet_from_reply')
    elif reply.get('form') == 'residual':
        model = ResidualSNet(**reply['model_params'])
        model.S_, model.W_, model.F_, model.P_, model.Q_ = (
            np.asarray(reply[k], dtype=np.float64) for k in 'SWFPQ')
        model.action_motion_ = reply.get('action_motion')
        model.motion_scale_ = reply.get('motion_scale')
    else:
        model = SNet(**params)
        model.S_, model.M_, model.P_ = (np.asarray(reply[k], dtype=np.float64) for k in 'SMP')
    model.n_pixels_, model.n_actions_ = int(n_pixels), int(n_actions)
    model.n_iter_ = int(reply.get('n_iter', 0))
    model.best_iter_ = int(reply.get('best_iter', model.n_iter_))
    model.stopped_ = bool(reply.get('stopped', True))
    model.history_ = list(reply.get('history', []))
    return model


# -- the node's side ------------------------------------------------------------------------------

class WorkerClient:
    """Runs the worker process and exchanges requests and replies with it.

    Parameters
    ----------
    on_reply : callable
        Called from the reader thread with each reply that has no waiting :meth:`call`.
    env : dict, optional
        Environment of the child (default: this process's, single-threaded BLAS).
    """

    def __init__(self, on_reply, env=None):
        self.on_reply = on_reply
        self._ids = itertools.count(1)
        self._send_lock = threading.Lock()
        self._waiting = {}
        self._closing = False
        child_env = dict(os.environ if env is None else env)
        for name in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
            child_env.setdefault(name, '1')
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        child_env['PYTHONPATH'] = os.pathsep.join(
            [root] + [p for p in child_env.get('PYTHONPATH', '').split(os.pathsep) if p])
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'snet_ros.nodes._fit_worker', str(os.getpid())],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=child_env, close_fds=True)
        self._tx = Connection(os.dup(self.proc.stdin.fileno()), readable=False)
        self._rx = Connection(os.dup(self.proc.stdout.fileno()), writable=False)
        self.proc.stdin.close()
        self.proc.stdout.close()
        self.pid = self.proc.pid
        self._reader = threading.Thread(target=self._read, name='snet-worker-reader',
                                        daemon=True)
        self._reader.start()

    def alive(self):
        """Return True while the worker process runs."""
        return self.proc.poll() is None

    def send(self, op, **payload):
        """Send a request; its reply goes to ``on_reply``. Return the request id."""
        rid = next(self._ids)
        self._send({'op': op, 'id': rid, **payload})
        return rid

    def call(self, op, timeout=30.0, **payload):
        """Send a request and wait for its reply (raises :class:`WorkerError` on timeout)."""
        rid = next(self._ids)
        event = threading.Event()
        self._waiting[rid] = [event, None]
        try:
            self._send({'op': op, 'id': rid, **payload})
            if not event.wait(timeout):
                msg = f'fit worker: no reply to {op!r} within {timeout} s'
                raise WorkerError(msg)
            return self._waiting[rid][1]
        finally:
            self._waiting.pop(rid, None)

    def _send(self, request):
        if not self.alive():
            msg = f'fit worker (pid {self.pid}) exited with code {self.proc.returncode}'
            raise WorkerError(msg)
        try:
            with self._send_lock:
                self._tx.send(request)
        except (OSError, ValueError) as err:
            msg = f'fit worker: cannot send {request["op"]!r}: {err}'
            raise WorkerError(msg) from err

    def _read(self):
        while True:
            try:
                reply = self._rx.recv()
            except (EOFError, OSError):
                break
            waiting = self._waiting.get(reply.get('id'))
            if waiting is not None:
                waiting[1] = reply
                waiting[0].set()
                continue
            try:
                self.on_reply(reply)
            except Exception:  # noqa: BLE001 -- a bad reply must not stop the reader
                _LOG.exception('fit worker: handling a %r reply failed', reply.get('op'))
        if not self._closing:
            self.on_reply({'op': 'exited', 'id': 0, 'ok': False,
                           'error': f'the fit worker (pid {self.pid}) exited'})

    def stop(self, timeout=3.0):
        """Ask the worker to exit; terminate it (then kill it) if it does not."""
        self._closing = True
        if self.alive():
            try:
                with self._send_lock:
                    self._tx.send({'op': 'stop', 'id': 0})
            except (OSError, ValueError):
                pass
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.terminate()
                try:
                    self.proc.wait(timeout)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait()
        for conn in (self._tx, self._rx):
            try:
                conn.close()
            except OSError:
                pass


# -- the worker's side ----------------------------------------------------------------------------

def _die_with_parent(parent_pid):
    """SIGKILL this process when the parent dies (Linux), and exit if it is already gone."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)   # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent_pid:
        os._exit(0)


class _Worker:
    def __init__(self, parent_pid):
        self.parent_pid = parent_pid
        self.online = None
        self.online_params = None
        self.since_refine = 0       # triplets learnt since the last refine round

    def check_parent(self, *_):
        if os.getppid() != self.parent_pid:
            os._exit(0)

    # -- batch ------------------------------------------------------------------------------------

    def fit(self, req):
        from ..core.errors import ConvergenceWarning
        from ..core.local import LocalResidual
        from ..core.model import SNet
        from ..core.residual import ResidualSNet, action_motion_from
        from ..core.selection import fit_and_select

        I0 = np.asarray(req['I0'], dtype=np.float64)
        I1 = np.asarray(req['I1'], dtype=np.float64)
        actions = np.asarray(req['actions'], dtype=np.int64)
        val = req.get('val')
        train = np.setdiff1d(np.arange(len(actions)), val) if val is not None else \
            np.arange(len(actions))
        validation = (I0[val], I1[val], actions[val]) if val is not None else None
        params = dict(req['params'])
        motion = req.get('motion')
        action_motion = None
        if motion is not None:     # the moves are inputs, not targets: all triplets may say
            action_motion = action_motion_from(motion, actions, params['n_actions'])
        res_params = {key: params[key] for key in ('n_sensors', 'n_motors', 'n_actions',
                                                   'retina_shape', 'random_state',
                                                   'time_budget_s') if key in params}
        res_params['movement'] = 'motion' if motion is not None else 'free'
        forms = req.get('forms', ('paper', 'residual', 'local'))
        candidates = {'snet': SNet(**params)}
        if 'residual' in forms:
            candidates['residual'] = ResidualSNet(**res_params)
        if 'local' in forms and params.get('retina_shape') is not None:
            candidates['local'] = LocalResidual(retina_shape=params['retina_shape'],
                                                n_actions=params['n_actions'])
        tic = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            name, fitted, results = fit_and_select(
                candidates, (I0[train], I1[train], actions[train]), validation,
                action_motion=action_motion, callback=self.check_parent)
        if name is None:
            errors = '; '.join(f'{k}: {v.get("error")}' for k, v in results.items())
            raise ValueError(f'no candidate could be fitted ({errors})')
        model = fitted[name]
        duration = time.perf_counter() - tic
        ev = val if val is not None else train
        summary = {'n_triplets': int(len(actions)), 'n_actions': int(model.n_actions_),
                   'n_iter': int(model.n_iter_), 'duration_s': round(duration, 3),
                   'rmse': _rmse(model.predict(I0[ev], actions[ev]), I1[ev]),
                   'identity_rmse': _rmse(I0[ev], I1[ev]),
                   'patch_mean_rmse': _rmse(I0[ev].mean(axis=1, keepdims=True), I1[ev]),
                   'on': 'validation' if val is not None else 'training',
                   'form': results[name]['form'],
                   'candidates': {k: v.get('val_rmse', v.get('error'))
                                  for k, v in results.items()}}
        reply = {'n_iter': model.n_iter_, 'best_iter': model.best_iter_,
                 'stopped': model.stopped_, 'history': model.history_, 'summary': summary,
                 'form': results[name]['form']}
        if isinstance(model, LocalResidual):
            reply.update(kernels=model.kernels_, F=model.F_, alpha=model.alpha_,
                         model_params=model.get_params(),
                         action_motion=model.action_motion_, motion_scale=model.motion_scale_)
        else:
            reply.update(S=model.S_, M=model.M_, P=model.P_)
        if isinstance(model, ResidualSNet):
            reply.update(W=model.W_, F=model.F_, Q=model.Q_, model_params=model.get_params(),
                         action_motion=model.action_motion_, motion_scale=model.motion_scale_)
        return reply

    # -- online -----------------------------------------------------------------------------------

    def state(self):
        o = self.online
        if o is None or getattr(o, 'S_', None) is None:
            return None
        preq = o.prequential_rmse_
        return {'S': o.S_, 'M': o.M_, 'P': o.P_, 'n_actions': int(o.n_actions_),
                'n_pixels': int(o.n_pixels_), 'n_seen': int(o.n_seen_),
                'ready': bool(o.ready_),
                'grown_actions': list(o.grown_actions_), 'n_s_steps': int(o.n_s_steps_),
                'prequential_rmse': None if math.isnan(preq) else float(preq),
                'retina_shape': o.retina_shape}

    def online_start(self, req):
        from ..core.errors import ModelFileError
        from ..core.model import SNet
        from ..core.online import OnlineSNet

        params = dict(req['params'])
        self.online_params = params
        self.online, source = None, 'scratch'
        self.since_refine = 0
        path = req.get('path')
        if path and os.path.exists(path):
            try:
                self.online = OnlineSNet.load(path)
                for name in ('forgetting', 'p_steps', 'm_steps', 's_every', 's_steps',
                             'warmup'):
                    if name in params:
                        setattr(self.online, name, params[name])
                source = 'online checkpoint'
            except ModelFileError:
                batch = SNet.load(path)   # raises ModelFileError when neither kind
                self.online = OnlineSNet.from_batch(batch, **self._from_batch_params(batch))
                source = 'batch checkpoint'
        elif req.get('snet') is not None:
            snet = req['snet']
            batch = snet_from_reply(snet['params'], snet, snet['n_pixels'], snet['n_actions'])
            data = () if req.get('I0') is None else (req['I0'], req['I1'], req['actions'])
            self.online = OnlineSNet.from_batch(batch, *data, **self._from_batch_params(batch))
            source = 'batch model'
        return {'state': self.state(), 'source': source}

    def _from_batch_params(self, batch):
        params = {k: v for k, v in self.online_params.items()
                  if k not in ('n_sensors', 'n_motors', 'n_actions', 'retina_shape')}
        params['n_actions'] = max(int(batch.n_actions_),
                                  int(self.online_params.get('n_actions') or 0))
        return params

    def partial_fit(self, req):
        from ..core.online import OnlineSNet

        if self.online is None:
            if self.online_params is None:
                msg = 'partial_fit before online_start'
                raise RuntimeError(msg)
            params = dict(self.online_params)
            # from scratch: size M for the ids the collector announced so far
            params['n_actions'] = max(int(params.get('n_actions') or 0),
                                      int(req.get('n_actions') or 0)) or None
            self.online = OnlineSNet(**params)
        tic = time.perf_counter()
        self.online.partial_fit(req['i0'], req['i1'], req['action'], motion=req.get('motion'))
        update_ms = 1e3 * (time.perf_counter() - tic)
        n = int(np.shape(req['action'])[0]) if np.ndim(req['action']) else 1
        refine_ms = None
        self.since_refine += n
        every = int(req.get('refine_every') or 0)
        if every and self.online.ready_ and self.since_refine >= every:
            self.since_refine = 0
            tic = time.perf_counter()
            self.online.refine()
            refine_ms = 1e3 * (time.perf_counter() - tic)
        return {'state': self.state(), 'update_ms': update_ms, 'refine_ms': refine_ms, 'n': n}

    def save(self, req):
        if self.online is None or getattr(self.online, 'S_', None) is None:
            return {'message': 'no online model yet', 'saved': False}
        path = req['path']
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        self.online.save(path)
        return {'message': f'saved to {path}', 'saved': True}

    def reset(self, req):
        self.online = None
        return {}

    def serve(self, rx, tx):
        handlers = {'fit': self.fit, 'online_start': self.online_start,
                    'partial_fit': self.partial_fit, 'save': self.save, 'reset': self.reset}
        while True:
            try:
                while not rx.poll(1.0):
                    self.check_parent()
                req = rx.recv()
            except (EOFError, OSError):
                return
            op = req.get('op')
            if op == 'stop':
                return
            reply = {'op': op, 'id': req.get('id', 0), 'ok': True}
            try:
                handler = handlers[op]
                reply.update(handler(req))
            except Exception as err:  # noqa: BLE001 -- reported to the node, which logs it
                reply.update(ok=False, error=f'{type(err).__name__}: {err}')
            try:
                tx.send(reply)
            except (OSError, ValueError):
                return


def main(argv=None):
    """Run the worker process: ``python -m snet_ros.nodes._fit_worker PARENT_PID``."""
    argv = sys.argv[1:] if argv is None else argv
    parent_pid = int(argv[0]) if argv else os.getppid()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent_pid)
    # the pipes carry the protocol; anything printed goes to stderr instead
    rx = Connection(os.dup(0), writable=False)
    tx = Connection(os.dup(1), readable=False)
    os.dup2(2, 1)
    logging.basicConfig(level=logging.WARNING, stream=sys.stderr)
    import scipy.optimize  # noqa: F401 -- pay the import now, not in the first fit
    _Worker(parent_pid).serve(rx, tx)
    return 0


if __name__ == '__main__':
    sys.exit(main())
