# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The ``learner`` node: grows an SNet from ``snet/triplets`` and publishes live predictions.

Subscribes

- ``snet/triplets`` (``sensor_msgs/Image``, see :mod:`snet_ros.io.triplet_msg`), reliable.

Publishes (one message of each per triplet, stamped with the triplet's stamp, time of ``i1``)

- ``snet/prediction`` (``sensor_msgs/Image`` 32FC1, retina-sized): the predicted ``i1``.
- ``snet/residual`` (``sensor_msgs/Image`` 32FC1): ``i1 - prediction``.
- ``snet/exafference`` (``geometry_msgs/PointStamped``): ``point.x`` the exafference score,
  ``point.y`` the residual RMSE of the frame, ``point.z`` the running self-caused level it is
  divided by; ``header.frame_id`` is the triplet's frame. Only for frames the model can score.
- ``snet/rf_map``, ``snet/mf_map`` (``sensor_msgs/Image`` rgb8, transient local, depth 1):
  :func:`snet_ros.viz.maps.rf_map` and :func:`~snet_ros.viz.maps.mf_map` after each training
  (and at start when a checkpoint was loaded).
- ``snet/status`` (``std_msgs/String``, JSON): counters and the last training's RMSEs against
  the identity and patch-mean predictors, every ``status_period_s`` and after each training.

Services (``std_srvs/Trigger``): ``snet/train`` (train now on the buffer; batch mode only),
``snet/save`` (write the model to ``model_path``), ``snet/reset`` (forget the buffer and the
model, delete the checkpoint; a training in progress is discarded).

Exafference score
-----------------
For a frame with residual ``r = i1 - i1'`` (``Ns`` pixels) the score is
``s = rmse(r) / L`` with ``rmse(r) = sqrt(mean(r**2))`` and ``L`` a running estimate of the
residual RMSE of *self-caused* frames: ``L`` starts at the validation RMSE of the last training
(online: the model's prequential RMSE when it becomes ready), and each frame with
``s < exafference_threshold`` updates ``L <- (1 - a) L + a rmse(r)`` with
``a = exafference_alpha``. Frames above the threshold (probably something else moving) do not
update it. So ``s`` is about 1 for frames the robot's own movement explains and large when
something the movement does not explain changed the image.

The model worker
----------------
All fitting runs in a child process (:mod:`snet_ros.nodes._fit_worker`, no ROS in it), so the
executor thread that decodes, predicts and publishes never waits for a fit. The worker dies with
the node (also after ``kill -9``), and ``destroy_node`` stops it; if it dies, the node logs it
and starts another at the next status tick.

Training, ``mode: batch``
-------------------------
The buffer is a ``deque(maxlen=buffer_size)``: memory stays flat however long the input runs.
Every ``train_every`` new triplets (once the buffer holds ``min_triplets``), or on
``snet/train``, a snapshot of the buffer goes to the worker, which fits a new
:class:`~snet_ros.core.model.SNet` (``val_fraction`` held out for early stopping and the
reported RMSEs) while predictions keep flowing with the current model; the fitted S, M, P come
back, the new model is swapped in under a lock and checkpointed atomically to ``model_path`` (a
crash leaves the previous file intact). At start the node resumes from ``model_path`` when it
exists (an online checkpoint is read as its SNet). Ctrl-C saves the model.

Action ids the model has not seen (``action >= n_actions_`` of the current model, e.g. new bin
combinations from the collector) get the identity prediction and no score; they are counted in
``n_unknown_actions`` and included in the next training.

Training, ``mode: online``
--------------------------
Each triplet is predicted and published first, then sent to the worker, whose
:class:`~snet_ros.core.online.OnlineSNet` learns from it (``partial_fit``: forgetting factor
``forgetting``, replay buffer of ``buffer_size`` triplets, S step every ``online_s_every``). With
``online_refine_every`` > 0 the worker follows the update, every that many triplets, with one
idle-time :meth:`~snet_ros.core.online.OnlineSNet.refine` round (joint steps on the buffer; at 2 Hz
it is otherwise idle almost all the time), which the replies' ``refine_ms`` and the status'
``n_refine_rounds`` / ``refine_ms_p50`` report. It is off by default: in the node adaptation test
(9x9 retina, 6 RFs, forgetting 0.995) it held the model at the patch-mean solution after the switch
in 2 of 3 runs, where without it the model recovered in 466 triplets. Replaying one run's triplets
offline did the same, so the cause is the objective, not the node: the fields learnt on texture
average the stripes away, a stationary point of the buffer's loss, which refinement converges to
and the cheaper online steps leave by their drift. While an update runs, newer triplets wait in a
bounded queue and go as one mini-batch. The updated S, M, P come back after every update and
predict the next triplets. The model starts from ``model_path`` when it exists (an online
checkpoint resumes exactly; a batch SNet is the starting point, updated once ``online_warmup`` new
triplets are buffered), else from scratch, predicting (and scoring) once ``online_warmup`` triplets
are buffered. A new action id grows ``M`` by a row initialised from the nearest known move
(``n_grown_actions`` in the status); until its row exists it gets the identity prediction like any
unknown id. The worker checkpoints the online model atomically (``OnlineSNet.save``, buffer
included) every ``checkpoint_every`` triplets, on ``snet/save`` and on Ctrl-C. ``snet/train`` is
refused.
"""

from collections import deque
import json
import os
import threading
import time

from geometry_msgs.msg import PointStamped
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from ..core.errors import ModelFileError
from ..core.model import SNet
from ..io.images import image_fields
from ..io.triplet_msg import TripletMsgError, decode
from ..viz.maps import mf_map, rf_map
from ._fit_worker import WorkerClient, WorkerError, snet_from_reply
from ._params import Param, declare, in_range, non_negative, one_of, positive
from ._spin import spin_node

__all__ = ['LearnerNode', 'PARAMS', 'main']


def _forgetting(value):
    return None if 0.0 < value <= 1.0 else f'must be in (0, 1], got {value!r}'


PARAMS = (
    Param('mode', 'batch', 'batch: retrain SNet every train_every triplets; online: update an '
          'OnlineSNet from every triplet', one_of('batch', 'online')),
    Param('model_path', 'snet_model.npz', "checkpoint file (atomic npz), resumed at start; '' "
          'disables checkpoints'),
    Param('buffer_size', 5000, 'most triplets kept for training (oldest dropped); online: the '
          'replay buffer', positive),
    Param('train_every', 200, 'batch: retrain after this many new triplets', positive,
          static=False),
    Param('min_triplets', 100, 'batch: no automatic training below this many buffered triplets',
          positive, static=False),
    Param('n_sensors', 9, 'receptive fields of the SNet', positive, static=False),
    Param('n_motors', 9, 'movement fields of the SNet', positive, static=False),
    Param('n_actions_min', 0, 'size the model for at least this many action ids',
          non_negative, static=False),
    Param('max_iter', 200, 'batch: SNet outer iterations per training', positive, static=False),
    Param('patience', 10, 'batch: SNet early-stopping patience', positive, static=False),
    Param('time_budget_s', 60.0, 'batch: wall-time cap of one training, seconds', positive,
          static=False),
    Param('val_fraction', 0.2, 'batch: share of the buffer held out for early stopping',
          in_range(0.0, 0.5), static=False),
    Param('seed', 0, 'seed of the SNet initialisation and the validation split',
          non_negative, static=False),
    Param('forgetting', 0.999, 'online: forgetting factor per triplet, in (0, 1] (1 / (1 - f) '
          'triplets of memory)', _forgetting),
    Param('online_warmup', 200, 'online: buffered triplets before the model is updated (and, '
          'from scratch, used)', positive),
    Param('online_s_every', 50, 'online: triplets between receptive-field (S) steps', positive),
    Param('online_s_steps', 10, 'online: L-BFGS-B iterations per S step', positive),
    Param('online_refine_every', 0, 'online: triplets between idle-time refine rounds (joint '
          'steps on the buffer in the worker; 0: none)', non_negative, static=False),
    Param('max_pending', 200, 'online: most triplets waiting for the worker (oldest dropped)',
          positive),
    Param('checkpoint_every', 200, 'online: checkpoint after this many updated triplets',
          positive, static=False),
    Param('exafference_alpha', 0.05, 'update rate of the self-caused residual level',
          in_range(0.0, 1.0), static=False),
    Param('exafference_threshold', 3.0, 'frames scoring above this do not update the level',
          positive, static=False),
    Param('map_scale', 16, 'pixels per retina pixel in snet/rf_map', positive),
    Param('status_period_s', 2.0, 'period of snet/status', positive),
)


def _float_image(header, values, shape):
    return Image(header=header, **image_fields(np.asarray(values).reshape(shape), '32FC1'))


def _rgb_image(header, rgb):
    return Image(header=header, **image_fields(np.asarray(rgb, dtype=np.uint8), 'rgb8'))


def _percentiles(values):
    arr = np.asarray(values, dtype=np.float64) if len(values) else np.zeros(1)
    return float(np.percentile(arr, 50)), float(np.percentile(arr, 99))


class LearnerNode(Node):
    """Buffers triplets, trains SNet in a worker process and predicts every triplet."""

    def __init__(self, **kwargs):
        super().__init__('learner', **kwargs)
        p = declare(self, PARAMS)
        self.mode = p['mode']
        self.model_path = os.path.abspath(os.path.expanduser(p['model_path'])) \
            if p['model_path'] else ''
        self.buffer = deque(maxlen=p['buffer_size'])
        self.lock = threading.Lock()
        self.model = None
        self.level = None
        self.retina_shape = None
        self.max_n_actions = 0
        self.counts = {'n_received': 0, 'n_malformed': 0, 'n_shape_mismatch': 0,
                       'n_predicted': 0, 'n_scored': 0, 'n_unscored': 0,
                       'n_unknown_actions': 0, 'n_trainings': 0, 'n_train_failures': 0,
                       'n_since_training': 0, 'n_worker_restarts': 0}
        if self.mode == 'online':
            self.counts.update(n_updates=0, n_updated=0, n_update_failures=0,
                               n_dropped_pending=0, n_grown_actions=0, n_checkpoints=0,
                               n_refine_rounds=0)
        self.last_training = None
        self.online_info = {}
        self.resumed = False
        self.latency_s = deque(maxlen=2000)
        self.update_ms = deque(maxlen=2000)     # worker time per partial_fit call
        self.refine_ms = deque(maxlen=2000)     # worker time per idle-time refine round
        self.update_batch = deque(maxlen=2000)  # triplets per call
        self._generation = 0
        self._training = False
        self._job = None
        self._pending = []          # online: triplets waiting for the worker
        self._in_flight = False     # online: a partial_fit request is out
        self._since_checkpoint = 0
        self._online_shape = None
        self._worker_dead = False

        self.pred_pub = self.create_publisher(Image, 'snet/prediction', QoSProfile(depth=10))
        self.res_pub = self.create_publisher(Image, 'snet/residual', QoSProfile(depth=10))
        self.exa_pub = self.create_publisher(PointStamped, 'snet/exafference',
                                             QoSProfile(depth=50))
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.rf_pub = self.create_publisher(Image, 'snet/rf_map', latched)
        self.mf_pub = self.create_publisher(Image, 'snet/mf_map', latched)
        self.status_pub = self.create_publisher(String, 'snet/status', QoSProfile(depth=10))
        self.create_subscription(Image, 'snet/triplets', self.on_triplet, QoSProfile(depth=1000))
        self.create_service(Trigger, 'snet/train', self.on_train)
        self.create_service(Trigger, 'snet/save', self.on_save)
        self.create_service(Trigger, 'snet/reset', self.on_reset)
        self.create_timer(p['status_period_s'], self.on_status_timer)
        self.worker = WorkerClient(self._on_worker_reply)
        if self.mode == 'batch':
            self._resume()
        else:
            self._start_online()
        self.get_logger().info(
            f'learner ({self.mode}, worker pid {self.worker.pid}): buffer {p["buffer_size"]}'
            + (f', retrain every {p["train_every"]} triplets' if self.mode == 'batch' else
               f', forgetting {p["forgetting"]}')
            + f', checkpoint {self.model_path or "off"}'
            + (f' (resumed, {self.model.n_actions_} actions)' if self.resumed else ''))

    def param(self, name):
        """Current value of a parameter (dynamic ones may change at run time)."""
        return self.get_parameter(name).value

    # -- checkpoint -------------------------------------------------------------------------------

    def _resume(self):
        if not self.model_path or not os.path.exists(self.model_path):
            return
        try:
            model, _, extra = SNet.load(self.model_path, with_extras=True)
        except ModelFileError as err:
            try:
                from ..core.online import OnlineSNet
                model, extra = OnlineSNet.load(self.model_path).to_snet(), {}
            except ModelFileError:
                self.get_logger().error(f'cannot resume from {self.model_path}: {err}')
                return
        self.model = model
        self.retina_shape = model.retina_shape_
        self.level = extra.get('level') or extra.get('val_rmse')
        self.counts['n_trainings'] = int(extra.get('n_trainings', 0))
        self.last_training = extra.get('last_training')
        self.max_n_actions = model.n_actions_
        self.resumed = True
        self._publish_maps(model)

    def save(self):
        """Checkpoint the current model to ``model_path``; return ``(ok, message)``."""
        if not self.model_path:
            return False, 'model_path is empty: checkpoints are off'
        if self.mode == 'online':
            try:
                reply = self.worker.call('save', timeout=30.0, path=self.model_path)
            except WorkerError as err:
                return False, str(err)
            ok = bool(reply.get('ok') and reply.get('saved'))
            return ok, reply.get('message') or reply.get('error', '?')
        with self.lock:
            model, level = self.model, self.level
        if model is None:
            return False, 'no model yet'
        extra = {'n_trainings': self.counts['n_trainings'], 'level': level,
                 'last_training': self.last_training}
        try:
            os.makedirs(os.path.dirname(self.model_path), exist_ok=True)
            model.save(self.model_path, extra=extra)
        except OSError as err:
            self.get_logger().error(f'cannot save to {self.model_path}: {err}')
            return False, str(err)
        return True, f'saved to {self.model_path}'

    # -- triplets ---------------------------------------------------------------------------------

    def on_triplet(self, msg):
        """Buffer, predict, publish prediction, residual and score (never raises)."""
        tic = time.perf_counter()
        self.counts['n_received'] += 1
        try:
            trip = decode(msg)
        except TripletMsgError as err:
            self.counts['n_malformed'] += 1
            self.get_logger().warning(f'dropping a malformed triplet: {err}',
                                      throttle_duration_sec=5.0)
            return
        with self.lock:
            if self.retina_shape is None:
                self.retina_shape = trip.retina_shape
            if trip.retina_shape != self.retina_shape:
                self.counts['n_shape_mismatch'] += 1
                self.get_logger().warning(
                    f'dropping a triplet of retina {trip.retina_shape}, expected '
                    f'{self.retina_shape} (snet/reset to switch)', throttle_duration_sec=5.0)
                return
            if self.mode == 'batch':
                self.buffer.append((trip.i0.astype(np.float32), trip.i1.astype(np.float32),
                                    trip.action))
            self.max_n_actions = max(self.max_n_actions, trip.n_actions, trip.action + 1)
            self.counts['n_since_training'] += 1
            model, level, generation = self.model, self.level, self._generation
        try:
            self._predict_and_publish(msg.header, trip, model, level, generation)
        except Exception as err:  # noqa: BLE001 -- one bad frame must not stop the node
            self.get_logger().error(f'prediction failed: {err!r}', throttle_duration_sec=5.0)
        self.latency_s.append(time.perf_counter() - tic)
        if self.mode == 'online':
            self._queue_update(trip)
        elif (self.counts['n_since_training'] >= self.param('train_every')
                and len(self.buffer) >= self.param('min_triplets') and not self._training):
            self.request_training()

    def _predict_and_publish(self, header, trip, model, level, generation):
        scored = model is not None and trip.action < model.n_actions_
        if scored:
            pred = model.predict(trip.i0[None, :], np.array([trip.action]))[0]
        else:
            pred = trip.i0
            self.counts['n_unscored'] += 1
            if model is not None:
                self.counts['n_unknown_actions'] += 1
        residual = trip.i1 - pred
        self.pred_pub.publish(_float_image(header, pred, trip.retina_shape))
        self.res_pub.publish(_float_image(header, residual, trip.retina_shape))
        self.counts['n_predicted'] += 1
        if not scored:
            return
        err = float(np.sqrt(np.mean(residual ** 2)))
        level = level if level and level > 0 else err or 1.0
        score = err / level
        if score < self.param('exafference_threshold'):
            alpha = self.param('exafference_alpha')
            with self.lock:
                if self._generation == generation:
                    self.level = (1 - alpha) * level + alpha * err
        out = PointStamped(header=header)
        out.point.x, out.point.y, out.point.z = score, err, level
        self.exa_pub.publish(out)
        self.counts['n_scored'] += 1

    # -- the worker -------------------------------------------------------------------------------

    def _on_worker_reply(self, reply):
        """Reader thread: a fit finished, an online update came back, or the worker exited."""
        op = reply.get('op')
        if op == 'fit':
            self._on_fit(reply)
        elif op in ('partial_fit', 'online_start'):
            self._on_online(reply)
        elif op == 'save':
            if not reply.get('ok'):
                self.get_logger().error(f"online checkpoint failed: {reply.get('error')}")
            elif reply.get('saved'):
                self.counts['n_checkpoints'] += 1
        elif op == 'exited':
            self.get_logger().error(f"{reply['error']}; restarting it")
            with self.lock:
                self._worker_dead = True
                if self._training:
                    self.counts['n_train_failures'] += 1
                self._training = False
                self._in_flight = False

    def on_status_timer(self):
        """Publish the status; restart a dead worker (from the executor thread)."""
        if self._worker_dead and not self.worker.alive():
            self._worker_dead = False
            self.counts['n_worker_restarts'] += 1
            self.worker.stop()
            self.worker = WorkerClient(self._on_worker_reply)
            if self.mode == 'online':
                self._start_online()
        self.publish_status()

    # -- batch training ---------------------------------------------------------------------------

    def request_training(self):
        """Send a snapshot of the buffer to the worker; return its size (0: busy).

        The snapshot is taken here, in the caller's thread, so a training triggered by the
        ``train_every``-th triplet sees exactly the triplets received so far.
        """
        with self.lock:
            if self._training or len(self.buffer) < 2:
                return 0
            data = list(self.buffer)
            shape, generation = self.retina_shape, self._generation
            n_actions = max(self.max_n_actions, int(self.param('n_actions_min')))
            self.counts['n_since_training'] = 0
            self._training = True
        I0 = np.stack([d[0] for d in data])
        I1 = np.stack([d[1] for d in data])
        actions = np.array([d[2] for d in data], dtype=np.int64)
        n_actions = max(n_actions, int(actions.max()) + 1)
        rng = np.random.default_rng(self.param('seed'))
        order = rng.permutation(len(data))
        n_val = int(round(self.param('val_fraction') * len(data)))
        val = np.sort(order[:n_val]) if n_val >= 5 else None
        params = {'n_sensors': self.param('n_sensors'), 'n_motors': self.param('n_motors'),
                  'n_actions': n_actions, 'retina_shape': [int(v) for v in shape],
                  'max_iter': self.param('max_iter'), 'patience': self.param('patience'),
                  # patience is the node's only stopping parameter, so the patience rule alone
                  'plateau_tol': None,
                  'random_state': self.param('seed'),
                  'time_budget_s': self.param('time_budget_s')}
        self._job = {'generation': generation, 'params': params, 'n_pixels': I0.shape[1],
                     'n_actions': n_actions}
        self.get_logger().info(f'training on {len(data) - (n_val if val is not None else 0)} '
                               f'triplets ({n_val if val is not None else 0} held out), '
                               f'{n_actions} actions, in worker {self.worker.pid}')
        try:
            self.worker.send('fit', I0=I0, I1=I1, actions=actions, val=val, params=params)
        except WorkerError as err:
            self.get_logger().error(f'cannot start a training: {err}')
            self._training = False
            return 0
        return len(data)

    def _on_fit(self, reply):
        job = self._job
        try:
            if not reply.get('ok'):
                self.counts['n_train_failures'] += 1
                self.get_logger().error(f"training failed: {reply.get('error')}")
                return
            model = snet_from_reply(job['params'], reply, job['n_pixels'], job['n_actions'])
            summary = reply['summary']
            with self.lock:
                if job['generation'] != self._generation:
                    self.get_logger().info('discarding a training started before snet/reset')
                    return
                self.model, self.level = model, summary['rmse']
                self._generation += 1       # a new level: stale level updates are dropped
                self.counts['n_trainings'] += 1
                self.last_training = summary
        finally:
            self._training = False
        self.get_logger().info(
            f"trained in {summary['duration_s']:.1f} s ({model.n_iter_} iterations): RMSE "
            f"{summary['rmse']:.4f}, identity {summary['identity_rmse']:.4f}, patch mean "
            f"{summary['patch_mean_rmse']:.4f}")
        self.save()
        self._publish_maps(model)
        self.publish_status()

    # -- online learning --------------------------------------------------------------------------

    def _online_params(self):
        return {'n_sensors': self.param('n_sensors'), 'n_motors': self.param('n_motors'),
                'n_actions': int(self.param('n_actions_min')) or None,
                'forgetting': float(self.param('forgetting')),
                'buffer_size': int(self.param('buffer_size')),
                'warmup': int(self.param('online_warmup')),
                's_every': int(self.param('online_s_every')),
                's_steps': int(self.param('online_s_steps')),
                'random_state': int(self.param('seed'))}

    def _start_online(self):
        params = self._online_params()
        path = self.model_path if self.model_path and os.path.exists(self.model_path) else None
        self._in_flight = True      # triplets queue until the model is there
        self.worker.send('online_start', params=params, path=path)

    def _queue_update(self, trip):
        with self.lock:
            if self.retina_shape is not None and self._online_shape is None:
                self._online_shape = self.retina_shape
            self._pending.append((trip.i0, trip.i1, trip.action, trip.motion))
            extra = len(self._pending) - int(self.param('max_pending'))
            if extra > 0:
                del self._pending[:extra]
                self.counts['n_dropped_pending'] += extra
            if self._in_flight:
                return
        self._send_pending()

    def _send_pending(self):
        with self.lock:
            if self._in_flight or not self._pending:
                return
            batch, self._pending = self._pending, []
            self._in_flight = True
            n_actions = max(self.max_n_actions, int(self.param('n_actions_min')))
        try:
            self.worker.send('partial_fit', i0=np.stack([b[0] for b in batch]),
                             i1=np.stack([b[1] for b in batch]),
                             action=np.array([b[2] for b in batch], dtype=np.int64),
                             motion=np.stack([b[3] for b in batch]), n_actions=n_actions,
                             refine_every=int(self.param('online_refine_every')))
        except WorkerError as err:
            self._in_flight = False
            self.get_logger().error(f'online update not sent: {err}', throttle_duration_sec=5.0)

    def _on_online(self, reply):
        op = reply['op']
        try:
            if not reply.get('ok'):
                key = 'n_update_failures'
                self.counts[key] += 1
                self.get_logger().error(f'online {op} failed: {reply.get("error")}',
                                        throttle_duration_sec=5.0)
                return
            state = reply.get('state')
            if op == 'online_start':
                source = reply.get('source')
                self.online_info['source'] = source
                if state is not None:
                    self.get_logger().info(f'online model from the {source} '
                                           f'({state["n_actions"]} actions, '
                                           f'{state["n_seen"]} triplets seen)')
            else:
                self.update_ms.append(reply['update_ms'])
                if reply.get('refine_ms') is not None:
                    self.refine_ms.append(reply['refine_ms'])
                    self.counts['n_refine_rounds'] += 1
                self.update_batch.append(int(reply.get('n', 1)))
                self.counts['n_updates'] += 1
                self.counts['n_updated'] += int(reply.get('n', 1))
                self._since_checkpoint += int(reply.get('n', 1))
            if state is not None:
                self._install_online(state)
                if op == 'online_start':
                    # only now: a status published in between would say resumed without n_seen
                    self.resumed = reply.get('source') != 'scratch'
        finally:
            with self.lock:
                self._in_flight = False
        self._send_pending()
        if self._since_checkpoint >= self.param('checkpoint_every') and self.model_path:
            self._since_checkpoint = 0
            try:
                self.worker.send('save', path=self.model_path)
            except WorkerError as err:
                self.get_logger().error(f'cannot checkpoint: {err}', throttle_duration_sec=5.0)
            if self.model is not None:
                self._publish_maps(self.model)

    def _install_online(self, state):
        grown = state['grown_actions']
        self.counts['n_grown_actions'] = len(grown)
        self.online_info.update(n_seen=state['n_seen'], ready=state['ready'],
                                n_s_steps=state['n_s_steps'],
                                prequential_rmse=state['prequential_rmse'],
                                grown_actions=grown[-10:])
        if not state['ready']:
            return
        shape = state.get('retina_shape') or self._online_shape or self.retina_shape
        params = {'n_sensors': int(state['S'].shape[0]), 'n_motors': int(state['P'].shape[0]),
                  'n_actions': state['n_actions'],
                  'retina_shape': None if shape is None else [int(v) for v in shape]}
        model = snet_from_reply(params, state, state['n_pixels'], state['n_actions'])
        with self.lock:
            first = self.model is None
            self.model = model
            if self.retina_shape is None and shape is not None:
                self.retina_shape = tuple(int(v) for v in shape)
            if self.level is None and state['prequential_rmse']:
                self.level = state['prequential_rmse']
        if first:
            self._publish_maps(model)

    # -- maps, services ---------------------------------------------------------------------------

    def _publish_maps(self, model):
        try:
            hdr = Header(stamp=self.get_clock().now().to_msg(), frame_id='snet')
            self.rf_pub.publish(_rgb_image(hdr, rf_map(model.S_, model.retina_shape_,
                                                       scale=self.param('map_scale'))))
            self.mf_pub.publish(_rgb_image(hdr, mf_map(model.M_, grid_shape=None)))
        except Exception as err:  # noqa: BLE001 -- maps are a by-product
            self.get_logger().error(f'cannot draw the maps: {err!r}')

    def on_train(self, request, response):
        """``snet/train``: start a training now (batch mode)."""
        if self.mode == 'online':
            response.success = False
            response.message = 'online mode: the model learns from every triplet'
        elif self._training:
            response.success, response.message = False, 'a training is already running'
        elif len(self.buffer) < 10:
            response.success = False
            response.message = f'only {len(self.buffer)} triplets buffered (need 10)'
        else:
            n = self.request_training()
            response.success = n > 0
            response.message = f'training on {n} triplets' if n else 'a training is running'
        return response

    def on_save(self, request, response):
        """``snet/save``: checkpoint now."""
        response.success, response.message = self.save()
        return response

    def on_reset(self, request, response):
        """``snet/reset``: forget the buffer, the model and the checkpoint."""
        if self.mode == 'online':
            with self.lock:
                self._pending = []
            # replies to updates already sent arrive before this one (one pipe, in order), so
            # clearing the model after it leaves no stale online model behind
            try:
                self.worker.call('reset', timeout=30.0)
            except WorkerError as err:
                self.get_logger().error(f'cannot reset the online model: {err}')
        with self.lock:
            self._generation += 1
            self.buffer.clear()
            self._pending = []
            self.model = self.level = self.retina_shape = None
            self._online_shape = None
            self.max_n_actions = 0
            self.counts['n_since_training'] = 0
        if self.model_path and os.path.exists(self.model_path):
            os.remove(self.model_path)
        response.success, response.message = True, 'buffer, model and checkpoint cleared'
        return response

    # -- status -----------------------------------------------------------------------------------

    def status(self):
        """Counters and the last training's figures as a dict."""
        p50, p99 = _percentiles(np.array(self.latency_s) * 1e3)
        with self.lock:
            model = self.model
            out = dict(self.counts)
            out.update(mode=self.mode, n_buffer=len(self.buffer),
                       buffer_size=self.buffer.maxlen, training=self._training,
                       resumed=self.resumed,
                       model_actions=None if model is None else model.n_actions_,
                       level=self.level, last_training=self.last_training,
                       handle_ms_p50=p50, handle_ms_p99=p99, worker_pid=self.worker.pid)
            if self.mode == 'online':
                u50, u99 = _percentiles(list(self.update_ms))
                ms = np.array(self.update_ms)
                per = ms / np.maximum(np.array(self.update_batch), 1) if ms.size else ms
                t50, t99 = _percentiles(list(per))
                r50, r99 = _percentiles(list(self.refine_ms))
                out.update(refine_ms_p50=r50, refine_ms_p99=r99, online=dict(self.online_info),
                           pending=len(self._pending),
                           n_buffer=min(self.online_info.get('n_seen', 0),
                                        self.buffer.maxlen),
                           update_ms_p50=u50, update_ms_p99=u99,
                           update_ms_per_triplet_p50=t50, update_ms_per_triplet_p99=t99,
                           mean_update_batch=float(np.mean(self.update_batch))
                           if self.update_batch else 0.0)
        return out

    def publish_status(self):
        """Publish :meth:`status` as JSON on ``snet/status``."""
        self.status_pub.publish(String(data=json.dumps(self.status())))

    def destroy_node(self):
        """Stop the worker process (a running fit is abandoned), then destroy the node."""
        self.worker.stop()
        return super().destroy_node()


def _save_on_exit(node):
    ok, message = node.save()
    if ok:
        node.get_logger().info(f'on exit: {message}')


def main(args=None):
    """Run the learner until Ctrl-C; Ctrl-C saves the model."""
    spin_node(LearnerNode, args, on_exit=_save_on_exit)


if __name__ == '__main__':
    main()
