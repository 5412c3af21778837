# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The ``learner`` node: grows an SNet from ``snet/triplets`` and publishes live predictions.

Subscribes

- ``snet/triplets`` (``sensor_msgs/Image``, see :mod:`snet_ros.io.triplet_msg`), reliable.

Publishes (one message of each per triplet, stamped with the triplet's stamp, time of ``i1``)

- ``snet/prediction`` (``sensor_msgs/Image`` 32FC1, retina-sized): the predicted ``i1``.
- ``snet/residual`` (``sensor_msgs/Image`` 32FC1): ``i1 - prediction``.
- ``snet/exafference`` (``geometry_msgs/PointStamped``): ``point.x`` the exafference score
  (:mod:`snet_ros.core.exafference`), ``point.y`` the residual RMSE of the frame, ``point.z`` the
  self-caused level it is divided by; ``header.frame_id`` is the triplet's frame. Only for frames
  the model can score (a model exists and knows the action id).
- ``snet/debug_image`` (``sensor_msgs/Image`` rgb8): ``i1``, prediction and residual side by
  side, upscaled, with the score written on it (:func:`snet_ros.viz.debug.debug_image`); only
  composed while someone subscribes.
- ``snet/rf_map``, ``snet/mf_map`` (``sensor_msgs/Image`` rgb8, transient local, depth 1):
  :func:`snet_ros.viz.maps.rf_map` and the movement fields (over the motion axes of the
  collector's quantiser when ``quantiser_path`` is readable, else in id order), after each
  training and when a model was loaded.
- ``snet/status`` (``std_msgs/String``, JSON): counters and the last training's RMSEs against
  the identity and patch-mean predictors, every ``status_period_s`` and after each training.
- ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, every second): status ``learner``
  (:mod:`._diagnostics`).

Services (``std_srvs/Trigger``)

- ``snet/train``: train now on the buffer (batch mode only).
- ``snet/save``: write the model to ``model_path``.
- ``snet/reset``: forget the buffer and the model, delete the checkpoint (a training in progress
  is discarded).

Parameters: :data:`PARAMS` (``ros2 param describe /learner <name>``). ``mode`` picks the
trainer, :mod:`._batch_trainer` or :mod:`._online_trainer`; both run their fits in the model
worker process (:mod:`._fit_worker`), so this node's executor thread only decodes, predicts and
publishes. Ctrl-C saves the model.
"""

from collections import deque
import json
import os
import sys
import threading
import time

from geometry_msgs.msg import PointStamped
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from ..core.exafference import ExafferenceScorer
from ..io.images import image_fields
from ..io.triplet_msg import TripletMsgError, decode
from ..viz.debug import debug_image
from ..viz.maps import rf_map
from ._batch_trainer import BatchTrainer
from ._diagnostics import ERROR, WARN, DiagnosticsPublisher, worst
from ._files import resolve_path
from ._fit_worker import WorkerClient
from ._mf_layout import QuantiserLayout
from ._online_trainer import OnlineTrainer
from ._params import SEED_MAX, Param, count, declare, in_range, one_of, seconds
from ._spin import spin_node

__all__ = ['LearnerNode', 'PARAMS', 'main']


def _forms(value):
    from ..core.selection import FORMS
    words = str(value).split()
    bad = [w for w in words if w not in FORMS]
    return None if words and not bad else f'must be words out of {FORMS}, got {value!r}'


def _forgetting(value):
    return None if 0.0 < value <= 1.0 else f'must be in (0, 1], got {value!r}'


PARAMS = (
    Param('mode', 'batch', 'batch: retrain SNet every train_every triplets; online: update an '
          'OnlineSNet from every triplet', one_of('batch', 'online')),
    Param('model_path', '', "checkpoint file (atomic npz), resumed at start; '': "
          "$ROS_HOME/snet_ros/snet_model.npz; 'none': no checkpoints"),
    Param('quantiser_path', '', "the collector's quantiser file, read to lay snet/mf_map out "
          "over the motion axes; '': $ROS_HOME/snet_ros/quantiser.npz; 'none': id order"),
    Param('buffer_size', 5000, 'most triplets kept for training (oldest dropped); online: the '
          'replay buffer', count(1_000_000)),
    Param('train_every', 200, 'batch: retrain after this many new triplets', count(1_000_000),
          static=False),
    Param('min_triplets', 100, 'batch: no automatic training below this many buffered triplets',
          count(1_000_000), static=False),
    Param('n_sensors', 9, 'receptive fields of the SNet', count(4096), static=False),
    Param('n_motors', 9, 'movement fields of the SNet', count(4096), static=False),
    Param('forms', 'paper residual local', 'batch: forward-model forms fitted at each training; '
          'the one with the lowest validation RMSE is kept (snet_ros.core.selection)',
          _forms, static=False),
    Param('n_actions_min', 0, 'size the model for at least this many action ids',
          count(65536, lo=0), static=False),
    Param('max_iter', 200, 'batch: SNet outer iterations per training', count(100_000),
          static=False),
    Param('patience', 10, 'batch: SNet early-stopping patience', count(100_000), static=False),
    Param('plateau_tol', 5e-5, 'batch: plateau stopping tolerance (SNet); 0.0: patience only',
          in_range(0.0, 1.0), static=False),
    Param('time_budget_s', 60.0, 'batch: wall-time cap of one training, seconds', seconds(86400.0),
          static=False),
    Param('val_fraction', 0.2, 'batch: share of the buffer held out (time blocks) to stop '
          'early and choose the form',
          in_range(0.0, 0.5), static=False),
    Param('seed', 0, 'seed of the SNet initialisation and the validation split',
          count(SEED_MAX, lo=0), static=False),
    Param('forgetting', 0.999, 'online: forgetting factor per triplet, in (0, 1] (1 / (1 - f) '
          'triplets of memory)', _forgetting),
    Param('online_warmup', 200, 'online: buffered triplets before the model is updated (and, '
          'from scratch, used)', count(1_000_000)),
    Param('online_s_every', 50, 'online: triplets between receptive-field (S) steps',
          count(1_000_000)),
    Param('online_s_steps', 10, 'online: L-BFGS-B iterations per S step', count(10_000)),
    Param('online_refine_every', 0, 'online: triplets between idle-time refine rounds (joint '
          'steps on the buffer in the worker; 0: none)', count(1_000_000, lo=0), static=False),
    Param('max_pending', 200, 'online: most triplets waiting for the worker (oldest dropped)',
          count(1_000_000)),
    Param('checkpoint_every', 200, 'online: checkpoint after this many updated triplets',
          count(1_000_000), static=False),
    Param('exafference_alpha', 0.05, 'update rate of the self-caused residual level',
          in_range(0.0, 1.0), static=False),
    Param('exafference_threshold', 3.0, 'frames scoring above this do not update the level',
          in_range(0.0, 1e6, above=True), static=False),
    Param('map_scale', 16, 'pixels per retina pixel in snet/rf_map', count(64)),
    Param('status_period_s', 2.0, 'period of snet/status', seconds()),
)


_TRAINERS = {'batch': BatchTrainer, 'online': OnlineTrainer}


def _float_image(header, values, shape):
    return Image(header=header, **image_fields(np.asarray(values).reshape(shape), '32FC1'))


def _rgb_image(header, rgb):
    return Image(header=header, **image_fields(np.asarray(rgb, dtype=np.uint8), 'rgb8'))


class LearnerNode(Node):
    """Predicts every triplet with the current model; a trainer grows the model."""

    def __init__(self, **kwargs):
        super().__init__('learner', **kwargs)
        p = declare(self, PARAMS)
        self.mode = p['mode']
        self.model_path = resolve_path(p['model_path'], 'snet_model.npz')
        self.layout = QuantiserLayout(resolve_path(p['quantiser_path'], 'quantiser.npz'))
        self.lock = threading.Lock()
        self.model = None
        self.scorer = ExafferenceScorer(p['exafference_alpha'], p['exafference_threshold'])
        self.retina_shape = None
        self.max_n_actions = 0
        self.generation = 0         # bumped by snet/reset and each new level: stale work dropped
        self.resumed = False
        self.counts = {'n_received': 0, 'n_malformed': 0, 'n_shape_mismatch': 0,
                       'n_predicted': 0, 'n_scored': 0, 'n_unscored': 0,
                       'n_unknown_actions': 0, 'n_trainings': 0, 'n_train_failures': 0,
                       'n_since_training': 0, 'n_worker_restarts': 0, 'n_debug_images': 0}
        self.latency_s = deque(maxlen=2000)
        self._worker_dead = False

        # One message per triplet, kept as deep as the collector's snet/triplets publisher: a
        # subscriber that lags a burst of triplets (a bag played fast, a slow link to a ground
        # station) still gets every prediction instead of the last few.
        per_triplet = QoSProfile(depth=100)
        self.pred_pub = self.create_publisher(Image, 'snet/prediction', per_triplet)
        self.res_pub = self.create_publisher(Image, 'snet/residual', per_triplet)
        self.exa_pub = self.create_publisher(PointStamped, 'snet/exafference', per_triplet)
        self.debug_pub = self.create_publisher(Image, 'snet/debug_image', QoSProfile(depth=2))
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.rf_pub = self.create_publisher(Image, 'snet/rf_map', latched)
        self.mf_pub = self.create_publisher(Image, 'snet/mf_map', latched)
        self.status_pub = self.create_publisher(String, 'snet/status', QoSProfile(depth=10))
        self.create_subscription(Image, 'snet/triplets', self.on_triplet, QoSProfile(depth=1000))
        self.create_service(Trigger, 'snet/train', self.on_train)
        self.create_service(Trigger, 'snet/save', self.on_save)
        self.create_service(Trigger, 'snet/reset', self.on_reset)
        self.create_timer(p['status_period_s'], self.on_status_timer)
        self.diagnostics = DiagnosticsPublisher(self, lambda: dict(self.counts), self.assess)
        self.worker = WorkerClient(self._on_worker_reply)
        self.trainer = _TRAINERS[self.mode](self, p['buffer_size'])
        self.trainer.start()
        self.get_logger().info(
            f'learner ({self.mode}, worker pid {self.worker.pid}): buffer {p["buffer_size"]}'
            + (f', retrain every {p["train_every"]} triplets' if self.mode == 'batch' else
               f', forgetting {p["forgetting"]}')
            + f', checkpoint {self.model_path or "off"}'
            + (f' (resumed, {self.model.n_actions_} actions)' if self.resumed else ''))

    def param(self, name):
        """Return the current value of a parameter (dynamic ones may change at run time)."""
        return self.get_parameter(name).value

    # -- the model, shared with the trainer -------------------------------------------------------

    def snapshot(self):
        """``(model, level, generation)`` under the lock."""
        with self.lock:
            return self.model, self.scorer.level_, self.generation

    def install_model(self, model, level=None, generation=None, keep_level=False,
                      resumed=None):
        """Swap in ``model`` (a fitted SNet); return False when ``generation`` is stale.

        ``level`` restarts the exafference level (and bumps the generation, so level updates
        from frames predicted before are dropped); with ``keep_level`` it only sets a level
        where there is none. The maps are drawn for a new level or a first model.
        """
        with self.lock:
            if generation is not None and generation != self.generation:
                return False
            first = self.model is None
            self.model = model
            if self.retina_shape is None and model.retina_shape_ is not None:
                self.retina_shape = tuple(int(v) for v in model.retina_shape_)
            self.max_n_actions = max(self.max_n_actions, int(model.n_actions_))
            if level is not None and not (keep_level and self.scorer.level_ is not None):
                self.scorer.set_level(level)
                if not keep_level:
                    self.generation += 1
            if resumed is not None:
                self.resumed = resumed
        if first or not keep_level:
            self.publish_maps(model)
        return True

    # -- triplets ---------------------------------------------------------------------------------

    def on_triplet(self, msg):
        """Predict, publish prediction, residual, score (and debug image), train (never raises)."""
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
            self.max_n_actions = max(self.max_n_actions, trip.n_actions, trip.action + 1)
            model, generation = self.model, self.generation
        try:
            self._predict_and_publish(msg.header, trip, model, generation)
        except Exception as err:  # noqa: BLE001 -- one bad frame must not stop the node
            self.get_logger().error(f'prediction failed: {err!r}', throttle_duration_sec=5.0)
        self.latency_s.append(time.perf_counter() - tic)
        self.trainer.on_triplet(trip)

    def _predict_and_publish(self, header, trip, model, generation):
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
        result = None
        if scored:
            with self.lock:
                self.scorer.configure(self.param('exafference_alpha'),
                                      self.param('exafference_threshold'))
                # a frame predicted before a new level (or a reset) must not move it
                result = self.scorer.score(residual, update=self.generation == generation)
            out = PointStamped(header=header)
            out.point.x, out.point.y, out.point.z = result.score, result.rmse, result.level
            self.exa_pub.publish(out)
            self.counts['n_scored'] += 1
        if self.debug_pub.get_subscription_count() > 0:     # costs nothing without a viewer
            rgb = debug_image(trip.i1, pred, residual, trip.retina_shape,
                              *(result[:3] if result is not None else ()))
            self.debug_pub.publish(_rgb_image(header, rgb))
            self.counts['n_debug_images'] += 1

    # -- the worker -------------------------------------------------------------------------------

    def _on_worker_reply(self, reply):
        """Reader thread: hand the reply to the trainer; note a dead worker."""
        if reply.get('op') == 'exited':
            self.get_logger().error(f"{reply['error']}; restarting it")
            with self.lock:
                self._worker_dead = True
        self.trainer.on_reply(reply)

    def on_status_timer(self):
        """Publish the status; restart a dead worker (from the executor thread)."""
        if self._worker_dead and not self.worker.alive():
            self._worker_dead = False
            self.counts['n_worker_restarts'] += 1
            self.worker.stop()
            self.worker = WorkerClient(self._on_worker_reply)
            self.trainer.start(restart=True)
        self.publish_status()

    # -- maps, services ---------------------------------------------------------------------------

    def publish_maps(self, model=None):
        """Publish ``snet/rf_map`` and ``snet/mf_map`` of ``model`` (default: the current one)."""
        model = self.model if model is None else model
        if model is None:
            return
        try:
            hdr = Header(stamp=self.get_clock().now().to_msg(), frame_id='snet')
            self.rf_pub.publish(_rgb_image(hdr, rf_map(model.S_, model.retina_shape_,
                                                       scale=self.param('map_scale'))))
            self.mf_pub.publish(_rgb_image(hdr, self.layout.mf_map(model.M_)))
        except Exception as err:  # noqa: BLE001 -- maps are a by-product
            self.get_logger().error(f'cannot draw the maps: {err!r}')

    def save(self):
        """Checkpoint the current model to ``model_path``; return ``(ok, message)``."""
        return self.trainer.save()

    def on_train(self, request, response):
        """``snet/train``: start a training now (batch mode)."""
        response.success, response.message = self.trainer.train()
        return response

    def on_save(self, request, response):
        """``snet/save``: checkpoint now."""
        response.success, response.message = self.save()
        return response

    def on_reset(self, request, response):
        """``snet/reset``: forget the buffer, the model and the checkpoint."""
        self.trainer.reset()
        with self.lock:
            self.generation += 1
            self.model = self.retina_shape = None
            self.scorer.set_level(None)
            self.max_n_actions = 0
            self.counts['n_since_training'] = 0
        if self.model_path and os.path.exists(self.model_path):
            os.remove(self.model_path)
        response.success, response.message = True, 'buffer, model and checkpoint cleared'
        return response

    # -- status -----------------------------------------------------------------------------------

    def status(self):
        """Counters, the trainer's figures and the last training's as a dict."""
        ms = np.array(self.latency_s, dtype=np.float64) * 1e3 if self.latency_s else np.zeros(1)
        with self.lock:
            model = self.model
            out = dict(self.counts)
            out.update(mode=self.mode, resumed=self.resumed,
                       model_actions=None if model is None else model.n_actions_,
                       level=self.scorer.level_, last_training=None,
                       handle_ms_p50=float(np.percentile(ms, 50)),
                       handle_ms_p99=float(np.percentile(ms, 99)), worker_pid=self.worker.pid,
                       model_path=self.model_path)
        out.update(self.trainer.status())
        return out

    def publish_status(self):
        """Publish :meth:`status` as JSON on ``snet/status``."""
        self.status_pub.publish(String(data=json.dumps(self.status())))

    def assess(self, counts, recent):
        """``/diagnostics``: level, message and key figures from the counters."""
        findings = []
        if self._worker_dead:
            findings.append((ERROR, 'the model worker died; restarting it'))
        for key, text in (('n_train_failures', 'trainings failed'),
                          ('n_update_failures', 'online updates failed')):
            if recent.get(key, 0) > 0:
                findings.append((ERROR, f'{recent[key]} {text}'))
        for key, text in (('n_worker_restarts', 'model worker restarts'),
                          ('n_malformed', 'malformed triplets dropped'),
                          ('n_shape_mismatch', 'triplets of another retina dropped'),
                          ('n_dropped_pending', 'triplets dropped: the worker falls behind')):
            if recent.get(key, 0) > 0:
                findings.append((WARN, f'{recent[key]} {text}'))
        status = self.status()
        if status['model_actions'] is None:
            idle = (f"no model yet ({status['n_buffer']} triplets buffered)"
                    if counts['n_received'] else 'waiting for snet/triplets')
        else:
            idle = f"predicting with a model of {status['model_actions']} actions"
        level, message = worst(findings, idle)
        last = status.get('last_training') or {}
        values = {k: status.get(k) for k in (
            'mode', 'n_received', 'n_predicted', 'n_scored', 'n_unknown_actions', 'n_malformed',
            'n_shape_mismatch', 'n_trainings', 'n_train_failures', 'n_worker_restarts',
            'n_updated', 'n_update_failures', 'n_dropped_pending', 'n_buffer', 'model_actions',
            'level', 'handle_ms_p50', 'worker_pid', 'model_path') if k in status}
        for k in ('rmse', 'identity_rmse', 'patch_mean_rmse'):
            if k in last:
                values[f'last_{k}'] = last[k]
        return level, message, values

    def destroy_node(self):
        """Stop the worker process (a running fit is abandoned), then destroy the node."""
        self.worker.stop()
        return super().destroy_node()


def _save_on_exit(node):
    ok, message = node.save()
    return f'on exit: {message}' if ok else None


def main(args=None):
    """Run the learner until Ctrl-C; Ctrl-C saves the model."""
    return spin_node(LearnerNode, args, on_exit=_save_on_exit, name='learner')


if __name__ == '__main__':
    sys.exit(main())
