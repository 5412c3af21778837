# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner's ``mode: batch``: retrain an SNet on a bounded buffer in the model worker.

The buffer is a ``deque(maxlen=buffer_size)``: memory stays flat however long the input runs.
Every ``train_every`` new triplets (once the buffer holds ``min_triplets``), or on
``snet/train``, a snapshot of the buffer goes to the worker (:mod:`._fit_worker`), which fits
the ``forms`` and keeps the best (``val_fraction`` held out as contiguous time blocks, for early
stopping, the choice of form and the reported RMSEs) while predictions keep flowing with the
current model. The fitted model comes back, is swapped in under the node's lock and is
checkpointed atomically to ``model_path`` (a crash leaves the previous file intact). At start
the trainer resumes from ``model_path`` when it exists (an online checkpoint is read as its
SNet).

Action ids the model has not seen (``action >= n_actions_``, e.g. new bin combinations from the
collector) get the identity prediction and no score in the node; they are included in the next
training.

The trainer talks to the node (its *host*) through: ``param``, ``get_logger``, ``lock``,
``counts``, ``worker``, ``model_path``, ``snapshot()``, ``install_model()``, ``publish_maps()``
and ``publish_status()``.
"""

from collections import deque
import os

import numpy as np

from ..core.errors import ModelFileError
from ..core.selection import load_model
from ..core.splits import split_blocks
from ._fit_worker import WorkerError, snet_from_reply

__all__ = ['BatchTrainer']


class BatchTrainer:
    """Buffer triplets and retrain an SNet in the worker; see the module docstring."""

    mode = 'batch'

    def __init__(self, host, buffer_size):
        self.host = host
        self.buffer = deque(maxlen=int(buffer_size))
        self.training = False
        self.last_training = None
        self._job = None

    # -- the interface ----------------------------------------------------------------------------

    def start(self, restart=False):
        """Resume from ``model_path`` (at start only; after a worker restart nothing to do)."""
        host = self.host
        if restart or not host.model_path or not os.path.exists(host.model_path):
            return
        try:
            model, _, extra = load_model(host.model_path, with_extras=True)
        except ModelFileError as err:
            try:
                from ..core.online import OnlineSNet
                model, extra = OnlineSNet.load(host.model_path).to_snet(), {}
            except ModelFileError:
                host.get_logger().error(f'cannot resume from {host.model_path}: {err}')
                return
        host.counts['n_trainings'] = int(extra.get('n_trainings', 0))
        self.last_training = extra.get('last_training')
        host.install_model(model, level=extra.get('level') or extra.get('val_rmse'),
                           resumed=True)

    def on_triplet(self, trip):
        """Buffer one decoded triplet; start a training every ``train_every`` triplets."""
        host = self.host
        with host.lock:
            self.buffer.append((trip.i0.astype(np.float32), trip.i1.astype(np.float32),
                                trip.action, np.asarray(trip.motion, dtype=np.float64)))
            host.counts['n_since_training'] += 1
            due = (host.counts['n_since_training'] >= host.param('train_every')
                   and len(self.buffer) >= host.param('min_triplets') and not self.training)
        if due:
            self.request_training()

    def on_reply(self, reply):
        """Handle a worker reply: a finished fit, or the worker's exit."""
        op = reply.get('op')
        if op == 'fit':
            self._on_fit(reply)
        elif op == 'exited':
            with self.host.lock:
                if self.training:
                    self.host.counts['n_train_failures'] += 1
                self.training = False

    def train(self):
        """``snet/train``: start a training now; return ``(ok, message)``."""
        if self.training:
            return False, 'a training is already running'
        if len(self.buffer) < 10:
            return False, f'only {len(self.buffer)} triplets buffered (need 10)'
        n = self.request_training()
        return n > 0, f'training on {n} triplets' if n else 'a training is running'

    def save(self):
        """Checkpoint the current model to ``model_path``; return ``(ok, message)``."""
        host = self.host
        if not host.model_path:
            return False, 'model_path is none: checkpoints are off'
        model, level, _ = host.snapshot()
        if model is None:
            return False, 'no model yet'
        extra = {'n_trainings': host.counts['n_trainings'], 'level': level,
                 'last_training': self.last_training}
        try:
            os.makedirs(os.path.dirname(host.model_path), exist_ok=True)
            model.save(host.model_path, extra=extra)
        except OSError as err:
            host.get_logger().error(f'cannot save to {host.model_path}: {err}')
            return False, str(err)
        return True, f'saved to {host.model_path}'

    def reset(self):
        """Forget the buffer (the node forgets the model); a running fit will be discarded."""
        with self.host.lock:
            self.buffer.clear()
            self.host.counts['n_since_training'] = 0

    def status(self):
        """Batch figures for ``snet/status``."""
        return {'n_buffer': len(self.buffer), 'buffer_size': self.buffer.maxlen,
                'training': self.training, 'last_training': self.last_training}

    # -- training ---------------------------------------------------------------------------------

    def request_training(self):
        """Send a snapshot of the buffer to the worker; return its size (0: busy).

        The snapshot is taken here, in the caller's thread, so a training triggered by the
        ``train_every``-th triplet sees exactly the triplets received so far.
        """
        host = self.host
        with host.lock:
            if self.training or len(self.buffer) < 2:
                return 0
            data = list(self.buffer)
            shape, generation = host.retina_shape, host.generation
            n_actions = max(host.max_n_actions, int(host.param('n_actions_min')))
            host.counts['n_since_training'] = 0
            self.training = True
        # The buffer is in arrival order and consecutive triplets share a frame, so a random
        # hold-out would validate (and choose the form) on near-copies of training triplets:
        # hold out contiguous time blocks instead, and drop the triplet at each block boundary.
        split = split_blocks(len(data), val_fraction=host.param('val_fraction'),
                             test_fraction=0.0, random_state=host.param('seed'))
        # Fewer than 5 held out would choose the form on noise: train on everything instead.
        val = None
        if split.val.size >= 5:
            kept = np.sort(np.concatenate([split.train, split.val]))
            data = [data[k] for k in kept]
            val = np.searchsorted(kept, split.val)
        n_val = 0 if val is None else int(val.size)
        I0 = np.stack([d[0] for d in data])
        I1 = np.stack([d[1] for d in data])
        actions = np.array([d[2] for d in data], dtype=np.int64)
        n_actions = max(n_actions, int(actions.max()) + 1)
        params = {'n_sensors': host.param('n_sensors'), 'n_motors': host.param('n_motors'),
                  'n_actions': n_actions, 'retina_shape': [int(v) for v in shape],
                  'max_iter': host.param('max_iter'), 'patience': host.param('patience'),
                  # 0 turns the plateau rule off: the patience rule alone, as before it
                  'plateau_tol': host.param('plateau_tol') or None,
                  'random_state': host.param('seed'),
                  'time_budget_s': host.param('time_budget_s')}
        self._job = {'generation': generation, 'params': params, 'n_pixels': I0.shape[1],
                     'n_actions': n_actions}
        host.get_logger().info(f'training on {len(data) - n_val} triplets ({n_val} held out), '
                               f'{n_actions} actions, in worker {host.worker.pid}')
        try:
            # The moves go along: ResidualSNet and LocalResidual predict from them.
            host.worker.send('fit', I0=I0, I1=I1, actions=actions, val=val, params=params,
                             motion=np.stack([d[3] for d in data]),
                             forms=tuple(str(host.param('forms')).split()))
        except WorkerError as err:
            host.get_logger().error(f'cannot start a training: {err}')
            self.training = False
            return 0
        return len(data)

    def _on_fit(self, reply):
        host, job = self.host, self._job
        try:
            if not reply.get('ok'):
                host.counts['n_train_failures'] += 1
                host.get_logger().error(f"training failed: {reply.get('error')}")
                return
            model = snet_from_reply(job['params'], reply, job['n_pixels'], job['n_actions'])
            summary = reply['summary']
            if not host.install_model(model, level=summary['rmse'],
                                      generation=job['generation']):
                host.get_logger().info('discarding a training started before snet/reset')
                return
            host.counts['n_trainings'] += 1
            self.last_training = summary
        finally:
            self.training = False
        host.get_logger().info(
            f"trained in {summary['duration_s']:.1f} s ({model.n_iter_} iterations), kept the "
            f"{summary.get('form', 'paper')} form: RMSE {summary['rmse']:.4f}, identity "
            f"{summary['identity_rmse']:.4f}, patch mean {summary['patch_mean_rmse']:.4f}")
        self.save()
        host.publish_status()
