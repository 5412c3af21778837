# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Write the sample recordings of ``bags/`` from the project's own simulator, deterministically.

Also :func:`write_forward_bag`, a parameterised forward-looking flight (seed, ground texture,
speed, duration, external object) for evaluating models on many different flights.

Run ``python -m snet_ros.tools.make_sample_bags [--out bags] [--seconds 280]``.

The flight
----------
A pre-planned waypoint flight (paper IV-G: a drone following GPS waypoints at about constant
altitude) over :func:`make_terrain`, 1024x1024 px at 0.1 m per px, with a camera looking
straight *down* (the simulator is a flat world seen from above; the paper's AR.Drone camera
looked forward). World frame ENU (REP 103); the terrain's pixel ``(px, py)`` is
``(512 + x / 0.1, 512 - y / 0.1)``. The plan (:func:`flight_plan`, ``default_rng(3)``) is a
chain of straight legs inside ``|x|, |y| <= 35 m``:

* each leg is 4-12 m long, flown at ``CRUISE_MS`` = 2 m/s forward, left, back or right of
  the current heading (a quadrotor needs not face where it goes);
* at the start of 70 % of the legs the heading turns by 20-60 degrees (either way);
* each leg climbs, holds or descends at 0.25 m/s, within 2.4-3.6 m (3 m at the start);
* every change (velocity, climb rate, heading) is a raised-cosine ramp over ``TURN_S`` = 2 s
  centred on the waypoint, so the path, its velocity and the yaw rate are smooth and the
  pose is analytic (:class:`Flight`).

Per 0.5 s the drone moves 1 m (21 % of the 4.8 m wide footprint, about 3 retina pixels of a
15x15 retina) on a leg, turns by up to ~23 degrees and changes altitude by up to 0.125 m.

A frame is the 4.8 m x 3.6 m footprint of a 48x36 camera at z = 3 m (1 terrain px per camera
px), sampled at 2x resolution with :func:`snet_ros.sim.sample_retina` (rotation ``yaw``, zoom
``3 / z``) and area-averaged down to 48x36 mono8.

The recordings
--------------
``ardrone_sim.bag`` (ROS 1, the ardrone_autonomy layout):
    ``/ardrone/front/image_raw`` ``sensor_msgs/Image`` mono8 48x36 at :data:`FPS` and
    ``/ardrone/navdata`` ``ardrone_autonomy/Navdata`` at :data:`NAVDATA_HZ` (``rotZ`` degrees,
    ``altd`` mm, body ``vx, vy, vz`` mm/s, ``tm`` microseconds), definition :data:`NAVDATA_MSG`
    embedded in the bag. No ``/ardrone/odometry``: the replay integrates Navdata.
``sim_flight_mcap/`` (ROS 2, mcap storage):
    ``/camera/image_raw/compressed`` ``sensor_msgs/CompressedImage`` (JPEG, quality 80) at
    :data:`FPS` and ``/odom`` ``nav_msgs/Odometry`` at :data:`ODOM_HZ`.

:data:`FPS` = 4 is the lowest rate at which pairing at ``dt = 0.5 s`` keeps every other frame
with a frame period to spare (the pairer keeps a frame once ``dt - 0.01 s`` has passed).
``ardrone_forward.bag`` (ROS 1, bz2 chunks, the ardrone_autonomy layout with image_transport's
compressed topic), :func:`write_forward_bag`:
    a forward-looking AR.Drone-like flight (paper IV-G). The plan is :func:`flight_plan` with
    ``seed`` :data:`FORWARD_SEED` and :data:`FORWARD_SIDE_P`: legs flown forward 70 % of the
    time, left or right 12.5 % each, back 5 %, so the camera mostly sees the ground expand and
    the view turn, over :func:`make_terrain` (seed ``FORWARD_SEED``) with a treeline and a
    cloudy sky (:class:`snet_ros.sim.forward_camera.ForwardCamera`: 64x36 pixels, 80 degrees
    across, pitched 10 degrees down, 3x3 sub-pixels per pixel). Topics:
    ``/ardrone/front/image_raw/compressed`` ``sensor_msgs/CompressedImage`` (JPEG quality
    :data:`FORWARD_JPEG_QUALITY`) at :data:`FPS`; ``/ardrone/navdata`` as above;
    ``/ardrone/front/camera_info`` ``sensor_msgs/CameraInfo`` (``K``, ``P``; no distortion)
    and ``/tf_static`` ``tf2_msgs/TFMessage`` (``ardrone_base_link`` ->
    ``ardrone_front_cam``, the rotation from the optical frame to the body, i.e. the pitch),
    once each at the start: what the geometric oracle needs besides the poses. With
    ``object=True`` also ``/sim/object`` (``geometry_msgs/PointStamped``, the external object's
    ground truth per frame).

