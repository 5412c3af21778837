"""The ``learner`` node: grows an SNet from ``snet/triplets`` and publishes live predictions.

Subscribes

- ``snet/triplets`` (``sensor_msgs/Image``, see :mod:`snet_ros.nodes.triplet_msg`), reliable.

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

Services (``std_srvs/Trigger``): ``snet/train`` (train now on the buffer), ``snet/save`` (write
the model to ``model_path``), ``snet/reset`` (forget the buffer and the model, delete the
checkpoint; a training in progress is discarded).

Exafference score
-----------------
For a frame with residual ``r = i1 - i1'`` (``Ns`` pixels) the score is
``s = rmse(r) / L`` with ``rmse(r) = sqrt(mean(r**2))`` and ``L`` a running estimate of the
residual RMSE of *self-caused* frames: ``L`` starts at the validation RMSE of the last training,
and each frame with ``s < exafference_threshold`` updates ``L <- (1 - a) L + a rmse(r)`` with
``a = exafference_alpha``. Frames above the threshold (probably something else moving) do not
update it. So ``s`` is about 1 for frames the robot's own movement explains and large when
something the movement does not explain changed the image.

Training
--------
The buffer is a ``deque(maxlen=buffer_size)``: memory stays flat however long the input runs.
Every ``train_every`` new triplets (once the buffer holds ``min_triplets``), or on
``snet/train``, a background thread fits a new :class:`~snet_ros.core.model.SNet` on a snapshot
of the buffer (``val_fraction`` held out for early stopping and the reported RMSEs) while
predictions keep flowing with the current model; the new model is swapped in under a lock and
checkpointed atomically to ``model_path`` (a crash leaves the previous file intact). At start
the node resumes from ``model_path`` when it exists. Ctrl-C saves the model.

Action ids the model has not seen (``action >= n_actions_`` of the current model, e.g. new bin
combinations from the collector) get the identity prediction and no score; they are counted in
``n_unknown_actions`` and included in the next training.
"""

import json
import os
import sys
import threading
import time
import warnings
from collections import deque

import numpy as np
import rclpy
from geometry_msgs.msg import PointStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from ..core.errors import ConvergenceWarning, ModelFileError
from ..core.model import SNet
from ..viz.maps import mf_map, rf_map
from ._params import Param, declare, in_range, non_negative, positive
from .triplet_msg import TripletMsgError, decode

__all__ = ['LearnerNode', 'PARAMS', 'main']

PARAMS = (
    Param('model_path', 'snet_model.npz', "checkpoint file (atomic npz), resumed at start; '' "
          'disables checkpoints'),
    Param('buffer_size', 5000, 'most triplets kept for training (oldest dropped)', positive),
    Param('train_every', 200, 'retrain after this many new triplets', positive, static=False),
    Param('min_triplets', 100, 'no automatic training below this many buffered triplets',
          positive, static=False),
    Param('n_sensors', 9, 'receptive fields of the SNet', positive, static=False),
    Param('n_motors', 9, 'movement fields of the SNet', positive, static=False),
    Param('n_actions_min', 0, 'size the model for at least this many action ids',
          non_negative, static=False),
    Param('max_iter', 200, 'SNet outer iterations per training', positive, static=False),
    Param('patience', 10, 'SNet early-stopping patience', positive, static=False),
    Param('time_budget_s', 60.0, 'wall-time cap of one training, seconds', positive,
          static=False),
    Param('val_fraction', 0.2, 'share of the buffer held out for early stopping',
          in_range(0.0, 0.5), static=False),
    Param('seed', 0, 'seed of the SNet initialisation and the validation split',
          non_negative, static=False),
    Param('exafference_alpha', 0.05, 'update rate of the self-caused residual level',
          in_range(0.0, 1.0), static=False),
    Param('exafference_threshold', 3.0, 'frames scoring above this do not update the level',
          positive, static=False),
    Param('map_scale', 16, 'pixels per retina pixel in snet/rf_map', positive),
    Param('status_period_s', 2.0, 'period of snet/status', positive),
)


def _float_image(header, values, shape):
    arr = np.asarray(values, dtype='<f4').reshape(shape)
    return Image(header=header, height=shape[0], width=shape[1], encoding='32FC1',
                 is_bigendian=0, step=4 * shape[1], data=arr.tobytes())


def _rgb_image(header, rgb):
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    return Image(header=header, height=rgb.shape[0], width=rgb.shape[1], encoding='rgb8',
                 is_bigendian=0, step=3 * rgb.shape[1], data=rgb.tobytes())


def _rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


