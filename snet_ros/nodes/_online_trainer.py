# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner's ``mode: online``: an OnlineSNet in the model worker learns from every triplet.

Each triplet is predicted and published by the node first, then sent to the worker, whose
:class:`~snet_ros.core.online.OnlineSNet` learns from it (``partial_fit``: forgetting factor
``forgetting``, replay buffer of ``buffer_size`` triplets, S step every ``online_s_every``), so
every prediction is made before the model learnt its triplet (test-then-train). While an update
runs, newer triplets wait in a queue of at most ``max_pending`` (the oldest are dropped and
counted) and go as one mini-batch. The updated S, M, P come back after every update and predict
the next triplets.

With ``online_refine_every`` > 0 the worker follows the update, every that many triplets, with
one idle-time :meth:`~snet_ros.core.online.OnlineSNet.refine` round (joint steps on the
buffer). It is off by default: on a switch of environment it can hold the model at the
patch-mean solution, a stationary point of the buffer's loss that refinement converges to and
the cheaper online steps leave by their drift (test/nodes/test_adaptation.py shows the switch).

The model starts from ``model_path`` when it exists (an online checkpoint resumes exactly; a
batch SNet is the starting point, updated once ``online_warmup`` new triplets are buffered),
else from scratch, predicting (and scoring) once ``online_warmup`` triplets are buffered. A new
action id grows ``M`` by a row initialised from the nearest known move (``n_grown_actions``);
until its row exists it gets the identity prediction like any unknown id. The worker
checkpoints the model atomically (``OnlineSNet.save``, buffer included) every
``checkpoint_every`` triplets, on ``snet/save`` and on Ctrl-C. ``snet/train`` is refused.
"""

from collections import deque
import os

import numpy as np

from ._fit_worker import WorkerError, snet_from_reply

__all__ = ['OnlineTrainer']


def _percentiles(values):
    arr = np.asarray(values, dtype=np.float64) if len(values) else np.zeros(1)
    return float(np.percentile(arr, 50)), float(np.percentile(arr, 99))


class OnlineTrainer:
    """Send every triplet to the worker's OnlineSNet; see the module docstring."""

    mode = 'online'

    def __init__(self, host, buffer_size):
        self.host = host
        self.buffer_size = int(buffer_size)
        self.info = {}
        self.pending = []           # triplets waiting for the worker
        self.in_flight = False      # a request is out (the model start counts as one)
        self._since_checkpoint = 0
        self.update_ms = deque(maxlen=2000)     # worker time per partial_fit call
        self.refine_ms = deque(maxlen=2000)     # worker time per idle-time refine round
        self.update_batch = deque(maxlen=2000)  # triplets per call
        host.counts.update(n_updates=0, n_updated=0, n_update_failures=0,
                           n_dropped_pending=0, n_grown_actions=0, n_checkpoints=0,
                           n_refine_rounds=0)

    # -- the interface ----------------------------------------------------------------------------

    def start(self, restart=False):
        """Ask the worker for the model: from ``model_path`` when it exists, else scratch."""
        host = self.host
        params = {'n_sensors': host.param('n_sensors'), 'n_motors': host.param('n_motors'),
                  'n_actions': int(host.param('n_actions_min')) or None,
                  'forgetting': float(host.param('forgetting')),
                  'buffer_size': self.buffer_size,
                  'warmup': int(host.param('online_warmup')),
                  's_every': int(host.param('online_s_every')),
                  's_steps': int(host.param('online_s_steps')),
                  'random_state': int(host.param('seed'))}
        path = host.model_path if host.model_path and os.path.exists(host.model_path) else None
        self.in_flight = True      # triplets queue until the model is there
        try:
            host.worker.send('online_start', params=params, path=path)
        except WorkerError as err:
            host.get_logger().error(f'cannot start the online model: {err}')

    def on_triplet(self, trip):
        """Queue one decoded triplet for the worker (after the node predicted it)."""
        host = self.host
        with host.lock:
            self.pending.append((trip.i0, trip.i1, trip.action, trip.motion))
            extra = len(self.pending) - int(host.param('max_pending'))
            if extra > 0:
                del self.pending[:extra]
                host.counts['n_dropped_pending'] += extra
            if self.in_flight:
                return
        self._send_pending()

    def on_reply(self, reply):
        """Handle a worker reply: model start, update, checkpoint, or the worker's exit."""
        op = reply.get('op')
        if op in ('online_start', 'partial_fit'):
            self._on_update(reply)
        elif op == 'save':
            if not reply.get('ok'):
                self.host.get_logger().error(f"online checkpoint failed: {reply.get('error')}")
            elif reply.get('saved'):
                self.host.counts['n_checkpoints'] += 1
        elif op == 'exited':
            with self.host.lock:
                self.in_flight = False

    def train(self):
        """``snet/train`` is refused: the model learns from every triplet."""
        return False, 'online mode: the model learns from every triplet'

    def save(self):
        """Have the worker checkpoint the online model; return ``(ok, message)``."""
        host = self.host
        if not host.model_path:
            return False, 'model_path is none: checkpoints are off'
        try:
            reply = host.worker.call('save', timeout=30.0, path=host.model_path)
        except WorkerError as err:
            return False, str(err)
        ok = bool(reply.get('ok') and reply.get('saved'))
        return ok, reply.get('message') or reply.get('error', '?')

    def reset(self):
        """Drop the queue and the worker's model."""
        with self.host.lock:
            self.pending = []
        # replies to updates already sent arrive before this one (one pipe, in order), so the
        # node clearing its model after it leaves no stale online model behind
        try:
            self.host.worker.call('reset', timeout=30.0)
        except WorkerError as err:
            self.host.get_logger().error(f'cannot reset the online model: {err}')
        with self.host.lock:
            self.pending = []

    def status(self):
        """Online figures for ``snet/status``."""
        u50, u99 = _percentiles(list(self.update_ms))
        ms = np.array(self.update_ms)
        per = ms / np.maximum(np.array(self.update_batch), 1) if ms.size else ms
        t50, t99 = _percentiles(list(per))
        r50, r99 = _percentiles(list(self.refine_ms))
        return {'n_buffer': min(self.info.get('n_seen', 0), self.buffer_size),
                'buffer_size': self.buffer_size, 'training': False,
                'online': dict(self.info), 'pending': len(self.pending),
                'update_ms_p50': u50, 'update_ms_p99': u99,
                'update_ms_per_triplet_p50': t50, 'update_ms_per_triplet_p99': t99,
                'refine_ms_p50': r50, 'refine_ms_p99': r99,
                'mean_update_batch': float(np.mean(self.update_batch))
                if self.update_batch else 0.0}

    # -- updates ----------------------------------------------------------------------------------

    def _send_pending(self):
        host = self.host
        with host.lock:
            if self.in_flight or not self.pending:
                return
            batch, self.pending = self.pending, []
            self.in_flight = True
            n_actions = max(host.max_n_actions, int(host.param('n_actions_min')))
        try:
            host.worker.send('partial_fit', i0=np.stack([b[0] for b in batch]),
                             i1=np.stack([b[1] for b in batch]),
                             action=np.array([b[2] for b in batch], dtype=np.int64),
                             motion=np.stack([b[3] for b in batch]), n_actions=n_actions,
                             refine_every=int(host.param('online_refine_every')))
        except WorkerError as err:
            self.in_flight = False
            host.get_logger().error(f'online update not sent: {err}', throttle_duration_sec=5.0)

    def _on_update(self, reply):
        host, op = self.host, reply['op']
        try:
            if not reply.get('ok'):
                host.counts['n_update_failures'] += 1
                host.get_logger().error(f'online {op} failed: {reply.get("error")}',
                                        throttle_duration_sec=5.0)
                return
            state = reply.get('state')
            if op == 'online_start':
                self.info['source'] = reply.get('source')
                if state is not None:
                    host.get_logger().info(f"online model from the {reply.get('source')} "
                                           f"({state['n_actions']} actions, "
                                           f"{state['n_seen']} triplets seen)")
            else:
                n = int(reply.get('n', 1))
                self.update_ms.append(reply['update_ms'])
                if reply.get('refine_ms') is not None:
                    self.refine_ms.append(reply['refine_ms'])
                    host.counts['n_refine_rounds'] += 1
                self.update_batch.append(n)
                host.counts['n_updates'] += 1
                host.counts['n_updated'] += n
                self._since_checkpoint += n
            if state is not None:
                self._install(state)
                if op == 'online_start':
                    # only now: a status published in between would say resumed without n_seen
                    with host.lock:
                        host.resumed = reply.get('source') != 'scratch'
        finally:
            with host.lock:
                self.in_flight = False
        self._send_pending()
        if self._since_checkpoint >= host.param('checkpoint_every') and host.model_path:
            self._since_checkpoint = 0
            try:
                host.worker.send('save', path=host.model_path)
            except WorkerError as err:
                host.get_logger().error(f'cannot checkpoint: {err}', throttle_duration_sec=5.0)
            host.publish_maps()

    def _install(self, state):
        grown = state['grown_actions']
        self.host.counts['n_grown_actions'] = len(grown)
        self.info.update(n_seen=state['n_seen'], ready=state['ready'],
                         n_s_steps=state['n_s_steps'],
                         prequential_rmse=state['prequential_rmse'],
                         grown_actions=grown[-10:])
        if not state['ready']:
            return
        shape = state.get('retina_shape') or self.host.retina_shape
        params = {'n_sensors': int(state['S'].shape[0]), 'n_motors': int(state['P'].shape[0]),
                  'n_actions': state['n_actions'],
                  'retina_shape': None if shape is None else [int(v) for v in shape]}
        model = snet_from_reply(params, state, state['n_pixels'], state['n_actions'])
        self.host.install_model(model, level=state['prequential_rmse'], keep_level=True)