Every message's ``header.stamp`` equals its bag time. The motion streams start before the
first frame and end after the last one, so every pair of frames has poses around it.
"""

import argparse
import math
import os
from pathlib import Path
import shutil
import sys
import tempfile

import cv2
import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from snet_ros.io.recordings.ardrone import NAVDATA_MSG, NAVDATA_TYPE
from snet_ros.sim import get_environment, make_environment, sample_retina
from snet_ros.sim.forward_camera import ForwardCamera
from snet_ros.sim.world import bouncing_square, draw_square

__all__ = ['ARDRONE_BAG', 'FORWARD_BAG', 'Flight', 'MCAP_BAG', 'NAVDATA_MSG', 'NAVDATA_TYPE',
           'flight_plan', 'forward_flight', 'forward_ground', 'forward_object_schedule',
           'forward_typestore', 'main', 'make_terrain', 'navdata_typestore',
           'render_forward_frames', 'render_frames', 'simulate_flight', 'write_ardrone_bag',
           'write_forward_bag', 'write_mcap_bag', 'write_samples']

ARDRONE_BAG = 'ardrone_sim.bag'
MCAP_BAG = 'sim_flight_mcap'
FPS = 4
NAVDATA_HZ = 10
ODOM_HZ = 4
WIDTH, HEIGHT = 48, 36
T0_NS = 1_600_000_000_000_000_000
METRES_PER_PX = 0.1
ENV_PX_PER_CAM_PX = 1.0
ENV_SIZE = 1024
Z_REF = 3.0
OVERSAMPLE = 2
DURATION_S = 280.0
PLAN_S = 600.0
PLAN_SEED = 3
BOX_M = 35.0
LEG_M = (4.0, 12.0)
CRUISE_MS = 2.0
CLIMB_MS = 0.25
ALT_M = (2.4, 3.6)
YAW_TURN_PROB = 0.7
YAW_TURN_DEG = (20.0, 60.0)
TURN_S = 2.0
TERRAIN_WEIGHT = 0.95
TERRAIN_BAND_PX = (1024.0, 64.0)
FORWARD_BAG = 'ardrone_forward.bag'
FORWARD_DURATION_S = 240.0
FORWARD_SEED = 11
FORWARD_SIDE_P = (0.7, 0.125, 0.05, 0.125)
FORWARD_SHAPE = (36, 64)
FORWARD_HFOV_DEG = 80.0
FORWARD_PITCH_DEG = 10.0
FORWARD_OVERSAMPLE = 3
FORWARD_JPEG_QUALITY = 85
FORWARD_CAMERA_FRAME = 'ardrone_front_cam'
FORWARD_OBJECT_PX = 8
FORWARD_OBJECT_SPEED = 10.0
FORWARD_OBJECT_VALUE = 1.0



def _smooth_steps(t, knots, steps, width):
    """Raised-cosine steps and their time integral: ``f(t) = sum_k steps[k] s(u_k)``.

    ``u_k = (t - knots[k]) / width + 1/2`` and ``s(u) = (1 - cos(pi u)) / 2`` on ``[0, 1]``
    (0 before, 1 after), so step ``k`` ramps up smoothly over ``width`` seconds centred on
    ``knots[k]``. Returns ``(f, df/dt, F)`` with ``F(t) = integral of f from 0`` (valid for
    ``knots[k] >= width / 2``), each of shape ``t.shape + steps.shape[1:]``.
    """
    t = np.asarray(t, dtype=np.float64)
    steps = np.asarray(steps, dtype=np.float64)
    u = (t[..., None] - knots) / width + 0.5
    uc = np.clip(u, 0.0, 1.0)
    s = 0.5 * (1 - np.cos(np.pi * uc))
    ds = np.where((u > 0) & (u < 1), 0.5 * np.pi / width * np.sin(np.pi * uc), 0.0)
    big = np.where(u >= 1, u - 0.5, uc / 2 - np.sin(np.pi * uc) / (2 * np.pi))
    big = np.where(u <= 0, 0.0, big) * width
    out = []
    for w in (s, ds, big):
        out.append(np.tensordot(w, steps, axes=([-1], [0])))
    return tuple(out)


class Flight:
    """The planned flight of the module doc, evaluated at arbitrary times in seconds.

    The plan (:func:`flight_plan`) is fixed and does not depend on ``duration_s``, so a
    shorter flight is the start of a longer one.

    Parameters
    ----------
    duration_s : float
        At most :data:`PLAN_S`.
    seed, cruise_ms, side_p
        See :func:`flight_plan`.
    """

    def __init__(self, duration_s, seed=PLAN_SEED, cruise_ms=CRUISE_MS, side_p=None):
        self.duration_s = float(duration_s)
        if not 0 < self.duration_s <= PLAN_S:
            msg = f'Flight (duration_s): must be in (0, {PLAN_S:g}] s, got {duration_s!r}'
            raise ValueError(msg)
        self.plan = flight_plan(seed, cruise_ms, side_p)
        p = self.plan
        self._knots = p['t'][1:]
        self._dv = np.diff(p['v'], axis=0)
        self._dclimb = np.diff(p['climb'])

    def pose(self, t):
        """``(x, y, z, yaw)`` arrays at times ``t`` (s); ENU metres, yaw in rad."""
        t = np.asarray(t, dtype=np.float64)
        p = self.plan
        xy = t[..., None] * p['v'][0] + _smooth_steps(t, self._knots, self._dv, TURN_S)[2]
        z = Z_REF + t * p['climb'][0] + _smooth_steps(t, self._knots, self._dclimb, TURN_S)[2]
        yaw = _smooth_steps(t, self._knots, p['dyaw'][1:], TURN_S)[0]
        return xy[..., 0], xy[..., 1], z, yaw

    def world_velocity(self, t):
        """``(vx, vy, vz, yaw_rate)`` in the world frame (analytic derivatives)."""
        t = np.asarray(t, dtype=np.float64)
        p = self.plan
        v = p['v'][0] + _smooth_steps(t, self._knots, self._dv, TURN_S)[0]
        vz = p['climb'][0] + _smooth_steps(t, self._knots, self._dclimb, TURN_S)[0]
        rate = _smooth_steps(t, self._knots, p['dyaw'][1:], TURN_S)[1]
        return v[..., 0], v[..., 1], vz, rate

    def body_velocity(self, t):
        """``(vx, vy, vz)`` in the body frame (x forward, y left, z up), m/s."""
        vx, vy, vz, _ = self.world_velocity(t)
        yaw = self.pose(t)[3]
        c, s = np.cos(yaw), np.sin(yaw)
        return c * vx + s * vy, -s * vx + c * vy, vz


def flight_plan(seed=PLAN_SEED, cruise_ms=CRUISE_MS, side_p=None):
    """The leg plan of the module doc (deterministic: ``default_rng(seed)``).

    Parameters
    ----------
    seed : int, default=PLAN_SEED
    cruise_ms : float, default=CRUISE_MS
        Speed along the legs, m/s.
    side_p : sequence of 4 float, optional
        Probabilities of flying a leg forward, left, back or right of the heading; default
        uniform (drawn as ``rng.integers(4)``, which the shipped down-looking samples use).

    Returns
    -------
    plan : dict
        ``t`` (n,) start times of the legs in s (``t[0] = 0``), ``v`` (n, 2) world velocity of
        each leg in m/s, ``climb`` (n,) its climb rate in m/s, ``dyaw`` (n,) the heading
        turn centred on each leg's start in rad (``dyaw[0] = 0``: the flight starts at yaw 0),
        ``heading`` (n,) the heading flown on each leg, ``xy`` (n + 1, 2) and ``z`` (n + 1,)
        the nominal waypoints (corners before smoothing).
    """
    if not float(cruise_ms) > 0:
        msg = f'flight_plan (cruise_ms): must be > 0 m/s, got {cruise_ms!r}'
        raise ValueError(msg)
    if side_p is not None:
        side_p = np.asarray(side_p, dtype=np.float64)
        if side_p.shape != (4,) or np.any(side_p < 0) or not np.isclose(side_p.sum(), 1.0):
            msg = f'flight_plan (side_p): expected 4 probabilities summing to 1, got {side_p}'
            raise ValueError(msg)
    rng = np.random.default_rng(seed)
    xy, z, t = [np.zeros(2)], [Z_REF], [0.0]
    heading, v, climb, dyaw, headings = 0.0, [], [], [0.0], []
    while t[-1] < PLAN_S + 10:
        if len(t) > 1:
            turn = 0.0
            if rng.random() < YAW_TURN_PROB:
                turn = math.radians(rng.uniform(*YAW_TURN_DEG)) * rng.choice((-1.0, 1.0))
            heading += turn
            dyaw.append(turn)
        for _ in range(1000):
            pick = rng.integers(4) if side_p is None else rng.choice(4, p=side_p)
            side = math.radians(90.0 * pick)  # forward, left, back, right
            length = rng.uniform(*LEG_M)
            direction = np.array([math.cos(heading + side), math.sin(heading + side)])
            end = xy[-1] + length * direction
            if np.abs(end).max() <= BOX_M:
                break
        rate = CLIMB_MS * rng.choice((-1.0, 0.0, 1.0))
        duration = length / cruise_ms
        # climb at CLIMB_MS, or slower where the leg would leave the altitude band
        rate = (min(max(z[-1] + rate * duration, ALT_M[0]), ALT_M[1]) - z[-1]) / duration
        xy.append(end)
        z.append(z[-1] + rate * duration)
        v.append(cruise_ms * direction)
        climb.append(rate)
        headings.append(heading)
        t.append(t[-1] + duration)
    return {'t': np.array(t[:-1]), 'v': np.array(v), 'climb': np.array(climb),
            'dyaw': np.array(dyaw), 'heading': np.array(headings), 'xy': np.array(xy),
            'z': np.array(z)}


def simulate_flight(duration_s):
    """The :class:`Flight` of the module doc lasting ``duration_s`` seconds."""
    return Flight(duration_s)


def make_terrain(size=ENV_SIZE, random_state=0):
    """The ground under the flight: large soft patches over the simulator's ``texture``.

    ``normalise(TERRAIN_WEIGHT * L + (1 - TERRAIN_WEIGHT) * T)`` where ``T`` is
    ``make_environment('texture', size, random_state)`` standardised and ``L`` is standardised
    Gaussian noise with a 1/f^2 power spectrum between ``1 / TERRAIN_BAND_PX[0]`` and
    ``1 / TERRAIN_BAND_PX[1]`` cycles per px (fields, paths and tree crowns of a park seen from
    a few metres up, drawn from ``default_rng(random_state)``); ``normalise`` maps the min..max
    range to 0..1.

    Returns
    -------
    env : ndarray of float64 of shape (size, size)
    """
    texture = make_environment('texture', size, random_state=random_state)
    rng = np.random.default_rng(random_state)
    fy = np.fft.fftfreq(size)[:, None]
    fx = np.fft.rfftfreq(size)[None, :]
    f = np.hypot(fx, fy)
    f_min, f_max = 1.0 / TERRAIN_BAND_PX[0], 1.0 / TERRAIN_BAND_PX[1]
    amp = np.where((f >= f_min) & (f <= f_max), np.maximum(f, f_min) ** -1.0, 0.0)
    amp *= np.exp(-(f / f_max) ** 4)  # soft upper edge: no ringing
    spec = (rng.standard_normal(f.shape) + 1j * rng.standard_normal(f.shape)) * amp
    low = np.fft.irfft2(spec, s=(size, size))
    parts = [(v - v.mean()) / v.std() for v in (low, texture)]
    env = TERRAIN_WEIGHT * parts[0] + (1 - TERRAIN_WEIGHT) * parts[1]
    return (env - env.min()) / (env.max() - env.min())


def render_frames(flight, times_s, env=None, width=WIDTH, height=HEIGHT, chunk=64):
    """Yield one uint8 (height, width) camera frame per time, rendered from the simulator.

    Parameters
    ----------
    flight : Flight
    times_s : ndarray of shape (n,)
    env : ndarray of shape (H, W), optional
        Default :func:`make_terrain` ().
    """
    if env is None:
        env = make_terrain()
    h, w = env.shape
    shape = (height * OVERSAMPLE, width * OVERSAMPLE)
    times_s = np.asarray(times_s, dtype=np.float64)
    for start in range(0, times_s.size, chunk):
        t = times_s[start:start + chunk]
        x, y, z, yaw = flight.pose(t)
        centres = np.stack([w / 2 + x / METRES_PER_PX, h / 2 - y / METRES_PER_PX], axis=1)
        zoom = OVERSAMPLE / ENV_PX_PER_CAM_PX * Z_REF / z
        patches = sample_retina(env, centres, shape, angle=yaw, zoom=zoom, border='clip')
        for patch in patches.reshape(-1, *shape):
            small = cv2.resize(patch, (width, height), interpolation=cv2.INTER_AREA)
            yield np.clip(np.rint(small * 255.0), 0, 255).astype(np.uint8)


def _times(duration_s, rate_hz, lead_s=0.0):
    """Sample times from ``-lead_s`` to ``duration_s + lead_s`` inclusive, at ``rate_hz``."""
    n = int(math.floor((duration_s + 2 * lead_s) * rate_hz + 1e-9)) + 1
    return -lead_s + np.arange(n) / rate_hz


def _ns(t_s):
    return T0_NS + int(round(float(t_s) * 1e9))


def navdata_typestore():
    """The ROS 1 Noetic typestore with ``ardrone_autonomy/msg/Navdata`` registered."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg(NAVDATA_MSG, NAVDATA_TYPE))
    return ts


