# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The ``sim`` node: a virtual camera flying over an environment image, looking down or forward.

``camera_mode: down`` (the default) looks straight down at the environment image
(:mod:`snet_ros.sim.world`). ``camera_mode: forward`` renders the same flight as a drone's
forward camera sees it (:mod:`snet_ros.sim.forward_camera`): a pinhole ``forward_hfov_deg``
across, pitched ``forward_pitch_deg`` down, over the environment image as a tiled ground
texture, with a treeline and a cloudy sky at infinity. The flight's ENU pose in metres drives
it, so ``metres_per_pixel`` and the altitudes set the scale: for an AR.Drone-like view use e.g.
``metres_per_pixel: 0.1``, ``altitude_ref: 3.0``, ``z_min: 2.4``, ``z_max: 3.6``,
``max_dz: 0.125``, ``max_step_px: 10.0`` (1 m per move), ``env_size: 1024``.

Publishes (all names remappable)

- ``camera/image_raw`` (``sensor_msgs/Image``, sensor-data QoS): the camera image,
  ``camera_height x camera_width`` in ``encoding``, frame ``camera_frame_id``.
- ``camera/image_raw/compressed`` (``sensor_msgs/CompressedImage``, sensor-data QoS), only with
  ``publish_compressed``: the same frame as PNG.
- ``odom`` (``nav_msgs/Odometry``, reliable, depth 50): REP 103 pose of ``child_frame_id`` in
  ``frame_id`` (metres, yaw in the quaternion), same stamp as the image it goes with, published
  just before it.
- ``camera/camera_info`` (``sensor_msgs/CameraInfo``, reliable, depth 10), forward mode only:
  the pinhole's ``K`` and ``P`` with each frame (same stamp); the pitch is the
  ``forward_pitch_deg`` parameter. With the odometry that is what the geometric oracle
  (:meth:`snet_ros.sim.forward_camera.ForwardGeometry.oracle_warp`) needs.
- ``sim/object`` (``geometry_msgs/PointStamped``, reliable, depth 50): ground truth of the
  external object per frame: ``point.z`` is 1 when it is visible in that frame, else 0;
  ``point.x, point.y`` its top-left corner in camera pixels. A debug topic for tests and the
  demo; the learner never reads it.
- ``sim/environment`` (``std_msgs/String``, JSON, reliable, transient local, depth 1):
  ``{"environment": name, "since_ns": stamp of the first frame in it, "frame": index}``, at start
  and after each change.
- ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, every second): status ``sim``, WARN for
  10 s after an environment switch failed (:mod:`._diagnostics`).

The ``environment`` parameter can change at run time (``ros2 param set /sim environment
dstripes`` or the ``set_parameters`` service; a name that is neither built in nor an existing
image file is refused): the next frame is rendered over the new environment from the same
camera pose, as if the drone had been carried to another place. This is the adaptation scenario
of the online learner.

