# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Learner node speed: CPU, latency and retraining.

CPU at 2 Hz between trainings, triplet-in to prediction-out latency, and whether a retrain on 1000
triplets delays predictions.

Runs the learner as its own process (``python -m snet_ros.nodes.learner_node``) in a private
ROS domain on localhost and feeds it 15x15 triplets of the simulated ActXY protocol over DDS.

Figures printed:

- CPU of the learner process (``/proc/<pid>/stat`` utime + stime) over ``--cpu-seconds`` at
  2 Hz with a trained model and no training, as % of one core.
- Latency: wall time from ``publish(triplet)`` in this process to the matching
  ``snet/prediction`` arriving here (two DDS hops included), p50 / p99; and the node's own
  handling time (decode, predict, publish), from its ``snet/status``.
- The same latencies at 2 Hz while a retrain on 1000 triplets runs (``max_iter`` and
  ``patience`` raised so it lasts about ``--retrain-iter`` iterations), and the ratio to the idle
  figures (the baseline in the same run). The fit runs in the learner's worker process.

``--mode online``: the learner starts from scratch in online mode; 1000 triplets are streamed at
``--online-rate-hz`` (default 20, ten times the 2 Hz a drone gives) and the script prints the
worker's ``partial_fit`` time per call and per triplet (p50 / p99, from ``snet/status``), the
triplet -> prediction latency while it learns, and the CPU of the learner and its worker.