def _header(ts, t_ns, frame_id, seq=None):
    stamp = ts.types['builtin_interfaces/msg/Time'](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    if seq is None:
        return ts.types['std_msgs/msg/Header'](stamp=stamp, frame_id=frame_id)
    return ts.types['std_msgs/msg/Header'](seq=seq, stamp=stamp, frame_id=frame_id)


def _navdata(ts, t_ns, seq, t_s, flight):
    x, y, z, yaw = (float(v) for v in flight.pose(t_s))
    vx, vy, vz = (float(v) for v in flight.body_velocity(t_s))
    empty_u, empty_f = np.zeros(0, dtype=np.uint32), np.zeros(0, dtype=np.float32)
    return ts.types[NAVDATA_TYPE](
        header=_header(ts, t_ns, 'ardrone_base_link', seq), batteryPercent=90.0 - t_s / 60,
        state=3, magX=0, magY=0, magZ=0, pressure=101325, temp=20, wind_speed=0.0,
        wind_angle=0.0, wind_comp_angle=0.0, rotX=0.0, rotY=0.0,
        rotZ=math.degrees(math.atan2(math.sin(yaw), math.cos(yaw))), altd=int(round(z * 1000)),
        vx=vx * 1000, vy=vy * 1000, vz=vz * 1000, ax=0.0, ay=0.0, az=1.0, motor1=150,
        motor2=150, motor3=150, motor4=150, tags_count=0, tags_type=empty_u, tags_xc=empty_u,
        tags_yc=empty_u, tags_width=empty_u, tags_height=empty_u, tags_orientation=empty_f,
        tags_distance=empty_f, tm=float((t_ns - T0_NS) // 1000))


def _image(ts, t_ns, seq, img, encoding='mono8'):
    height, width = img.shape[:2]
    data = np.ascontiguousarray(img).reshape(-1)
    kwargs = {} if seq is None else {'seq': seq}
    return ts.types['sensor_msgs/msg/Image'](
        header=_header(ts, t_ns, 'ardrone_front_cam', **kwargs), height=height, width=width,
        encoding=encoding, is_bigendian=0, step=data.size // height, data=data)


def _odometry(ts, t_ns, t_s, flight):
    t = ts.types
    x, y, z, yaw = (float(v) for v in flight.pose(t_s))
    vx, vy, vz = (float(v) for v in flight.body_velocity(t_s))
    wz = float(flight.world_velocity(t_s)[3])
    cov = np.zeros(36)
    pose = t['geometry_msgs/msg/Pose'](
        position=t['geometry_msgs/msg/Point'](x=x, y=y, z=z),
        orientation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                      w=math.cos(yaw / 2)))
    twist = t['geometry_msgs/msg/Twist'](
        linear=t['geometry_msgs/msg/Vector3'](x=vx, y=vy, z=vz),
        angular=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=wz))
    return t['nav_msgs/msg/Odometry'](
        header=_header(ts, t_ns, 'odom'), child_frame_id='base_link',
        pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=cov),
        twist=t['geometry_msgs/msg/TwistWithCovariance'](twist=twist, covariance=cov))


def _merged(*streams):
    """Merge ``(t_ns, key, payload)`` streams already sorted by time (stable by stream)."""
    items = [item for stream in streams for item in stream]
    items.sort(key=lambda item: item[0])
    return items


def write_ardrone_bag(path, duration_s=DURATION_S, fps=FPS, navdata_hz=NAVDATA_HZ, env=None):
    """Write the ROS 1 AR.Drone-layout sample (module doc) to ``path``; return ``path``."""
    path = Path(path)
    flight = simulate_flight(duration_s)
    ts = navdata_typestore()
    frame_times = _times(duration_s, fps)
    nav_times = _times(duration_s, navdata_hz, lead_s=0.25)
    with Writer1(path) as writer:
        cam = writer.add_connection('/ardrone/front/image_raw', 'sensor_msgs/msg/Image',
                                    typestore=ts)
        nav = writer.add_connection('/ardrone/navdata', NAVDATA_TYPE, typestore=ts)
        frames = render_frames(flight, frame_times, env)
        events = _merged([(_ns(t), 1, (k, t)) for k, t in enumerate(frame_times)],
                         [(_ns(t), 0, (k, t)) for k, t in enumerate(nav_times)])
        for t_ns, kind, (k, t_s) in events:
            if kind == 1:
                msg = _image(ts, t_ns, k, next(frames))
                writer.write(cam, t_ns, ts.serialize_ros1(msg, 'sensor_msgs/msg/Image'))
            else:
                msg = _navdata(ts, t_ns, k, t_s, flight)
                writer.write(nav, t_ns, ts.serialize_ros1(msg, NAVDATA_TYPE))
    return path


def write_mcap_bag(path, duration_s=DURATION_S, fps=FPS, odom_hz=ODOM_HZ, env=None, quality=80):
    """Write the ROS 2 mcap sample (module doc) as the bag folder ``path``; return ``path``."""
    path = Path(path)
    flight = simulate_flight(duration_s)
    ts = get_typestore(Stores.ROS2_JAZZY)
    frame_times = _times(duration_s, fps)
    odom_times = _times(duration_s, odom_hz, lead_s=0.25)
    with Writer2(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        cam = writer.add_connection('/camera/image_raw/compressed',
                                    'sensor_msgs/msg/CompressedImage', typestore=ts)
        odo = writer.add_connection('/odom', 'nav_msgs/msg/Odometry', typestore=ts)
        frames = render_frames(flight, frame_times, env)
        events = _merged([(_ns(t), 1, t) for t in frame_times],
                         [(_ns(t), 0, t) for t in odom_times])
        for t_ns, kind, t_s in events:
            if kind == 1:
                ok, buf = cv2.imencode('.jpg', next(frames), [cv2.IMWRITE_JPEG_QUALITY, quality])
                if not ok:
                    msg = f'{path}: OpenCV could not encode a JPEG frame'
                    raise RuntimeError(msg)
                msg = ts.types['sensor_msgs/msg/CompressedImage'](
                    header=_header(ts, t_ns, 'camera'), format='jpeg', data=buf.reshape(-1))
                writer.write(cam, t_ns, ts.serialize_cdr(msg, 'sensor_msgs/msg/CompressedImage'))
            else:
                msg = _odometry(ts, t_ns, t_s, flight)
                writer.write(odo, t_ns, ts.serialize_cdr(msg, 'nav_msgs/msg/Odometry'))
    return path


def _quaternion(rot):
    """Return the unit quaternion ``(x, y, z, w)``, ``w >= 0``, of a rotation matrix (3, 3)."""
    m = np.asarray(rot, dtype=np.float64)
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2
    y = math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2
    z = math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2
    x = math.copysign(x, m[2, 1] - m[1, 2])
    y = math.copysign(y, m[0, 2] - m[2, 0])
    z = math.copysign(z, m[1, 0] - m[0, 1])
    return x, y, z, w


def forward_typestore():
    """:func:`navdata_typestore` plus ``tf2_msgs/msg/TFMessage`` (for ``/tf_static``)."""
    ts = navdata_typestore()
    ts.register(get_types_from_msg('geometry_msgs/TransformStamped[] transforms',
                                   'tf2_msgs/msg/TFMessage'))
    return ts


def _camera_info(ts, t_ns, geometry):
    h, w = geometry.shape
    K = geometry.K
    P = np.hstack([K, np.zeros((3, 1))])
    roi = ts.types['sensor_msgs/msg/RegionOfInterest'](x_offset=0, y_offset=0, height=0,
                                                        width=0, do_rectify=False)
    return ts.types['sensor_msgs/msg/CameraInfo'](
        header=_header(ts, t_ns, FORWARD_CAMERA_FRAME, 0), height=h, width=w,
        distortion_model='plumb_bob', D=np.zeros(5), K=K.reshape(-1), R=np.eye(3).reshape(-1),
        P=P.reshape(-1), binning_x=0, binning_y=0, roi=roi)


def _tf_static(ts, t_ns, geometry):
    t = ts.types
    qx, qy, qz, qw = _quaternion(geometry.body_from_optical)
    tf = t['geometry_msgs/msg/TransformStamped'](
        header=_header(ts, t_ns, 'ardrone_base_link', 0), child_frame_id=FORWARD_CAMERA_FRAME,
        transform=t['geometry_msgs/msg/Transform'](
            translation=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
            rotation=t['geometry_msgs/msg/Quaternion'](x=qx, y=qy, z=qz, w=qw)))
    return t['tf2_msgs/msg/TFMessage'](transforms=[tf])


def forward_ground(texture='terrain', seed=FORWARD_SEED):
    """Make the ground of a forward flight: ``'terrain'`` is :func:`make_terrain` (seed).

    Anything else is passed to :func:`snet_ros.sim.get_environment` (a built-in name of size
    :data:`ENV_SIZE` seeded with ``seed``, an image path, or an array in [0, 1]).
    """
    if isinstance(texture, str) and texture == 'terrain':
        return make_terrain(ENV_SIZE, random_state=seed)
    return get_environment(texture, size=ENV_SIZE, random_state=seed)


def forward_flight(duration_s=FORWARD_DURATION_S, seed=FORWARD_SEED, speed_m_s=CRUISE_MS):
    """Plan a forward flight: a :class:`Flight` with mostly forward legs (module doc)."""
    return Flight(duration_s, seed=seed, cruise_ms=speed_m_s, side_p=FORWARD_SIDE_P)


def render_forward_frames(flight, times_s, camera, object_schedule=None):
    """Yield ``(uint8 frame, object visible)`` per time, from :class:`ForwardCamera` ``camera``.

    ``object_schedule`` is a function ``t -> (visible, xy)`` (see
    :func:`snet_ros.sim.world.bouncing_square`); visible squares are painted at
    :data:`FORWARD_OBJECT_VALUE`.
    """
    x, y, z, yaw = flight.pose(np.asarray(times_s, dtype=np.float64))
    for k, t in enumerate(times_s):
        img = camera.render((x[k], y[k], z[k], yaw[k]))
        visible = False
        if object_schedule is not None:
            visible, xy = object_schedule(float(t))
            if visible:
                draw_square(img, xy, FORWARD_OBJECT_PX, FORWARD_OBJECT_VALUE)
        yield np.clip(np.rint(img * 255.0), 0, 255).astype(np.uint8), visible


def forward_object_schedule(seed, shape):
    """Schedule the external object of a forward flight: a bouncing square, on 3 s, off 3 s.

    Its start point and direction come from ``default_rng(seed + 1000)``.
    """
    rng = np.random.default_rng(int(seed) + 1000)
    angle = rng.uniform(0, 2 * math.pi)
    direction = np.array([math.cos(angle), math.sin(angle)])
    start = rng.uniform(0, 1, 2)

    def schedule(t_s):
        return bouncing_square(t_s, shape, FORWARD_OBJECT_PX, FORWARD_OBJECT_SPEED, start,
                               direction, start_s=0.0, on_s=3.0, off_s=3.0)
    return schedule


def write_forward_bag(path, duration_s=FORWARD_DURATION_S, seed=FORWARD_SEED, texture='terrain',
                      speed_m_s=CRUISE_MS, object=False,  # noqa: A002 (the promised name)
                      fps=FPS, navdata_hz=NAVDATA_HZ,
                      shape=FORWARD_SHAPE, hfov_deg=FORWARD_HFOV_DEG,
                      pitch_deg=FORWARD_PITCH_DEG, quality=FORWARD_JPEG_QUALITY, ground=None):
    """Write a forward-looking AR.Drone-like flight (module doc) as a ROS 1 bag; return ``path``.

    Parameters
    ----------
    path : str or os.PathLike
    duration_s : float, default=FORWARD_DURATION_S
        At most :data:`PLAN_S`; a shorter flight is the start of a longer one (same seed).
    seed : int, default=FORWARD_SEED
        Seeds the plan, the ground (``'terrain'`` or a built-in name), the far field and the
        object.
    texture : str, os.PathLike or ndarray, default='terrain'
        Ground texture (:func:`forward_ground`).
    speed_m_s : float, default=CRUISE_MS
        Speed along the legs.
    object : bool, default=False
        Paint the external object and record its ground truth on ``/sim/object``
        (``geometry_msgs/PointStamped``: ``point.z`` 1 when visible, ``x, y`` its top-left
        corner in pixels), one per frame with the frame's stamp.
    fps, navdata_hz : float
        Camera and Navdata rates.
    shape, hfov_deg, pitch_deg
        Camera (:class:`snet_ros.sim.forward_camera.ForwardCamera`).
    quality : int or None, default=FORWARD_JPEG_QUALITY
        JPEG quality of ``/ardrone/front/image_raw/compressed``; ``None`` writes raw mono8
        ``sensor_msgs/Image`` on ``/ardrone/front/image_raw`` instead.
    ground : ndarray, optional
        A ready ground texture (skips :func:`forward_ground`; for tests).
    """
    path = Path(path)
    flight = forward_flight(duration_s, seed, speed_m_s)
    env = forward_ground(texture, seed) if ground is None else ground
    camera = ForwardCamera(env, shape, hfov_deg, pitch_deg, metres_per_pixel=METRES_PER_PX,
                           oversample=FORWARD_OVERSAMPLE, random_state=seed)
    ts = forward_typestore()
    frame_times = _times(duration_s, fps)
    nav_times = _times(duration_s, navdata_hz, lead_s=0.25)
    schedule = forward_object_schedule(seed, camera.shape) if object else None
    writer = Writer1(path)
    writer.set_compression(Writer1.CompressionFormat.BZ2)
    with writer:
        if quality is None:
            cam = writer.add_connection('/ardrone/front/image_raw', 'sensor_msgs/msg/Image',
                                        typestore=ts)
        else:
            cam = writer.add_connection('/ardrone/front/image_raw/compressed',
                                        'sensor_msgs/msg/CompressedImage', typestore=ts)
        info = writer.add_connection('/ardrone/front/camera_info', 'sensor_msgs/msg/CameraInfo',
                                     typestore=ts)
        tfs = writer.add_connection('/tf_static', 'tf2_msgs/msg/TFMessage', typestore=ts,
                                    latching=1)
        nav = writer.add_connection('/ardrone/navdata', NAVDATA_TYPE, typestore=ts)
        obj = None
        if object:
            obj = writer.add_connection('/sim/object', 'geometry_msgs/msg/PointStamped',
                                        typestore=ts)
        first_ns = _ns(min(frame_times[0], nav_times[0]))
        writer.write(tfs, first_ns, ts.serialize_ros1(_tf_static(ts, first_ns, camera),
                                                      'tf2_msgs/msg/TFMessage'))
        writer.write(info, first_ns, ts.serialize_ros1(_camera_info(ts, first_ns, camera),
                                                       'sensor_msgs/msg/CameraInfo'))
        frames = render_forward_frames(flight, frame_times, camera, schedule)
        events = _merged([(_ns(t), 1, (k, t)) for k, t in enumerate(frame_times)],
                         [(_ns(t), 0, (k, t)) for k, t in enumerate(nav_times)])
        for t_ns, kind, (k, t_s) in events:
            if kind == 0:
                msg = _navdata(ts, t_ns, k, t_s, flight)
                writer.write(nav, t_ns, ts.serialize_ros1(msg, NAVDATA_TYPE))
                continue
            img, visible = next(frames)
            if quality is None:
                msg = _image(ts, t_ns, k, img)
                writer.write(cam, t_ns, ts.serialize_ros1(msg, 'sensor_msgs/msg/Image'))
            else:
                ok, buf = cv2.imencode('.jpg', img, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
                if not ok:
                    msg = f'{path}: OpenCV could not encode a JPEG frame'
                    raise RuntimeError(msg)
                msg = ts.types['sensor_msgs/msg/CompressedImage'](
                    header=_header(ts, t_ns, FORWARD_CAMERA_FRAME, k), format='jpeg',
                    data=buf.reshape(-1))
                writer.write(cam, t_ns,
                             ts.serialize_ros1(msg, 'sensor_msgs/msg/CompressedImage'))
            if obj is not None:
                point = ts.types['geometry_msgs/msg/Point'](x=0.0, y=0.0, z=0.0)
                if visible:
                    ox, oy = schedule(float(t_s))[1]
                    point = ts.types['geometry_msgs/msg/Point'](x=ox, y=oy, z=1.0)
                msg = ts.types['geometry_msgs/msg/PointStamped'](
                    header=_header(ts, t_ns, FORWARD_CAMERA_FRAME, k), point=point)
                writer.write(obj, t_ns, ts.serialize_ros1(msg, 'geometry_msgs/msg/PointStamped'))
    return path


def write_samples(out, duration_s=DURATION_S):
    """Write the three samples into ``out`` (replacing old ones only once all are written).

    ``duration_s`` is the length of the two down-looking samples; the forward one is
    :data:`FORWARD_DURATION_S` long (or ``duration_s`` if that is shorter).

    Returns
    -------
    paths : dict of str to Path
        ``'ardrone'``, ``'mcap'`` and ``'forward'``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env = make_terrain()
    tmp = Path(tempfile.mkdtemp(prefix='.samples.', dir=out))
    try:
        write_ardrone_bag(tmp / ARDRONE_BAG, duration_s, env=env)
        write_mcap_bag(tmp / MCAP_BAG, duration_s, env=env)
        write_forward_bag(tmp / FORWARD_BAG, min(duration_s, FORWARD_DURATION_S))
        paths = {}
        for key, name in (('ardrone', ARDRONE_BAG), ('mcap', MCAP_BAG),
                          ('forward', FORWARD_BAG)):
            target = out / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
            os.replace(tmp / name, target)
            paths[key] = target
        return paths
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _size(path):
    path = Path(path)
    if path.is_dir():
        return sum(p.stat().st_size for p in path.rglob('*') if p.is_file())
    return path.stat().st_size


def main(args=None):
    """Entry point: ``python -m snet_ros.tools.make_sample_bags [--out DIR] [--seconds S]``."""
    parser = argparse.ArgumentParser(
        prog='make_sample_bags', description='Write the sample recordings of bags/ from the sim.')
    default_out = Path(__file__).resolve().parents[2] / 'bags'
    parser.add_argument('--out', type=Path, default=default_out,
                        help=f'output folder (default: {default_out})')
    parser.add_argument('--seconds', type=float, default=DURATION_S,
                        help=f'flight length (default: {DURATION_S:g})')
    opts = parser.parse_args(args)
    paths = write_samples(opts.out, opts.seconds)
    for path in paths.values():
        print(f'{path}: {_size(path) / 1e6:.2f} MB', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
