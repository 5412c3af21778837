# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Soak: a long flight through sim, collector and learner; memory, triplet sequence, retrains.

Usage::

    python bench/soak.py [--flight-s 3600] [--time-scale 10] [--camera-rate-hz 20]
                         [--warmup-min 10] [--train-every 500] [--json OUT]

The sim flies ``--flight-s`` seconds of random flight with one frame every 0.5 s of flight
time (``time_scale / camera_rate_hz``), so the collector pairs every frame with the previous
one: triplets at 2 Hz of flight. ``time_scale`` makes the hour a few minutes of wall time.
The three nodes run as separate processes in their own ROS domain; this process listens to
``snet/triplets``, ``snet/prediction`` and both status topics.

Every minute of flight time, the resident set (``VmRSS``) and its peak (``VmHWM``) of each
process are read from ``/proc`` (the learner's fit worker is its own row). The run checks:

- memory: after ``--warmup-min`` minutes, each process's RSS stays within 5% of its value at
  the end of the warm-up (``max/min - 1`` over the samples after it);
- sequence: every triplet the collector published reached the listener and the learner, none
  twice (stamps are unique, and the three counts agree); camera frames the sim sent but the
  collector never saw (best-effort sensor QoS) are counted separately, as gaps of 1 s in the
  triplet stamps;
- predictions: after the first training, every flight minute has predictions, through at
  least 10 retrains.

It prints one table and a verdict, and exits 1 when a check fails. Not part of the test
suite: test/nodes/test_soak.py runs a two-minute version asserting the same behaviour.
"""

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import threading
import time

REPO = Path(__file__).resolve().parents[1]
DT_NS = 500_000_000

if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))
from snet_ros.tools._domain import lock_free_domain_id  # noqa: E402 - after the path fix-up


def _ros_args(params):
    args = ['--ros-args']
    for name, value in params.items():
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        args += ['-p', f'{name}:={value}']
    return args


def _memory_kb(pid):
    """``(VmRSS, VmHWM)`` of ``pid`` in kB, or None when it has exited."""
    try:
        with open(f'/proc/{pid}/status', encoding='ascii') as fh:
            fields = dict(line.split(':', 1) for line in fh if ':' in line)
    except OSError:
        return None
    return int(fields['VmRSS'].split()[0]), int(fields['VmHWM'].split()[0])


def _children(pid):
    """Child pids of ``pid`` (the learner's fit worker)."""
    out = []
    for task in Path(f'/proc/{pid}/task').glob('*'):
        try:
            out += [int(v) for v in (task / 'children').read_text().split()]
        except OSError:
            pass
    return out


class _Listener:
    """Records triplet stamps, prediction stamps and the last status of each node."""

    def __init__(self, domain_id):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import Image
        from std_msgs.msg import String

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('soak_listener', context=self.context)
        self.lock = threading.Lock()
        self.triplet_stamps = []
        self.prediction_stamps = []
        self.status = {}
        self.collector_status = {}

        def stamp(msg):
            return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

        def on_triplet(msg):
            with self.lock:
                self.triplet_stamps.append(stamp(msg))

        def on_prediction(msg):
            with self.lock:
                self.prediction_stamps.append(stamp(msg))

        def on_status(msg, key):
            with self.lock:
                setattr(self, key, json.loads(msg.data))

        self.node.create_subscription(Image, 'snet/triplets', on_triplet, QoSProfile(depth=1000))
        self.node.create_subscription(Image, 'snet/prediction', on_prediction,
                                      QoSProfile(depth=100))
        self.node.create_subscription(String, 'snet/status',
                                      lambda m: on_status(m, 'status'), QoSProfile(depth=10))
        self.node.create_subscription(String, 'snet/collector_status',
                                      lambda m: on_status(m, 'collector_status'),
                                      QoSProfile(depth=10))
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - the context was shut down
            pass

    def snapshot(self):
        with self.lock:
            return (list(self.triplet_stamps), list(self.prediction_stamps), dict(self.status),
                    dict(self.collector_status))

    def close(self):
        import rclpy
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def run_soak(flight_s=3600.0, time_scale=10.0, camera_rate_hz=20.0, warmup_min=10,
             train_every=500, buffer_size=1000, workdir=None, log=print, domain_id=None):
    """Fly, sample and check; return the result dict (``ok`` says whether all checks hold).

    ``domain_id`` is the ROS domain to use (a test passes its own); by default a free one is
    locked for the run.
    """
    lock = None
    if domain_id is None:
        domain_id, lock = lock_free_domain_id()
    workdir = Path(workdir or tempfile.mkdtemp(prefix='snet_soak_'))
    workdir.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain_id), 'PYTHONUNBUFFERED': '1',
           'OMP_NUM_THREADS': '1', 'OPENBLAS_NUM_THREADS': '1',
           'PYTHONPATH': str(REPO) + os.pathsep + os.environ.get('PYTHONPATH', '')}
    nodes = {
        'sim': ('sim_node', {'flight': 'random', 'camera_width': 32, 'camera_height': 32,
                             'camera_rate_hz': camera_rate_hz, 'time_scale': time_scale,
                             'env_size': 256, 'max_step_px': 6.0}),
        'collector': ('collector_node', {'retina_height': 9, 'retina_width': 9, 'warmup': 50,
                                         'status_period_s': 1.0,
                                         'quantiser_path': str(workdir / 'quantiser.npz')}),
        'learner': ('learner_node', {'model_path': str(workdir / 'model.npz'),
                                     'train_every': train_every, 'min_triplets': train_every,
                                     'buffer_size': buffer_size, 'n_sensors': 6,
                                     'n_motors': 6, 'max_iter': 100, 'status_period_s': 1.0}),
    }
    listener = _Listener(domain_id)
    procs = {}
    try:
        for name, (module, params) in nodes.items():
            if name == 'sim':
                continue
            procs[name] = _start(module, params, env, workdir / f'{name}.log')
        time.sleep(5.0)  # collector and learner subscribed before the first frame
        procs['sim'] = _start(*nodes['sim'], env, workdir / 'sim.log')
        t_start = time.monotonic()
        wall_s = flight_s / time_scale
        minute_wall = 60.0 / time_scale
        samples, trainings_at = [], []
        minute = 0
        while True:
            minute += 1
            deadline = t_start + minute * minute_wall
            while time.monotonic() < deadline:
                time.sleep(0.05)
            dead = [n for n, p in procs.items() if p.poll() is not None]
            if dead:
                raise RuntimeError(f'{dead} exited early; see {workdir}')
            row = {'minute': minute}
            for name, proc in procs.items():
                row[name] = _memory_kb(proc.pid)
            workers = _children(procs['learner'].pid)
            row['fit_worker'] = _memory_kb(workers[0]) if workers else None
            triplets, preds, status, cstatus = listener.snapshot()
            row['n_triplets'] = len(triplets)
            row['n_predictions'] = len(preds)
            row['n_trainings'] = status.get('n_trainings', 0)
            samples.append(row)
            trainings_at.append(row['n_trainings'])
            log(f'[soak] flight minute {minute:3d}: ' + ', '.join(
                f'{n} {row[n][0] / 1024:.0f} MB' for n in ('sim', 'collector', 'learner',
                                                           'fit_worker') if row[n])
                + f'; {row["n_triplets"]} triplets, {row["n_predictions"]} predictions, '
                f'{row["n_trainings"]} trainings')
            if minute * minute_wall >= wall_s:
                break
        # stop the camera, let the last triplets drain, then read the final counts
        _stop(procs.pop('sim'))
        time.sleep(3.0)
        triplets, preds, status, cstatus = listener.snapshot()
        time.sleep(2.0)  # a status published after the drain
        _, _, status, cstatus = listener.snapshot()
    finally:
        for proc in procs.values():
            _stop(proc)
        listener.close()
        if lock is not None:
            lock.close()
    return _verdict(samples, triplets, preds, status, cstatus, warmup_min, flight_s,
                    time_scale, camera_rate_hz, train_every, buffer_size, workdir)