Frame ``k`` has the stamp ``start + k * time_scale / camera_rate_hz`` seconds, published at
``camera_rate_hz`` of wall time: ``time_scale > 1`` runs the flight faster than real time
(stamps are exact, so pairing downstream is deterministic). The world model (units, frames,
flights, the external object) is documented in :mod:`snet_ros.sim.world`.
"""

import json
import math
import os
import sys

from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import CameraInfo, CompressedImage, Image
from std_msgs.msg import String

from ..io.images import image_fields
from ..sim import ENVIRONMENT_NAMES, get_environment
from ..sim.forward_camera import ForwardCamera, render_flight_frame
from ..sim.world import FLIGHTS, CameraFlight
from ._diagnostics import WARN, DiagnosticsPublisher, worst
from ._params import SEED_MAX, Param, count, declare, in_range, one_of, seconds
from ._spin import spin_node

__all__ = ['SimNode', 'PARAMS', 'main']

ENCODINGS = ('mono8', 'rgb8', 'bgr8', 'mono16', '32FC1')
CAMERA_MODES = ('down', 'forward')


def _environment(value):
    if value in ENVIRONMENT_NAMES or os.path.isfile(os.path.expanduser(value)):
        return None
    return f'must be one of {ENVIRONMENT_NAMES} or an image file, got {value!r}'


PARAMS = (
    Param('environment', 'texture', 'built-in environment (' + ', '.join(ENVIRONMENT_NAMES)
          + ') or an image file path', _environment, static=False),
    Param('env_size', 512, 'side of a built-in environment in pixels', count(8192, lo=32)),
    Param('seed', 0, 'seed of the environment, start point and flight', count(SEED_MAX, lo=0)),
    Param('camera_width', 64, 'camera image width in pixels', count(4096)),
    Param('camera_height', 64, 'camera image height in pixels', count(4096)),
    Param('camera_mode', 'down', 'down (looking straight down) or forward (a pitched pinhole '
          'over a textured ground, a treeline and sky)',
          one_of(*CAMERA_MODES)),
    Param('forward_pitch_deg', 10.0, 'forward mode: downward pitch of the camera, degrees',
          in_range(-80.0, 80.0)),
    Param('forward_hfov_deg', 80.0, 'forward mode: horizontal field of view, degrees',
          in_range(1.0, 170.0)),
    Param('camera_rate_hz', 10.0, 'frames per second of wall time',
          in_range(0.0, 1000.0, above=True)),
    Param('time_scale', 1.0, 'flight seconds per wall second',
          in_range(0.0, 1000.0, above=True)),
    Param('encoding', 'mono8', 'image encoding: ' + ', '.join(ENCODINGS), one_of(*ENCODINGS)),
    Param('publish_compressed', False, 'also publish camera/image_raw/compressed (PNG)'),
    Param('flight', 'random', 'flight protocol: xy (translations), rz (yaw and altitude), '
          'random (continuous)', one_of(*FLIGHTS)),
    Param('move_period_s', 0.5, 'flight seconds per move (between velocity changes)', seconds()),
    Param('max_step_px', 8.0, 'largest x/y move per period, in environment pixels',
          in_range(0.0, 1e4)),
    Param('max_dyaw', 0.3, 'largest yaw change per period, radians', in_range(0.0, math.pi)),
    Param('max_dz', 0.5, 'largest altitude change per period, metres', in_range(0.0, 100.0)),
    Param('n_levels', 4, 'step values per axis for the xy and rz flights', count(64)),
    Param('metres_per_pixel', 0.01, 'size of one environment pixel on the ground, metres',
          in_range(0.0, 100.0, above=True)),
    Param('altitude_ref', 10.0, 'altitude (m) at which zoom = 1; zoom = altitude_ref / z',
          in_range(0.0, 1e4, above=True)),
    Param('z_min', 7.0, 'lowest altitude of the flight, metres', in_range(0.0, 1e4, above=True)),
    Param('z_max', 14.0, 'highest altitude of the flight, metres', in_range(0.0, 1e4, above=True)),
    Param('frame_id', 'odom', 'world frame of the odometry (REP 105)'),
    Param('child_frame_id', 'base_link', 'body frame of the odometry'),
    Param('camera_frame_id', 'camera', 'frame_id of the camera images'),
    Param('object_enabled', False, 'draw the external moving object (exafference tests)'),
    Param('object_start_s', 0.0, 'flight time at which the object schedule starts, seconds',
          in_range(0.0, 1e6)),
    Param('object_on_s', 3.0, 'seconds visible in each on/off cycle', in_range(0.0, 1e6)),
    Param('object_off_s', 3.0, 'seconds hidden in each on/off cycle', in_range(0.0, 1e6)),
    Param('object_size_px', 16, 'side of the object square, camera pixels', count(4096)),
    Param('object_speed_px_s', 20.0, 'object speed over the image, camera pixels per second',
          in_range(0.0, 1e4)),
    Param('object_value', 1.0, 'object intensity in [0, 1]', in_range(0.0, 1.0)),
)


class SimNode(Node):
    """Publishes the simulated camera, odometry and object ground truth."""

    def __init__(self, **kwargs):
        super().__init__('sim', **kwargs)
        p = self.params = declare(self, PARAMS)
        self.flight = CameraFlight(
            p['environment'], p['env_size'], (p['camera_height'], p['camera_width']),
            p['flight'], p['move_period_s'], p['max_step_px'], p['max_dyaw'], p['max_dz'],
            p['n_levels'], p['metres_per_pixel'], p['altitude_ref'], p['z_min'], p['z_max'],
            p['object_enabled'], p['object_start_s'], p['object_on_s'], p['object_off_s'],
            p['object_size_px'], p['object_speed_px_s'], p['object_value'],
            random_state=p['seed'])
        self.camera = self.info_pub = None
        if p['camera_mode'] == 'forward':
            self.camera = ForwardCamera(
                self.flight.env, self.flight.camera_shape, p['forward_hfov_deg'],
                p['forward_pitch_deg'], metres_per_pixel=p['metres_per_pixel'],
                random_state=p['seed'])
            self.info_pub = self.create_publisher(CameraInfo, 'camera/camera_info',
                                                  QoSProfile(depth=10))
        self.image_pub = self.create_publisher(Image, 'camera/image_raw',
                                               qos_profile_sensor_data)
        self.compressed_pub = None
        if p['publish_compressed']:
            self.compressed_pub = self.create_publisher(
                CompressedImage, 'camera/image_raw/compressed', qos_profile_sensor_data)
        self.odom_pub = self.create_publisher(Odometry, 'odom', QoSProfile(depth=50))
        self.object_pub = self.create_publisher(PointStamped, 'sim/object', QoSProfile(depth=50))
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.env_pub = self.create_publisher(String, 'sim/environment', latched)
        self.environment = p['environment']
        self.n_switches = 0
        self.n_switch_errors = 0
        self.frame_count = 0
        self.start_ns = self.get_clock().now().nanoseconds
        self.period_ns = int(round(1e9 * p['time_scale'] / p['camera_rate_hz']))
        self.timer = self.create_timer(1.0 / p['camera_rate_hz'], self.on_timer)
        self.diagnostics = DiagnosticsPublisher(self, self.counters, self.assess)
        self.get_logger().info(
            f"sim: {p['flight']} flight over {p['environment']!r}, {p['camera_mode']} camera "
            f"{p['camera_width']}x{p['camera_height']} {p['encoding']} at "
            f"{p['camera_rate_hz']} Hz, time scale {p['time_scale']}")

    def on_timer(self):
        """Render and publish one frame with its odometry and object ground truth."""
        p = self.params
        k = self.frame_count
        self.frame_count += 1
        stamp_ns = self.start_ns + k * self.period_ns
        if k == 0 or self.get_parameter('environment').value != self.environment:
            self._switch_environment(k, stamp_ns)
        t_s = k * self.period_ns * 1e-9
        if self.camera is None:
            img, st = self.flight.frame(t_s)
        else:
            img, st = render_flight_frame(self.camera, self.flight, t_s)
        stamp = Time(nanoseconds=stamp_ns).to_msg()

        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = p['frame_id']
        odom.child_frame_id = p['child_frame_id']
        x, y, z, yaw = st.enu
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        odom.pose.pose.position.z = z
        odom.pose.pose.orientation.z = math.sin(yaw / 2)
        odom.pose.pose.orientation.w = math.cos(yaw / 2)
        self.odom_pub.publish(odom)

        obj = PointStamped()
        obj.header.stamp = stamp
        obj.header.frame_id = p['camera_frame_id']
        if st.object_visible:
            obj.point.x, obj.point.y = st.object_xy
            obj.point.z = 1.0
        self.object_pub.publish(obj)

        msg = Image(**image_fields(img, p['encoding']))
        msg.header.stamp = stamp
        msg.header.frame_id = p['camera_frame_id']
        self.image_pub.publish(msg)
        if self.info_pub is not None:
            self.info_pub.publish(self._camera_info(msg.header))
        if self.compressed_pub is not None:
            import cv2
            ok, png = cv2.imencode('.png', np.rint(np.clip(img, 0, 1) * 255).astype(np.uint8))
            if ok:
                cmsg = CompressedImage(format='mono8; png compressed', data=png.tobytes())
                cmsg.header = msg.header
                self.compressed_pub.publish(cmsg)

    def _camera_info(self, header):
        cam = self.camera
        info = CameraInfo(height=cam.shape[0], width=cam.shape[1], distortion_model='plumb_bob')
        info.header = header
        info.d = [0.0] * 5
        info.k = [float(v) for v in cam.K.reshape(-1)]
        info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.p = [float(v) for v in np.hstack([cam.K, np.zeros((3, 1))]).reshape(-1)]
        return info

    def _switch_environment(self, k, stamp_ns):
        name = self.get_parameter('environment').value
        if name != self.environment:
            try:
                env = get_environment(os.path.expanduser(name), size=self.params['env_size'],
                                      random_state=self.params['seed'] + 1 + self.n_switches)
            except (ValueError, OSError) as err:
                self.n_switch_errors += 1
                self.get_logger().error(f'cannot switch to environment {name!r}: {err}',
                                        throttle_duration_sec=5.0)
                return
            self.flight.env = env
            if self.camera is not None:
                self.camera.set_ground(env)
            self.n_switches += 1
            self.get_logger().info(f'environment {self.environment!r} -> {name!r} at frame {k}')
            self.environment = name
        self.env_pub.publish(String(data=json.dumps(
            {'environment': name, 'since_ns': stamp_ns, 'frame': k})))

    def counters(self):
        """Frames published, environment switches made and refused."""
        return {'n_frames': self.frame_count, 'n_switches': self.n_switches,
                'n_switch_errors': self.n_switch_errors}

    def assess(self, counts, recent):
        """``/diagnostics``: level, message and key figures."""
        findings = []
        if recent.get('n_switch_errors', 0) > 0:
            wanted = self.get_parameter('environment').value
            findings.append((WARN, f'cannot switch to environment {wanted!r}; still flying over '
                                   f'{self.environment!r}'))
        level, message = worst(findings, f'flying over {self.environment!r}')
        p = self.params
        values = dict(counts, environment=self.environment, flight=p['flight'],
                      camera_mode=p['camera_mode'],
                      camera_rate_hz=p['camera_rate_hz'], time_scale=p['time_scale'],
                      frames_last_10s=recent.get('n_frames', 0))
        return level, message, values


def main(args=None):
    """Run the sim node until Ctrl-C."""
    return spin_node(SimNode, args, name='sim')


if __name__ == '__main__':
    sys.exit(main())
