# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``snet-demo``: sim, collector and learner as three processes, with live progress.

For machines without ``ros2 launch``. Each node runs as ``python -m snet_ros.nodes.<node>`` in
its own process, over DDS on this host only (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``), in a
fresh random ``ROS_DOMAIN_ID`` unless one is set. The demo subscribes to the learner's outputs
and prints, every few seconds, the triplets received, the trainings done (batch) or the online
updates (``--mode online``) and the model's RMSE against the identity and patch-mean
predictors. With ``--object`` it also prints the mean exafference score of the last
:data:`RECENT` scored frames, split by whether the sim's external object was in the frame (the
sim's ground truth on ``sim/object``, which only the demo reads): about 1 without it, clearly
higher with it once the model is trained. After ``--duration`` seconds (or Ctrl-C) it stops the
nodes with SIGINT (the learner saves its model), waits for them, and prints where the model is
and the ``snet-inspect`` command that draws its maps.
"""

import json
import os
import signal
import subprocess
import sys
import tempfile
import time

from ._domain import lock_free_domain_id

__all__ = ['main', 'RECENT']

#: Scored frames the exafference figures of a progress line are taken over.
RECENT = 100
DT_NS = 500_000_000
#: Seconds the nodes may take to start and report before the demo gives up.
STARTUP_LIMIT_S = 120.0


def _parse(argv):
    from ._cli import ArgumentParser, command_line_args

    parser = ArgumentParser(prog='snet-demo', description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=90.0, help='seconds to run')
    parser.add_argument('--flight', choices=('xy', 'rz', 'random'), default='xy')
    parser.add_argument('--time-scale', type=float, default=10.0,
                        help='flight seconds per wall second (default 10: 20 triplets/s)')
    parser.add_argument('--model-path', default=None,
                        help='learner checkpoint (default: a temporary folder)')
    parser.add_argument('--object', action='store_true',
                        help='switch on the external moving object after 150 s of flight')
    parser.add_argument('--mode', choices=('batch', 'online'), default='batch',
                        help='learner mode: batch retraining or online updates')
    parser.add_argument('--print-every', type=float, default=3.0)
    return parser.parse_args(command_line_args(argv[1:]))


def _params(params):
    args = ['--ros-args']
    for name, value in params.items():
        value = ('true' if value else 'false') if isinstance(value, bool) else value
        args += ['-p', f'{name}:={value}']
    return args


def _start_nodes(args, workdir):
    sim = {'flight': args.flight, 'camera_width': 32, 'camera_height': 32,
           'camera_rate_hz': 20.0, 'time_scale': args.time_scale, 'max_step_px': 6.0,
           'n_levels': 3, 'env_size': 256, 'object_enabled': args.object,
           'object_start_s': 150.0, 'object_size_px': 12, 'object_speed_px_s': 20.0,
           # the object in about a third of the triplets: the self-caused level the score is
           # divided by is then learnt mostly from frames without it
           'object_on_s': 2.0, 'object_off_s': 6.0}
    collector = {'retina_height': 9, 'retina_width': 9, 'warmup': 50,
                 'quantiser_path': os.path.join(workdir, 'quantiser.npz')}
    learner = {'model_path': args.model_path or os.path.join(workdir, 'model.npz'),
               'quantiser_path': collector['quantiser_path'],     # for the MF map's layout
               'train_every': 250, 'min_triplets': 250, 'n_sensors': 6, 'n_motors': 6,
               'mode': args.mode, 'online_warmup': 100, 'online_s_every': 25,
               'buffer_size': 2000, 'forgetting': 0.998, 'exafference_threshold': 2.0}
    procs = {}
    for name, params in (('sim', sim), ('collector', collector), ('learner', learner)):
        log = open(os.path.join(workdir, f'{name}.log'), 'w')
        cmd = [sys.executable, '-m', f'snet_ros.nodes.{name}_node'] + _params(params)
        procs[name] = (subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT), log)
    return procs, learner['model_path']


def _stop(procs):
    for proc, _ in procs.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + 15
    for proc, log in procs.values():
        try:
            proc.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


def main(args=None):
    """Run the demo; return 0 when all three nodes ran to the end."""
    args = _parse(sys.argv if args is None else ['snet-demo'] + list(args))
    lock = None
    if 'ROS_DOMAIN_ID' not in os.environ:
        # a free id, held for the demo's lifetime: two demos (or a test run) never meet
        domain_id, lock = lock_free_domain_id()
        os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('OMP_NUM_THREADS', '1')
    workdir = tempfile.mkdtemp(prefix='snet-demo-')
    print(f"snet-demo: ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, logs in {workdir}")
    procs, model_path = _start_nodes(args, workdir)

    from geometry_msgs.msg import PointStamped
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from std_msgs.msg import String

    rclpy.init()
    node = rclpy.create_node('snet_demo')
    state = {'status': {}, 'collector': {}, 'scores': [], 'object': {}}
    node.create_subscription(String, 'snet/status',
                             lambda m: state.update(status=json.loads(m.data)), 10)
    node.create_subscription(String, 'snet/collector_status',
                             lambda m: state.update(collector=json.loads(m.data)), 10)
    node.create_subscription(PointStamped, 'snet/exafference',
                             lambda m: state['scores'].append((_stamp_ns(m), m.point.x)), 100)
    node.create_subscription(PointStamped, 'sim/object',
                             lambda m: state['object'].__setitem__(_stamp_ns(m),
                                                                   m.point.z > 0.5), 100)
    ok = True
    try:
        # The flight clock starts when the collector and learner report: on a loaded machine
        # starting three Python processes and discovering each other can take many seconds.
        ok = _wait_for_nodes(node, procs, state, workdir)
        start = last = time.monotonic()
        while ok and time.monotonic() - start < args.duration:
            rclpy.spin_once(node, timeout_sec=0.1)
            dead = [n for n, (p, _) in procs.items() if p.poll() is not None]
            if dead:
                print(f'snet-demo: {", ".join(dead)} exited early; see {workdir}')
                ok = False
                break
            if time.monotonic() - last >= args.print_every:
                last = time.monotonic()
                _print_progress(time.monotonic() - start, state)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        _stop(procs)
    _print_model(model_path, workdir)
    if lock is not None:
        lock.close()
    return 0 if ok else 1


def _wait_for_nodes(node, procs, state, workdir, limit_s=STARTUP_LIMIT_S):
    """Spin until the collector has camera images and poses and the learner reports."""
    import rclpy

    t0 = time.monotonic()
    while not (state['collector'].get('n_images') and state['collector'].get('n_poses')
               and state['status']):
        if time.monotonic() - t0 > limit_s:
            print(f'snet-demo: the nodes did not report within {limit_s:.0f} s; see {workdir}')
            return False
        dead = [n for n, (p, _) in procs.items() if p.poll() is not None]
        if dead:
            print(f'snet-demo: {", ".join(dead)} exited early; see {workdir}')
            return False
        rclpy.spin_once(node, timeout_sec=0.1)
    print(f'snet-demo: nodes up after {time.monotonic() - t0:.1f} s; flying for the duration')
    return True


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _print_model(model_path, workdir):
    if not os.path.exists(model_path):
        print(f'snet-demo: stopped; no model was saved (see the logs in {workdir})')
        return
    from ..core.errors import ModelFileError
    from .inspect_model import load_any_model
    try:
        load_any_model(model_path)
    except ModelFileError as err:
        print(f'snet-demo: stopped; cannot read the model {model_path}: {err}')
        return
    print(f'snet-demo: stopped; model in {model_path}')
    print(f'  draw its receptive and movement fields: snet-inspect {model_path} --out '
          f'{os.path.join(workdir, "maps")}')


def _print_progress(elapsed, state):
    s, c = state['status'], state['collector']
    line = (f'[{elapsed:5.1f} s] collector: {c.get("n_triplets", 0)} triplets, '
            f'{c.get("n_actions", 0)} actions | learner: {s.get("n_received", 0)} received, ')
    if s.get('mode') == 'online':
        online = s.get('online', {})
        line += f'{s.get("n_updated", 0)} learnt online'
        if online.get('prequential_rmse') is not None:
            line += f' | RMSE {online["prequential_rmse"]:.4f} (before learning each triplet)'
        elif not online.get('ready'):
            line += ' (warming up)'
    else:
        line += (f'{s.get("n_trainings", 0)} trainings'
                 + (' (training)' if s.get('training') else ''))
        t = s.get('last_training')
        if t:
            line += (f' | RMSE {t["rmse"]:.4f} vs identity {t["identity_rmse"]:.4f}, '
                     f'patch mean {t["patch_mean_rmse"]:.4f}')
    line += _exafference_summary(state)
    print(line, flush=True)


def _exafference_summary(state):
    """`` | exafference: object in view 4.2 (n=31), not 1.0 (n=69)`` over recent frames."""
    scores = state['scores'] = state['scores'][-RECENT:]     # bounded over a long run
    if not scores:
        return ''
    obj = state['object']
    for t in [t for t in obj if t < scores[0][0] - DT_NS]:
        del obj[t]
    if not any(obj.values()):
        return f' | exafference {sum(v for _, v in scores) / len(scores):.2f} (no object yet)'
    # a triplet (stamped at i1) shows the object when either of its frames does
    seen = [obj.get(t, False) or obj.get(t - DT_NS, False) for t, _ in scores]
    parts = []
    for label, flag in (('object in view', True), ('not', False)):
        vals = [v for (_, v), s in zip(scores, seen) if s is flag]
        parts.append(f'{label} {sum(vals) / len(vals):.2f} (n={len(vals)})' if vals
                     else f'{label} - (n=0)')
    return ' | exafference: ' + ', '.join(parts)


if __name__ == '__main__':
    sys.exit(main())