class LearnerNode(Node):
    """Buffers triplets, retrains SNet in the background and predicts every triplet."""

    def __init__(self, **kwargs):
        super().__init__('learner', **kwargs)
        p = declare(self, PARAMS)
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
                       'n_since_training': 0}
        self.last_training = None
        self.resumed = False
        self.latency_s = deque(maxlen=2000)
        self._generation = 0
        self._training = False
        self._job = None
        self._wake = threading.Event()
        self._stop = threading.Event()

        self.pred_pub = self.create_publisher(Image, 'snet/prediction', QoSProfile(depth=10))
        self.res_pub = self.create_publisher(Image, 'snet/residual', QoSProfile(depth=10))
        self.exa_pub = self.create_publisher(PointStamped, 'snet/exafference',
                                             QoSProfile(depth=50))
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.rf_pub = self.create_publisher(Image, 'snet/rf_map', latched)
        self.mf_pub = self.create_publisher(Image, 'snet/mf_map', latched)
        self.status_pub = self.create_publisher(String, 'snet/status', QoSProfile(depth=10))
        self.create_subscription(Image, 'snet/triplets', self.on_triplet, QoSProfile(depth=100))
        self.create_service(Trigger, 'snet/train', self.on_train)
        self.create_service(Trigger, 'snet/save', self.on_save)
        self.create_service(Trigger, 'snet/reset', self.on_reset)
        self.create_timer(p['status_period_s'], self.publish_status)
        self._resume()
        # The fit holds the GIL between numpy calls; a short switch interval hands it back to
        # the executor thread quickly, so predictions are not held up by a training.
        sys.setswitchinterval(0.0005)
        self.trainer = threading.Thread(target=self._train_loop, name='snet-train', daemon=True)
        self.trainer.start()
        self.get_logger().info(
            f'learner: buffer {p["buffer_size"]}, retrain every {p["train_every"]} triplets, '
            f'checkpoint {self.model_path or "off"}'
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
        """Checkpoint the current model to ``model_path``; return a message."""
        with self.lock:
            model, level = self.model, self.level
        if model is None:
            return False, 'no model yet'
        if not self.model_path:
            return False, 'model_path is empty: checkpoints are off'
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
            self.buffer.append((trip.i0.astype(np.float32), trip.i1.astype(np.float32),
                                trip.action))
            self.max_n_actions = max(self.max_n_actions, trip.n_actions, trip.action + 1)
            self.counts['n_since_training'] += 1
            model, level = self.model, self.level
        try:
            self._predict_and_publish(msg.header, trip, model, level)
        except Exception as err:  # noqa: BLE001 -- one bad frame must not stop the node
            self.get_logger().error(f'prediction failed: {err!r}', throttle_duration_sec=5.0)
        self.latency_s.append(time.perf_counter() - tic)
        if (self.counts['n_since_training'] >= self.param('train_every')
                and len(self.buffer) >= self.param('min_triplets') and not self._training):
            self.request_training()

    def _predict_and_publish(self, header, trip, model, level):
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
                if self.model is model:
                    self.level = (1 - alpha) * level + alpha * err
        out = PointStamped(header=header)
        out.point.x, out.point.y, out.point.z = score, err, level
        self.exa_pub.publish(out)
        self.counts['n_scored'] += 1

    # -- training ---------------------------------------------------------------------------------

    def _train_loop(self):
        while not self._stop.is_set():
            if not self._wake.wait(0.2):
                continue
            self._wake.clear()
            if self._stop.is_set():
                break
            with self.lock:
                job, self._job = self._job, None
            if job is None:
                continue
            try:
                self.train_once(job)
            except Exception as err:  # noqa: BLE001 -- a failed fit keeps the old model
                self.counts['n_train_failures'] += 1
                self.get_logger().error(f'training failed: {err!r}')
            finally:
                self._training = False

    def request_training(self):
        """Snapshot the buffer and wake the training thread; return its size (0: busy).

        The snapshot is taken here, in the caller's thread, so a training triggered by the
        ``train_every``-th triplet sees exactly the triplets received so far.
        """
        with self.lock:
            if self._training:
                return 0
            self._training = True
            self._job = (list(self.buffer), self.retina_shape,
                         max(self.max_n_actions, int(self.param('n_actions_min'))),
                         self._generation)
            self.counts['n_since_training'] = 0
            n = len(self._job[0])
        self._wake.set()
        return n

    def train_once(self, job):
        """Fit a new SNet on a buffer snapshot, swap it in and checkpoint it."""
        data, shape, n_actions, generation = job
        if len(data) < 2:
            return
        I0 = np.stack([d[0] for d in data]).astype(np.float64)
        I1 = np.stack([d[1] for d in data]).astype(np.float64)
        actions = np.array([d[2] for d in data], dtype=np.int64)
        n_actions = max(n_actions, int(actions.max()) + 1)
        rng = np.random.default_rng(self.param('seed'))
        order = rng.permutation(len(data))
        n_val = int(round(self.param('val_fraction') * len(data)))
        val, train = order[:n_val], order[n_val:]
        validation = (I0[val], I1[val], actions[val]) if n_val >= 5 else None
        model = SNet(self.param('n_sensors'), self.param('n_motors'), n_actions=n_actions,
                     retina_shape=shape, max_iter=self.param('max_iter'),
                     patience=self.param('patience'), random_state=self.param('seed'),
                     time_budget_s=self.param('time_budget_s'))
        self.get_logger().info(f'training on {len(train)} triplets ({n_val} held out), '
                               f'{n_actions} actions')
        tic = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            model.fit(I0[train], I1[train], actions[train], validation=validation)
        duration = time.perf_counter() - tic
        ev = val if validation is not None else train
        snet_rmse = _rmse(model.predict(I0[ev], actions[ev]), I1[ev])
        summary = {'n_triplets': len(data), 'n_actions': n_actions, 'n_iter': model.n_iter_,
                   'duration_s': round(duration, 3), 'rmse': snet_rmse,
                   'identity_rmse': _rmse(I0[ev], I1[ev]),
                   'patch_mean_rmse': _rmse(I0[ev].mean(axis=1, keepdims=True), I1[ev]),
                   'on': 'validation' if validation is not None else 'training'}
        with self.lock:
            if generation != self._generation:
                self.get_logger().info('discarding a training started before snet/reset')
                return
            self.model, self.level = model, snet_rmse
            self.counts['n_trainings'] += 1
            self.last_training = summary
        self.get_logger().info(
            f'trained in {duration:.1f} s ({model.n_iter_} iterations): RMSE {snet_rmse:.4f}, '
            f'identity {summary["identity_rmse"]:.4f}, patch mean '
            f'{summary["patch_mean_rmse"]:.4f}')
        self.save()
        self._publish_maps(model)
        self.publish_status()

    def _publish_maps(self, model):
        try:
            hdr = Header(stamp=self.get_clock().now().to_msg(), frame_id='snet')
            self.rf_pub.publish(_rgb_image(hdr, rf_map(model.S_, model.retina_shape_,
                                                       scale=self.param('map_scale'))))
            self.mf_pub.publish(_rgb_image(hdr, mf_map(model.M_, grid_shape=None)))
        except Exception as err:  # noqa: BLE001 -- maps are a by-product
            self.get_logger().error(f'cannot draw the maps: {err!r}')

    # -- services ---------------------------------------------------------------------------------

    def on_train(self, request, response):
        """``snet/train``: start a training now."""
        if self._training:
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
        with self.lock:
            self._generation += 1
            self.buffer.clear()
            self.model = self.level = self.retina_shape = None
            self.max_n_actions = 0
            self.counts['n_since_training'] = 0
        if self.model_path and os.path.exists(self.model_path):
            os.remove(self.model_path)
        response.success, response.message = True, 'buffer, model and checkpoint cleared'
        return response

    # -- status -----------------------------------------------------------------------------------

    def status(self):
        """Counters and the last training's figures as a dict."""
        lat = np.array(self.latency_s) * 1e3 if self.latency_s else np.zeros(1)
        with self.lock:
            model = self.model
            out = dict(self.counts)
            out.update(n_buffer=len(self.buffer), buffer_size=self.buffer.maxlen,
                       training=self._training, resumed=self.resumed,
                       model_actions=None if model is None else model.n_actions_,
                       level=self.level, last_training=self.last_training,
                       handle_ms_p50=float(np.percentile(lat, 50)),
                       handle_ms_p99=float(np.percentile(lat, 99)))
        return out

    def publish_status(self):
        """Publish :meth:`status` as JSON on ``snet/status``."""
        self.status_pub.publish(String(data=json.dumps(self.status())))

    def destroy_node(self):
        """Stop the training thread (a running fit is abandoned), then destroy the node."""
        self._stop.set()
        self._wake.set()
        return super().destroy_node()


def main(args=None):
    """Run the learner until Ctrl-C; Ctrl-C saves the model."""
    rclpy.init(args=args)
    node = None
    try:
        node = LearnerNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            ok, message = node.save()
            if ok:
                node.get_logger().info(f'on exit: {message}')
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
