# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The ``collector`` node: camera + odometry (or MAVLink) to sensorimotor triplets.

Subscribes (names remappable)

- ``camera/image_raw`` (``sensor_msgs/Image``; mono8, 8UC1, mono16, 16UC1, 32FC1, rgb8, bgr8,
  rgba8, bgra8) with ``image_transport: raw``, or ``camera/image_raw/compressed``
  (``sensor_msgs/CompressedImage``, JPEG/PNG) with ``image_transport: compressed``; both with
  sensor-data QoS (best effort, which also receives from reliable publishers).
- ``odom`` (``nav_msgs/Odometry``, ENU as MAVROS / the PX4 bridge publish it), best effort,
  unless ``mavlink_url`` is set: then poses come from that MAVLink stream instead
  (:mod:`snet_ros.io.mavlink`: ATTITUDE yaw, LOCAL_POSITION_NED or
  GLOBAL_POSITION_INT position, NED -> ENU).

Publishes

- ``snet/triplets`` (``sensor_msgs/Image`` 32FC1, reliable, depth 100): one message per
  triplet, encoded as documented in :mod:`snet_ros.io.triplet_msg`.
- ``snet/collector_status`` (``std_msgs/String``, JSON, every ``status_period_s``): counters.
- ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, every second): status ``collector``,
  WARN while images or poses are missing or being dropped, ERROR when every image of the last
  10 s was dropped (:mod:`._diagnostics`).

The triplets come from :class:`snet_ros.io.TripletBuilder` (pairs ``dt_s`` apart, bilinear or
area resize to the retina, per-axis 1-D k-means with ``n_bins`` bins fitted on the first
``warmup`` pairs). The fitted quantiser is saved atomically to ``quantiser_path`` (by default
``$ROS_HOME/snet_ros/quantiser.npz``, where the learner also resumes its model from) and loaded
from there on the next start, so action ids keep their meaning across restarts.