def _start(module, params, env, log_path):
    cmd = [sys.executable, '-m', f'snet_ros.nodes.{module}', *_ros_args(params)]
    return subprocess.Popen(cmd, stdout=open(log_path, 'w'), stderr=subprocess.STDOUT, env=env)


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


def _verdict(samples, triplets, preds, status, cstatus, warmup_min, flight_s, time_scale,
             camera_rate_hz, train_every, buffer_size, workdir):
    memory = {}
    after = [s for s in samples if s['minute'] >= warmup_min]
    for name in ('sim', 'collector', 'learner', 'fit_worker'):
        rss = [s[name][0] for s in after if s[name]]
        hwm = [s[name][1] for s in samples if s[name]]
        if not rss:
            continue
        memory[name] = {'rss_after_warmup_mb': [round(v / 1024, 1) for v in rss],
                        'growth_after_warmup': max(rss) / rss[0] - 1.0,
                        'spread_after_warmup': max(rss) / min(rss) - 1.0,
                        'peak_mb': round(max(hwm) / 1024, 1)}
    stamps = sorted(triplets)
    n_dup = len(triplets) - len(set(triplets))
    steps = [b - a for a, b in zip(stamps, stamps[1:])]
    n_frame_gaps = sum(1 for d in steps if d != DT_NS)
    n_published = int(cstatus.get('n_triplets', -1))
    n_learner = int(status.get('n_received', -1))
    first_train = next((s['minute'] for s in samples if s['n_trainings'] >= 1), None)
    per_minute = []
    if first_train is not None:
        for a, b in zip(samples, samples[1:]):
            if a['minute'] >= first_train:
                per_minute.append(b['n_predictions'] - a['n_predictions'])
    checks = {
        'memory_flat_5pct': all(m['spread_after_warmup'] <= 0.05 for m in memory.values()),
        'no_triplet_duplicated': n_dup == 0,
        'no_triplet_lost': n_published == len(triplets) == n_learner,
        'predictions_every_minute': bool(per_minute) and min(per_minute) > 0,
        'at_least_10_retrains': int(status.get('n_trainings', 0)) >= 10,
    }
    return {
        'ok': all(checks.values()), 'checks': checks, 'memory': memory,
        'settings': {'flight_s': flight_s, 'time_scale': time_scale,
                     'camera_rate_hz': camera_rate_hz, 'warmup_min': warmup_min,
                     'train_every': train_every, 'buffer_size': buffer_size,
                     'workdir': str(workdir)},
        'triplets': {'published': n_published, 'received_listener': len(triplets),
                     'received_learner': n_learner, 'duplicates': n_dup,
                     'stamp_steps_not_dt': n_frame_gaps,
                     'collector_images': cstatus.get('n_images'),
                     'collector_gaps': cstatus.get('n_gaps')},
        'predictions': {'total': len(preds), 'min_per_minute_after_first_training':
                        min(per_minute) if per_minute else 0,
                        'first_training_minute': first_train},
        'n_trainings': int(status.get('n_trainings', 0)),
        'samples': samples,
    }


