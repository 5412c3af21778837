"""Write the sample recordings of ``bags/`` from the project's own simulator, deterministically.

Run ``python -m snet_ros.tools.make_sample_bags [--out bags] [--seconds 150]``.

The flight
----------
A drone flies a smooth bounded Lissajous path over the ``texture`` environment of
:mod:`snet_ros.sim` (1024x1024 px, 0.2 m per px) with a camera looking straight *down* (the
simulator is a flat world seen from above; the paper's AR.Drone camera looked forward). World
frame ENU (REP 103); the environment's pixel ``(px, py)`` is ``(512 + x / 0.2, 512 - y / 0.2)``::

    x(t)   = 12 sin(0.11 t) + 4 sin(0.37 t + 1)              [m]
    y(t)   = 12 sin(0.083 t + 0.5) + 4 sin(0.29 t + 2)       [m]
    z(t)   = 3 + 0.4 sin(0.21 t + 0.3)                       [m]
    yaw(t) = 0.8 sin(0.05 t) + 0.35 sin(0.23 t + 1.3)        [rad]

A frame is the 19.2 m x 14.4 m footprint of a 48x36 camera (at z = 3 m), sampled at 2x
resolution with :func:`snet_ros.sim.sample_retina` (rotation ``yaw``, zoom ``3 / z``) and
area-averaged down to 48x36. (A 1-retina-pixel move per 0.5 s at top speed keeps consecutive
frames predictable: identity beats the patch mean, as on real footage.)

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
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

from snet_ros.sim import make_environment, sample_retina

__all__ = ['ARDRONE_BAG', 'Flight', 'MCAP_BAG', 'NAVDATA_MSG', 'NAVDATA_TYPE', 'main',
           'navdata_typestore', 'render_frames', 'simulate_flight', 'write_ardrone_bag',
           'write_mcap_bag', 'write_samples']

ARDRONE_BAG = 'ardrone_sim.bag'
MCAP_BAG = 'sim_flight_mcap'
FPS = 8
NAVDATA_HZ = 10
ODOM_HZ = 5
WIDTH, HEIGHT = 48, 36
T0_NS = 1_600_000_000_000_000_000
METRES_PER_PX = 0.2
ENV_SIZE = 1024
Z_REF = 3.0
OVERSAMPLE = 2

NAVDATA_TYPE = 'ardrone_autonomy/msg/Navdata'
# ardrone_autonomy/msg/Navdata as the AR.Drone 2.0 driver publishes it (legacy navdata).
NAVDATA_MSG = """
std_msgs/Header header
float32 batteryPercent
uint32 state
int32 magX
int32 magY
int32 magZ
int32 pressure
int32 temp
float32 wind_speed
float32 wind_angle
float32 wind_comp_angle
float32 rotX
float32 rotY
float32 rotZ
int32 altd
float32 vx
float32 vy
float32 vz
float32 ax
float32 ay
float32 az
uint8 motor1
uint8 motor2
uint8 motor3
uint8 motor4
uint32 tags_count
uint32[] tags_type
uint32[] tags_xc
uint32[] tags_yc
uint32[] tags_width
uint32[] tags_height
float32[] tags_orientation
float32[] tags_distance
float64 tm
"""


class Flight:
    """The simulated trajectory (module doc) evaluated at arbitrary times, in seconds."""

    def __init__(self, duration_s):
        self.duration_s = float(duration_s)

    @staticmethod
    def pose(t):
        """``(x, y, z, yaw)`` arrays at times ``t`` (s)."""
        t = np.asarray(t, dtype=np.float64)
        x = 12 * np.sin(0.11 * t) + 4 * np.sin(0.37 * t + 1)
        y = 12 * np.sin(0.083 * t + 0.5) + 4 * np.sin(0.29 * t + 2)
        z = Z_REF + 0.4 * np.sin(0.21 * t + 0.3)
        yaw = 0.8 * np.sin(0.05 * t) + 0.35 * np.sin(0.23 * t + 1.3)
        return x, y, z, yaw

    @staticmethod
    def world_velocity(t):
        """``(vx, vy, vz, yaw_rate)`` in the world frame (analytic derivatives)."""
        t = np.asarray(t, dtype=np.float64)
        vx = 12 * 0.11 * np.cos(0.11 * t) + 4 * 0.37 * np.cos(0.37 * t + 1)
        vy = 12 * 0.083 * np.cos(0.083 * t + 0.5) + 4 * 0.29 * np.cos(0.29 * t + 2)
        vz = 0.4 * 0.21 * np.cos(0.21 * t + 0.3)
        wz = 0.8 * 0.05 * np.cos(0.05 * t) + 0.35 * 0.23 * np.cos(0.23 * t + 1.3)
        return vx, vy, vz, wz

    def body_velocity(self, t):
        """``(vx, vy, vz)`` in the body frame (x forward, y left, z up), m/s."""
        vx, vy, vz, _ = self.world_velocity(t)
        yaw = self.pose(t)[3]
        c, s = np.cos(yaw), np.sin(yaw)
        return c * vx + s * vy, -s * vx + c * vy, vz


def simulate_flight(duration_s):
    """The :class:`Flight` of the module doc lasting ``duration_s`` seconds."""
    return Flight(duration_s)


def render_frames(flight, times_s, env=None, width=WIDTH, height=HEIGHT, chunk=64):
    """Yield one uint8 (height, width) camera frame per time, rendered from the simulator.

    Parameters
    ----------
    flight : Flight
    times_s : ndarray of shape (n,)
    env : ndarray of shape (H, W), optional
        Default ``make_environment('texture', 1024, random_state=0)``.
    """
    if env is None:
        env = make_environment('texture', ENV_SIZE, random_state=0)
    h, w = env.shape
    shape = (height * OVERSAMPLE, width * OVERSAMPLE)
    times_s = np.asarray(times_s, dtype=np.float64)
    for start in range(0, times_s.size, chunk):
        t = times_s[start:start + chunk]
        x, y, z, yaw = flight.pose(t)
        centres = np.stack([w / 2 + x / METRES_PER_PX, h / 2 - y / METRES_PER_PX], axis=1)
        patches = sample_retina(env, centres, shape, angle=yaw, zoom=Z_REF / z, border='clip')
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


def write_ardrone_bag(path, duration_s=150.0, fps=FPS, navdata_hz=NAVDATA_HZ, env=None):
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


def write_mcap_bag(path, duration_s=150.0, fps=FPS, odom_hz=ODOM_HZ, env=None, quality=80):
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


def write_samples(out, duration_s=150.0):
    """Write both samples into ``out`` (replacing old ones only once both are written).

    Returns
    -------
    paths : dict of str to Path
        ``'ardrone'`` and ``'mcap'``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env = make_environment('texture', ENV_SIZE, random_state=0)
    tmp = Path(tempfile.mkdtemp(prefix='.samples.', dir=out))
    try:
        write_ardrone_bag(tmp / ARDRONE_BAG, duration_s, env=env)
        write_mcap_bag(tmp / MCAP_BAG, duration_s, env=env)
        paths = {}
        for key, name in (('ardrone', ARDRONE_BAG), ('mcap', MCAP_BAG)):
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
    parser.add_argument('--seconds', type=float, default=150.0, help='flight length (150)')
    opts = parser.parse_args(args)
    paths = write_samples(opts.out, opts.seconds)
    for path in paths.values():
        print(f'{path}: {_size(path) / 1e6:.2f} MB', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