Never crashes on bad input: a malformed image (encoding, size, step), NaN/inf odometry, a gap
longer than ``max_gap_factor * dt_s`` or time going backwards (a looping bag, a sim reset) is
counted, logged (throttled) and dropped or restarts the pairing; time going backwards also
forgets the buffered poses.
"""

import json
import os
import sys
import threading

from nav_msgs.msg import Odometry
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import Header, String

from ..core.errors import ModelFileError
from ..io import MotionQuantiser, TripletBuilder, stamp_to_ns
from ..io.images import ENCODINGS as ENCODINGS_INFO
from ..io.triplet_msg import encode
from ._diagnostics import ERROR, WARN, DiagnosticsPublisher, worst
from ._files import resolve_path
from ._params import SEED_MAX, Param, count, declare, in_range, one_of, seconds
from ._spin import spin_node

__all__ = ['CollectorNode', 'PARAMS', 'main', 'check_image_header']

#: Largest retina (pixels) the collector builds, as replay's ``--retina`` (the 64x64 scale).
MAX_RETINA_PIXELS = 64 * 64

PARAMS = (
    Param('image_transport', 'raw', 'raw: sensor_msgs/Image on camera/image_raw; compressed: '
          'sensor_msgs/CompressedImage on camera/image_raw/compressed',
          one_of('raw', 'compressed')),
    Param('mavlink_url', '', "read poses from this MAVLink stream (e.g. "
          "'udpin:127.0.0.1:14550') instead of the odom topic; '' uses odom"),
    Param('mavlink_time_base', 'receipt', "MAVLink pose times: 'receipt' (time_boot_ms mapped "
          "to this node's clock at the first message) or 'boot' (time_boot_ms + "
          "mavlink_time_offset_s)", one_of('receipt', 'boot')),
    Param('mavlink_time_offset_s', 0.0, "seconds added to time_boot_ms with "
          "mavlink_time_base 'boot'", in_range(-1e10, 1e10)),
    Param('dt_s', 0.5, 'time between the two frames of a triplet, seconds', seconds()),
    Param('tolerance_fraction', 0.02, 'slack for stamp jitter, as a fraction of dt_s',
          in_range(0.0, 0.5)),
    Param('max_gap_factor', 2.0, 'a frame later than this many dt_s restarts the pairing',
          in_range(1.0, 1e6)),
    Param('retina_height', 15, 'retina rows (rows x columns <= 4096)',
          count(4096)),
    Param('retina_width', 15, 'retina columns', count(4096)),
    Param('interpolation', 'area', 'resize of the frame to the retina: area or bilinear',
          one_of('area', 'bilinear')),
    Param('frame', 'body', "frame of (dx, dy): 'body' (heading frame: what a body-fixed camera "
          "sees) or 'world'",
          one_of('world', 'body')),
    Param('n_bins', 4, 'k-means bins per motion axis (dx, dy, dz, dyaw)', count(16)),
    Param('warmup', 100, 'pairs used to fit the quantiser before triplets flow', count(1_000_000)),
    Param('unknown', 'new', "bin combinations unseen in warm-up: 'new' (new action id) or "
          "'ignore' (drop the triplet)", one_of('new', 'ignore')),
    Param('max_pose_gap_s', 0.5, 'poses further apart are not interpolated between', seconds()),
    Param('quantiser_path', '', "save the fitted quantiser here (atomic npz) and load it on "
          "start; '': $ROS_HOME/snet_ros/quantiser.npz; 'none': in memory only"),
    Param('seed', 0, 'seed of the k-means initialisation', count(SEED_MAX, lo=0)),
    Param('camera_frame_id', '', "frame_id of the triplets; '' uses the images' frame_id"),
    Param('status_period_s', 2.0, 'period of snet/collector_status', seconds()),
)

_COUNTERS = ('n_images', 'n_poses', 'n_malformed_images', 'n_bad_images', 'n_bad_poses',
             'n_gaps', 'n_time_backwards', 'n_repeats', 'n_pairs', 'n_no_pose',
             'n_unknown_actions', 'n_new_actions', 'n_triplets', 'n_builder_resets')


def check_image_header(msg):
    """Return an error string when a raw ``Image`` cannot be what it claims, else None.

    O(1): checks the encoding, sizes, step and data length without touching the pixels.
    """
    enc = str(msg.encoding)
    if enc not in ENCODINGS_INFO:
        return f'unsupported encoding {enc!r}'
    base, channels, _ = ENCODINGS_INFO[enc]
    bpp = int(base[1]) * channels
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    if h <= 0 or w <= 0:
        return f'empty {enc} image {w}x{h}'
    if step < w * bpp:
        return f'{enc} image {w}x{h} has step {step} < {w * bpp}'
    if len(msg.data) != step * h:
        return f'{enc} image {w}x{h} (step {step}) has {len(msg.data)} bytes, not {step * h}'
    return None


class CollectorNode(Node):
    """Turns camera and pose streams into triplets on ``snet/triplets``."""

    def __init__(self, **kwargs):
        super().__init__('collector', **kwargs)
        p = self.params = declare(self, PARAMS)
        self.quantiser_path = resolve_path(p['quantiser_path'], 'quantiser.npz')
        self.retina_shape = (p['retina_height'], p['retina_width'])
        n_pixels = self.retina_shape[0] * self.retina_shape[1]
        if n_pixels > MAX_RETINA_PIXELS:
            raise InvalidParameterValueException(
                'retina_width', p['retina_width'],
                f'retina_height x retina_width = {n_pixels} pixels, more than '
                f'{MAX_RETINA_PIXELS} (64x64)')
        self.lock = threading.Lock()
        self.counts = dict.fromkeys(_COUNTERS, 0)
        self._base = {}  # builder counters of builders replaced after a reset
        self._last_image_ns = None
        self._last_pose_ns = None
        self._saved_actions = None
        self._frame_id = p['camera_frame_id'] or 'camera'
        self.builder = self._new_builder(self._load_quantiser())
        self.triplet_pub = self.create_publisher(Image, 'snet/triplets', QoSProfile(depth=100))
        self.status_pub = self.create_publisher(String, 'snet/collector_status',
                                                QoSProfile(depth=10))
        if p['image_transport'] == 'raw':
            self.create_subscription(Image, 'camera/image_raw', self.on_image,
                                     qos_profile_sensor_data)
        else:
            self.create_subscription(CompressedImage, 'camera/image_raw/compressed',
                                     self.on_image, qos_profile_sensor_data)
        self.mavlink = None
        if p['mavlink_url']:
            from ..io.mavlink import MavlinkPoseReader
            self.mavlink = MavlinkPoseReader(
                p['mavlink_url'], self.on_pose,
                lambda: self.get_clock().now().nanoseconds, p['mavlink_time_base'],
                p['mavlink_time_offset_s']).start()
            source = f"MAVLink {p['mavlink_url']}"
        else:
            self.create_subscription(Odometry, 'odom', self.on_pose, qos_profile_sensor_data)
            source = 'odom'
        self.create_timer(p['status_period_s'], self.publish_status)
        self.diagnostics = DiagnosticsPublisher(self, self.stats, self.assess)
        self.get_logger().info(
            f"collector: {p['image_transport']} images + {source} -> snet/triplets, retina "
            f'{self.retina_shape}, dt {p["dt_s"]} s, {p["n_bins"]} bins, '
            + ('quantiser loaded' if self.builder.quantiser_ is not None
               else f"warm-up {p['warmup']} pairs")
            + f", quantiser file {self.quantiser_path or 'off'}")

    # -- set-up ---------------------------------------------------------------------------------

    def _load_quantiser(self):
        path = self.quantiser_path
        if not path or not os.path.exists(path):
            return None
        try:
            quantiser = MotionQuantiser.load(path)
        except (ModelFileError, OSError, ValueError, KeyError) as err:
            self.get_logger().error(f'cannot load the quantiser {path!r} ({err}); warming up '
                                    'afresh')
            return None
        self._saved_actions = quantiser.n_actions_
        return quantiser

    def _new_builder(self, quantiser):
        p = self.params
        return TripletBuilder(
            self.retina_shape, p['dt_s'], p['n_bins'], warmup=p['warmup'], frame=p['frame'],
            tolerance_s=p['tolerance_fraction'] * p['dt_s'],
            max_gap_factor=p['max_gap_factor'], interpolation=p['interpolation'],
            max_pose_gap_s=p['max_pose_gap_s'], unknown=p['unknown'], quantiser=quantiser,
            random_state=p['seed'])

    def _reset_builder(self, why):
        """Restart pairing and forget poses (keeps the quantiser and the counters)."""
        for key, value in self.builder.stats.as_dict().items():
            self._base[key] = self._base.get(key, 0) + value
        self.builder = self._new_builder(self.builder.quantiser_)
        self.counts['n_builder_resets'] += 1
        self._last_image_ns = self._last_pose_ns = None
        self.get_logger().warning(f'{why}: restarting the pairing and the pose track',
                                  throttle_duration_sec=5.0)

    # -- callbacks ------------------------------------------------------------------------------

    def on_image(self, msg):
        """Offer one camera frame to the builder (never raises)."""
        t = stamp_to_ns(msg.header.stamp)
        self.counts['n_images'] += 1
        if isinstance(msg, Image):
            error = check_image_header(msg)
            if error:
                self.counts['n_malformed_images'] += 1
                self.get_logger().warning(f'dropping a malformed image: {error}',
                                          throttle_duration_sec=5.0)
                return
        if not self.params['camera_frame_id'] and msg.header.frame_id:
            self._frame_id = msg.header.frame_id
        with self.lock:
            if self._last_image_ns is not None and t < self._last_image_ns:
                self.counts['n_time_backwards'] += 1
                back = (self._last_image_ns - t) / 1e9
                self._reset_builder(f'image time went back by {back:.3f} s')
            self._last_image_ns = t
            records = self._guard(self.builder.add_image, t, msg)
        self._publish(records)

    def on_pose(self, msg):
        """Offer one Odometry message or MAVLink Pose to the builder (never raises)."""
        t = getattr(msg, 't_ns', None)
        if t is None:
            t = stamp_to_ns(msg.header.stamp)
        self.counts['n_poses'] += 1
        with self.lock:
            if self._last_pose_ns is not None and t < self._last_pose_ns:
                self.counts['n_time_backwards'] += 1
                back = (self._last_pose_ns - t) / 1e9
                self._reset_builder(f'pose time went back by {back:.3f} s')
            self._last_pose_ns = max(t, self._last_pose_ns or t)
            records = self._guard(self.builder.add_pose, msg)
        self._publish(records)

    def _guard(self, fn, *args):
        before = self.builder.stats
        try:
            records = fn(*args)
        except Exception as err:  # noqa: BLE001 -- bad input must never take the node down
            self.get_logger().error(f'{fn.__name__} failed: {err!r}', throttle_duration_sec=5.0)
            return []
        after = self.builder.stats
        for name, what in (('n_bad_images', 'an image that does not decode'),
                           ('n_bad_poses', 'a NaN or infinite pose'),
                           ('n_gaps', f'a gap longer than {self.params["max_gap_factor"]} dt'),
                           ('n_no_pose', 'a pair without poses around its frames')):
            if getattr(after, name) > getattr(before, name):
                self.get_logger().warning(f'dropped {what} ({name} = {getattr(after, name)})',
                                          throttle_duration_sec=5.0)
        return records

    def _publish(self, records):
        if not records:
            return
        q = self.builder.quantiser_
        n_actions = q.n_actions_ if q is not None else 0
        for rec in records:
            header = Header(frame_id=self._frame_id)
            header.stamp.sec, header.stamp.nanosec = divmod(int(rec.t1_ns), 1_000_000_000)
            # The pair's own interval, not the nominal dt_s: after a dropped frame the pairer
            # keeps the next one, up to max_gap_factor * dt_s later (its move spans that long).
            dt_s = (self.params['dt_s'] if rec.t0_ns is None
                    else (int(rec.t1_ns) - int(rec.t0_ns)) / 1e9)
            self.triplet_pub.publish(encode(header, rec.i0, rec.i1, rec.action, rec.motion,
                                            self.retina_shape, n_actions, dt_s))
        self._save_quantiser()

    def _save_quantiser(self):
        path, q = self.quantiser_path, self.builder.quantiser_
        if not path or q is None or q.n_actions_ == self._saved_actions:
            return
        try:
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
            q.save(path)
            self._saved_actions = q.n_actions_
        except OSError as err:
            self.get_logger().error(f'cannot save the quantiser to {path!r}: {err}',
                                    throttle_duration_sec=30.0)

    # -- status ---------------------------------------------------------------------------------

    def stats(self):
        """All counters: node-level ones plus the builders' (summed over resets)."""
        with self.lock:
            built = self.builder.stats.as_dict()
            n_actions = self.builder.n_actions
            warm = self.builder.n_warmup_buffered
        out = dict(self.counts)
        for key, value in built.items():
            if key in ('n_images', 'n_poses'):
                continue
            out[key] = value + self._base.get(key, 0)
        out.update(n_actions=n_actions, warmup_buffered=warm)
        if self.mavlink is not None:
            out['mavlink'] = dict(self.mavlink.counts)
        return out

    def publish_status(self):
        """Publish the counters as JSON on ``snet/collector_status``."""
        self.status_pub.publish(String(data=json.dumps(self.stats())))

    def assess(self, counts, recent):
        """``/diagnostics``: level, message and key figures from the counters."""
        findings = []
        n_images = recent.get('n_images', 0)
        dropped = recent.get('n_malformed_images', 0) + recent.get('n_bad_images', 0)
        if n_images and dropped >= n_images:
            findings.append((ERROR, f'all {n_images} images of the last 10 s were dropped'))
        for key, text in (('n_malformed_images', 'malformed images dropped'),
                          ('n_bad_images', 'images that do not decode dropped'),
                          ('n_bad_poses', 'NaN or infinite poses dropped'),
                          ('n_gaps', 'frame gaps (pairing restarted)'),
                          ('n_no_pose', 'pairs without poses around them (pose gaps)'),
                          ('n_time_backwards', 'jumps back in time (pairing restarted)')):
            if recent.get(key, 0) > 0:
                findings.append((WARN, f'{recent[key]} {text}'))
        for key, what in (('n_images', 'camera images'), ('n_poses', 'poses')):
            if not recent.get(key, 0):
                when = 'in the last 10 s' if counts[key] else 'yet'
                findings.append((WARN, f'no {what} {when}'))
        if counts['n_actions']:
            idle = f"publishing triplets ({counts['n_actions']} actions)"
        else:
            idle = f"warming up the quantiser ({counts['warmup_buffered']} of " \
                   f"{self.params['warmup']} pairs)"
        level, message = worst(findings, idle)
        values = {k: v for k, v in counts.items() if not isinstance(v, dict)}
        values['quantiser_path'] = self.quantiser_path
        return level, message, values

    def destroy_node(self):
        """Stop the MAVLink reader, then destroy the node."""
        if self.mavlink is not None:
            self.mavlink.stop()
        return super().destroy_node()


def main(args=None):
    """Run the collector node until Ctrl-C."""
    return spin_node(CollectorNode, args, name='collector')


if __name__ == '__main__':
    sys.exit(main())