def _print(result):
    print('\nprocess      peak RSS   RSS after warm-up (first .. last)   spread')
    for name, m in result['memory'].items():
        rss = m['rss_after_warmup_mb']
        print(f'{name:<12} {m["peak_mb"]:7.1f} MB  {rss[0]:7.1f} .. {rss[-1]:7.1f} MB'
              f'{"":14}{100 * m["spread_after_warmup"]:5.2f} %')
    t = result['triplets']
    print(f'\ntriplets: collector published {t["published"]}, listener got '
          f'{t["received_listener"]}, learner got {t["received_learner"]}, duplicates '
          f'{t["duplicates"]}, stamp steps other than 0.5 s {t["stamp_steps_not_dt"]} '
          f'(camera frames lost before the collector)')
    p = result['predictions']
    print(f'predictions: {p["total"]}, at least {p["min_per_minute_after_first_training"]} '
          f'per flight minute after the first training (minute {p["first_training_minute"]}); '
          f'{result["n_trainings"]} trainings')
    for name, ok in result['checks'].items():
        print(f'  {"PASS" if ok else "FAIL"}  {name}')


def main(argv=None):
    """Run the soak from the command line; exit code 0 when every check holds."""
    parser = argparse.ArgumentParser(prog='soak', description=__doc__.split('\n')[0])
    parser.add_argument('--flight-s', type=float, default=3600.0)
    parser.add_argument('--time-scale', type=float, default=10.0)
    parser.add_argument('--camera-rate-hz', type=float, default=20.0)
    parser.add_argument('--warmup-min', type=int, default=10)
    parser.add_argument('--train-every', type=int, default=500)
    parser.add_argument('--buffer-size', type=int, default=1000)
    parser.add_argument('--workdir', default=None)
    parser.add_argument('--json', default=None, help='write the result here')
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    result = run_soak(args.flight_s, args.time_scale, args.camera_rate_hz, args.warmup_min,
                      args.train_every, args.buffer_size, args.workdir)
    result['wall_s'] = round(time.perf_counter() - t0, 1)
    _print(result)
    print(f'wall time {result["wall_s"]:.0f} s')
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    return 0 if result['ok'] else 1


if __name__ == '__main__':
    sys.exit(main())