``python bench/bench_learner.py [--cpu-seconds 20] [--mode batch|online]``
"""

import argparse
import json
import os
from pathlib import Path
import random
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))


def _cpu_seconds(pid):
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--cpu-seconds', type=float, default=20.0)
    parser.add_argument('--rate-hz', type=float, default=2.0)
    parser.add_argument('--retrain-iter', type=int, default=150)
    parser.add_argument('--mode', choices=('batch', 'online'), default='batch')
    parser.add_argument('--online-rate-hz', type=float, default=20.0)
    args = parser.parse_args()
    os.environ['ROS_DOMAIN_ID'] = os.environ.get('ROS_DOMAIN_ID') or str(random.randint(1, 101))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

    import rclpy
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import Image
    from std_msgs.msg import Header, String
    from std_srvs.srv import Trigger

    from snet_ros.io.triplet_msg import encode
    from snet_ros.sim import ACT_XY, make_environment, make_triplets

    env = make_environment('texture', size=256, random_state=0)
    data = make_triplets(env, ACT_XY, n_per_action=13, retina_shape=(15, 15), random_state=0)
    workdir = tempfile.mkdtemp(prefix='bench-learner-')
    cmd = [sys.executable, '-m', 'snet_ros.nodes.learner_node', '--ros-args',
           '-p', f'model_path:={workdir}/model.npz', '-p', 'train_every:=1000000',
           '-p', 'buffer_size:=5000', '-p', 'status_period_s:=1.0', '-p', 'max_iter:=60',
           '-p', f'mode:={args.mode}']
    if args.mode == 'online':
        cmd += ['-p', 'buffer_size:=3000']
    env_vars = {**os.environ, 'PYTHONPATH': str(REPO_ROOT), 'OMP_NUM_THREADS': '1'}
    learner = subprocess.Popen(cmd, env=env_vars, stdout=open(f'{workdir}/learner.log', 'w'),
                               stderr=subprocess.STDOUT)
    rclpy.init()
    node = rclpy.create_node('bench_learner')
    sent, got, status = {}, {}, {}
    node.create_subscription(Image, 'snet/prediction', lambda m: got.setdefault(
        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, time.perf_counter()),
        QoSProfile(depth=100))
    node.create_subscription(String, 'snet/status',
                             lambda m: status.update(json.loads(m.data)), 10)
    pub = node.create_publisher(Image, 'snet/triplets', QoSProfile(depth=2000))
    client = node.create_client(Trigger, 'snet/train')
    spinner = threading.Thread(target=rclpy.spin, args=(node,), daemon=True)
    spinner.start()
    counter = [0]

    def send(n, rate_hz=None):
        stamps = []
        for _ in range(n):
            k = counter[0]
            counter[0] += 1
            j = k % len(data)
            header = Header(frame_id='camera')
            header.stamp.sec, header.stamp.nanosec = 1000 + k, 0
            msg = encode(header, data.I0[j], data.I1[j], int(data.actions[j]), np.zeros(4),
                         (15, 15), 81, 0.5)
            t = header.stamp.sec * 10**9
            sent[t] = time.perf_counter()
            pub.publish(msg)
            stamps.append(t)
            time.sleep(1.0 / rate_hz if rate_hz else 0.006)
        return stamps

    def latencies(stamps):
        time.sleep(0.5)
        lat = np.array([got[t] - sent[t] for t in stamps if t in got]) * 1e3
        return lat, len(stamps) - len(lat)

    def train_and_wait(n_before):
        client.wait_for_service(timeout_sec=30)
        client.call_async(Trigger.Request())
        while status.get('n_trainings', 0) <= n_before:
            time.sleep(0.2)

    def cpu_total():
        worker = status.get('worker_pid')
        return _cpu_seconds(learner.pid), _cpu_seconds(worker) if worker else 0.0

    try:
        while pub.get_subscription_count() < 1:
            time.sleep(0.1)
        if args.mode == 'online':
            while not status.get('worker_pid'):
                time.sleep(0.1)
            (c0, w0), wall0 = cpu_total(), time.monotonic()
            stream = send(1000, args.online_rate_hz)
            while status.get('n_updated', 0) < 1000:
                time.sleep(0.2)
            (c1, w1), wall = cpu_total(), time.monotonic() - wall0
            lat, lost = latencies(stream[300:])
            print(f'online mode, 1000 triplets of 15x15 / 9 RFs / 9 MFs / 81 actions at '
                  f'{args.online_rate_hz} Hz, from scratch (warm-up 200):')
            print(f"  partial_fit per call: p50 {status['update_ms_p50']:.2f} ms, p99 "
                  f"{status['update_ms_p99']:.2f} ms; per triplet: p50 "
                  f"{status['update_ms_per_triplet_p50']:.2f} ms, p99 "
                  f"{status['update_ms_per_triplet_p99']:.2f} ms "
                  f"({status['mean_update_batch']:.2f} triplets per call, "
                  f"{status['n_dropped_pending']} dropped)")
            print(f'  triplet -> prediction over DDS while learning (after warm-up): p50 '
                  f'{np.percentile(lat, 50):.2f} ms, p99 {np.percentile(lat, 99):.2f} ms '
                  f'({len(lat)} frames, {lost} lost)')
            print(f'  CPU: learner {100 * (c1 - c0) / wall:.1f} %, worker '
                  f'{100 * (w1 - w0) / wall:.1f} % of one core over {wall:.0f} s')
            return
        send(1000)
        train_and_wait(0)
        print(f"first training on 1000 triplets: {status['last_training']['duration_s']} s")
        (cpu0, wcpu0), wall0 = cpu_total(), time.monotonic()
        idle = send(int(args.cpu_seconds * args.rate_hz), args.rate_hz)
        (cpu1, wcpu1), wall = cpu_total(), time.monotonic() - wall0
        cpu, wcpu = (cpu1 - cpu0) / wall * 100, (wcpu1 - wcpu0) / wall * 100
        lat_idle, lost_idle = latencies(idle)
        handle_p50, handle_p99 = status['handle_ms_p50'], status['handle_ms_p99']
        # a retrain on the 1000 + buffered triplets while triplets keep coming at 2 Hz
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient
        params = AsyncParameterClient(node, 'learner')
        params.wait_for_services(timeout_sec=10)
        future = params.set_parameters([Parameter('max_iter', value=args.retrain_iter),
                                        Parameter('patience', value=args.retrain_iter)])
        while not future.done():
            time.sleep(0.05)
        client.call_async(Trigger.Request())
        while not status.get('training'):
            time.sleep(0.05)
        busy = []
        while status.get('training') or not busy:
            busy += send(2, args.rate_hz)
        lat_busy, lost_busy = latencies(busy)
        print(f'learner CPU at {args.rate_hz} Hz between trainings: {cpu:.1f} % of one core '
              f'(its idle worker process: {wcpu:.1f} %)')
        print(f'triplet -> prediction over DDS, idle: p50 {np.percentile(lat_idle, 50):.2f} ms, '
              f'p99 {np.percentile(lat_idle, 99):.2f} ms ({len(lat_idle)} frames, '
              f'{lost_idle} lost)')
        print(f'node handling time (decode + predict + publish): p50 {handle_p50:.2f} ms, '
              f'p99 {handle_p99:.2f} ms')
        print(f'during a retrain on {status["last_training"]["n_triplets"]} triplets '
              f"({status['last_training']['duration_s']} s): p50 "
              f'{np.percentile(lat_busy, 50):.2f} ms, p99 {np.percentile(lat_busy, 99):.2f} ms '
              f'({len(lat_busy)} frames, {lost_busy} lost); ratio to idle p50 '
              f'{np.percentile(lat_busy, 50) / np.percentile(lat_idle, 50):.2f}')
    finally:
        learner.send_signal(2)
        learner.wait(20)
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
