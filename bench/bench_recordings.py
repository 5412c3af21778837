# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark: stream-decoding a ROS 1 bag through RosbagRecording vs raw AnyReader iteration.

Writes (in a temporary folder) ROS 1 bags of 640x360 images at 30 fps plus nav_msgs/Odometry at
30 Hz, for 10 s and 20 s, then in this one process times

- baseline: ``AnyReader.messages()`` over the image topic, raw bytes only (no decoding);
- baseline + deserialise: the same plus ``AnyReader.deserialize``;
- reader: ``RosbagRecording.images()``, i.e. deserialise + ``to_gray`` to float32 (H, W),
  and ``RosbagRecording.poses()`` separately;

and prints the reader / baseline ratio (best of ``--repeats`` runs each), the real-time factor
(recording duration / elapsed) and the peak memory traced (tracemalloc) while streaming,
which should not grow with the length of the recording.

Run: ``PYTHONPATH=. python bench/bench_recordings.py [--encoding rgb8] [--seconds 10 20]``.
"""

import argparse
from pathlib import Path
import resource
import tempfile
import time
import tracemalloc

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from snet_ros.io.recordings import RosbagRecording

WIDTH, HEIGHT, FPS = 640, 360, 30
IMAGE_TOPIC, ODOM_TOPIC = '/ardrone/front/image_raw', '/ardrone/odometry'


def write_bag(path, seconds, encoding):
    """Write a ROS 1 bag of ``seconds`` of 30 fps images and 30 Hz odometry."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    t = ts.types
    channels = 3 if encoding == 'rgb8' else 1
    base = np.random.default_rng(0).integers(0, 256, (HEIGHT, WIDTH + 2 * FPS * seconds,
                                                      channels), dtype=np.uint8)
    t0 = 1_700_000_000_000_000_000
    with Writer(path) as writer:
        cam = writer.add_connection(IMAGE_TOPIC, 'sensor_msgs/msg/Image', typestore=ts)
        odo = writer.add_connection(ODOM_TOPIC, 'nav_msgs/msg/Odometry', typestore=ts)
        for k in range(FPS * seconds):
            t_ns = t0 + k * 1_000_000_000 // FPS
            stamp = t['builtin_interfaces/msg/Time'](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
            header = t['std_msgs/msg/Header'](seq=k, stamp=stamp, frame_id='cam')
            pix = np.ascontiguousarray(base[:, 2 * k:2 * k + WIDTH])  # panning 2 px / frame
            img = t['sensor_msgs/msg/Image'](
                header=header, height=HEIGHT, width=WIDTH, encoding=encoding, is_bigendian=0,
                step=WIDTH * channels, data=pix.reshape(-1))
            writer.write(cam, t_ns, ts.serialize_ros1(img, 'sensor_msgs/msg/Image'))
            odom = t['nav_msgs/msg/Odometry'](
                header=t['std_msgs/msg/Header'](seq=k, stamp=stamp, frame_id='odom'),
                child_frame_id='base_link',
                pose=t['geometry_msgs/msg/PoseWithCovariance'](
                    pose=t['geometry_msgs/msg/Pose'](
                        position=t['geometry_msgs/msg/Point'](x=0.01 * k, y=0.0, z=1.0),
                        orientation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0,
                                                                      w=1.0)),
                    covariance=np.zeros(36)),
                twist=t['geometry_msgs/msg/TwistWithCovariance'](
                    twist=t['geometry_msgs/msg/Twist'](
                        linear=t['geometry_msgs/msg/Vector3'](x=0.3, y=0.0, z=0.0),
                        angular=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)),
                    covariance=np.zeros(36)))
            writer.write(odo, t_ns + 1, ts.serialize_ros1(odom, 'nav_msgs/msg/Odometry'))
    return path


def raw_pass(path, deserialize):
    start = time.perf_counter()
    n = 0
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == IMAGE_TOPIC]
        for conn, _, raw in reader.messages(connections=conns):
            if deserialize:
                reader.deserialize(raw, conn.msgtype)
            n += 1
    return time.perf_counter() - start, n


def reader_pass(path):
    start = time.perf_counter()
    n = 0
    with RosbagRecording(path) as rec:
        for _, gray in rec.images():
            assert gray.dtype == np.float32
            n += 1
    return time.perf_counter() - start, n


def poses_pass(path):
    start = time.perf_counter()
    with RosbagRecording(path) as rec:
        n = sum(1 for _ in rec.poses())
    return time.perf_counter() - start, n


def best_of(repeats, func, *args):
    """Return the fastest of ``repeats`` runs (on a shared machine the minimum is least noisy)."""
    runs = [func(*args) for _ in range(repeats)]
    return min(runs, key=lambda run: run[0])


def traced_peak(func, *args):
    tracemalloc.start()
    try:
        func(*args)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def main(args=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--encoding', choices=('mono8', 'rgb8'), default='mono8')
    parser.add_argument('--seconds', type=int, nargs='+', default=[10, 20])
    parser.add_argument('--repeats', type=int, default=3)
    opts = parser.parse_args(args)
    with tempfile.TemporaryDirectory() as tmp:
        warm = write_bag(Path(tmp) / 'warm.bag', 1, opts.encoding)  # imports, type codegen
        reader_pass(warm)
        poses_pass(warm)
        for seconds in opts.seconds:
            path = Path(tmp) / f'bench_{seconds}s.bag'
            start = time.perf_counter()
            write_bag(path, seconds, opts.encoding)
            mb = path.stat().st_size / 1e6
            print(f'--- {seconds} s bag, {opts.encoding} {WIDTH}x{HEIGHT} @ {FPS} fps: '
                  f'{mb:.0f} MB written in {time.perf_counter() - start:.1f} s')
            t_raw, n = best_of(opts.repeats, raw_pass, path, False)
            t_des, _ = best_of(opts.repeats, raw_pass, path, True)
            t_rec, n_rec = best_of(opts.repeats, reader_pass, path)
            t_pos, n_poses = best_of(opts.repeats, poses_pass, path)
            assert n == n_rec == FPS * seconds and n_poses == FPS * seconds
            print(f'baseline raw iteration    {t_raw:7.3f} s  ({n / t_raw:7.0f} msg/s)')
            print(f'baseline + deserialize    {t_des:7.3f} s  ({n / t_des:7.0f} msg/s)')
            print(f'reader images()           {t_rec:7.3f} s  ({n / t_rec:7.0f} frame/s)')
            print(f'reader poses()            {t_pos:7.3f} s  ({n_poses / t_pos:7.0f} pose/s)')
            print(f'ratio images() / raw      {t_rec / t_raw:7.2f}x   '
                  f'images() / deserialize {t_rec / t_des:5.2f}x')
            print(f'real-time factor          {seconds / (t_rec + t_pos):7.1f}x  '
                  f'(recording s / elapsed s of images() + poses())')
            peak = traced_peak(reader_pass, path)
            peak_raw = traced_peak(raw_pass, path, False)
            print(f'peak traced memory        reader {peak / 1e6:6.1f} MB, '
                  f'raw {peak_raw / 1e6:6.1f} MB (bag {mb:.0f} MB)')
            path.unlink()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    print(f'process max RSS {rss:.0f} MB (includes writing the bags)')


if __name__ == '__main__':
    main()
