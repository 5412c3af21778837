# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``snet-experiment``: the paper's experiments from the command line.

Subcommands::

    snet-experiment compare --protocol xy|rz [--runs 10] [--seed 0] [--environment NAME|PATH]
                            [--json OUT] [--quick]
    snet-experiment size [--protocol xy] [--runs N] ...
    snet-experiment environment [--runs N] ...
    snet-experiment drone [--recording PATH] [--runs N] ...
    snet-experiment report --out DIR [--quick] [--runs N]

Every subcommand takes ``--jobs N`` (independent runs and models on N worker processes, each
with one BLAS thread) or ``--scheduler ADDRESS`` (the same tasks on a Dask distributed cluster,
``pip install snet_ros[cluster]``). Each run keeps its seed, so the numbers are those of
``--jobs 1`` (the default), whatever the workers.

Tables go to stdout, progress (one line per run and model, with times) to stderr.
"""

import json
import os
import sys
import tempfile
import time

from ._cli import ArgumentParser, ProgressLog, output_problem

__all__ = ['main', 'build_parser']

# Option ranges: the upper limits keep a typo from running for days. The SNet sizes are
# receptive field counts on the experiments' 15x15 retina.
LIMITS = {'runs': (1, 1000), 'n_per_action': (1, 10000), 'sizes': (1, 225),
          'seed': (0, 2**32 - 1)}


class _BadOption(ValueError):
    """An option out of its range (exit 2 before any work)."""


def _stderr(msg):
    print(msg, file=sys.stderr, flush=True)


def _add_workers(p):
    p.add_argument('--jobs', type=int, default=1, metavar='N',
                   help='worker processes for the independent runs and models, each with one '
                        'BLAS thread (default 1: in this process); results do not depend on it')
    p.add_argument('--scheduler', metavar='ADDRESS', default=None,
                   help='send the runs to the Dask distributed scheduler at ADDRESS (e.g. '
                        'tcp://host:8786) instead; needs pip install snet_ros[cluster]')


def _add_common(p, runs_default_text='10 (2 with --quick)'):
    p.add_argument('--runs', type=int, default=None, help=f'independent runs (default '
                                                          f'{runs_default_text})')
    p.add_argument('--seed', type=int, default=0, help='run r uses seed + r (default 0)')
    p.add_argument('--quick', action='store_true',
                   help='small sets (30/15/30 triplets per action), 2 runs, SNet capped at 60 '
                        'iterations (nNNet at 200): for tests and smoke runs')
    p.add_argument('--json', metavar='OUT', help='also write the results as JSON')
    _add_workers(p)


def build_parser():
    """Return the argparse parser of ``snet-experiment``."""
    parser = ArgumentParser(
        prog='snet-experiment', description='Run the experiments of the SNet paper (TCDS 2016).')
    sub = parser.add_subparsers(dest='command', required=True)

    p = sub.add_parser('compare', help='SNet vs linear and tanh NNet (Tables I/II, IV-B)')
    p.add_argument('--protocol', choices=('xy', 'rz'), default='xy')
    p.add_argument('--environment', default='texture',
                   help="built-in name (texture, vstripes, dstripes, dots; photographs "
                        "gravel, grass, brick) or an image path (default 'texture')")
    p.add_argument('--n-per-action', type=int, default=None,
                   help='train/test triplets per action (default 100, 30 with --quick)')
    _add_common(p)

    p = sub.add_parser('size', help='ExpSize: 9, 16, 25 RFs with nm = 9 (IV-E)')
    p.add_argument('--protocol', choices=('xy', 'rz'), default='xy')
    p.add_argument('--environment', default='texture')
    p.add_argument('--n-per-action', type=int, default=None)
    p.add_argument('--sizes', type=int, nargs='+', default=[9, 16, 25])
    _add_common(p, '10 (1 with --quick)')

    p = sub.add_parser('environment', help='environment type under XY and RZ (IV-F)')
    p.add_argument('--environments', nargs='+', default=None,
                   help='names or paths (default vstripes dstripes dots texture)')
    p.add_argument('--n-per-action', type=int, default=None)
    _add_common(p, '10 (1 with --quick)')

    p = sub.add_parser('drone', help='9 vs 16 RFs on a real recording (IV-G)')
    p.add_argument('--recording', default=None,
                   help='bag, CSV log or pose folder (default: the sample bag in bags/)')
    p.add_argument('--sizes', type=int, nargs='+', default=[9, 16])
    _add_common(p, '10 (1 with --quick)')

    p = sub.add_parser('report', help='run everything, write one self-contained HTML report')
    p.add_argument('--out', required=True, help='output folder (report.html, results.json)')
    p.add_argument('--environment', default='texture',
                   help='environment of compare and size (default texture)')
    p.add_argument('--recording', default=None, help='recording of the drone experiment')
    p.add_argument('--runs', type=int, default=None,
                   help='runs of every experiment (default 10; --quick: 2 for compare, 1 else)')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--quick', action='store_true', help='small and fast (under 5 min)')
    _add_workers(p)
    return parser


def _check_args(args):
    """Refuse out-of-range counts (0 used to fall back to the defaults silently)."""
    for name, (lo, hi) in LIMITS.items():
        values = getattr(args, name, None)
        for value in values if isinstance(values, list) else [values]:
            if value is not None and not lo <= value <= hi:
                flag = '--' + name.replace('_', '-')
                msg = f'{flag}: must be between {lo} and {hi}, got {value}'
                raise _BadOption(msg)


def _check_outputs(args):
    """Refuse, before the work starts, output paths that cannot be written."""
    if getattr(args, 'json', None):
        problem = output_problem(args.json, 'file')
        if problem is not None:
            raise _BadOption(f'--json {args.json}: cannot be written: {problem}')
    if args.command == 'report':
        problem = output_problem(args.out, 'folder')
        if problem is not None:
            raise _BadOption(f'--out {args.out}: cannot be written: {problem}')


def _write_json(path, result):
    from snet_ros.core.persistence import write_bytes_atomic
    write_bytes_atomic(path, json.dumps(result, indent=1, allow_nan=True).encode('utf-8'))


def _keep_results(result, command):
    """Write ``result`` to a new file in the temporary folder; return its path."""
    fd, path = tempfile.mkstemp(prefix=f'snet-experiment-{command}-', suffix='.json')
    with os.fdopen(fd, 'w', encoding='utf-8') as fh:
        fh.write(json.dumps(result, indent=1, allow_nan=True))
    return path


def _print_tables(result):
    from snet_ros.experiments.tables import tables_for
    for table in tables_for(result):
        print(table.to_text())
        print()


def _cmd_compare(args, progress):
    from snet_ros.experiments import compare
    from snet_ros.experiments._common import FULL, QUICK
    preset = QUICK if args.quick else FULL
    runs = args.runs or preset['runs']
    result = compare.run_compare(args.protocol, runs=runs, seed=args.seed,
                                 environment=args.environment,
                                 n_per_action=args.n_per_action or preset['n_per_action'],
                                 max_iter=preset['max_iter'], progress=progress,
                                 tanh_max_iter=preset.get('tanh_max_iter'),
                                 runner=args.runner)
    _print_tables(result)
    s = result['summary']
    print(f"SNet beat both nets in {s['snet_beat_both']} of {s['runs']} runs")
    print(f"RFs contiguous in {s['rfs_contiguous']} of {s['runs']} runs")
    return result


def _cmd_size(args, progress):
    from snet_ros.experiments import size
    from snet_ros.experiments._common import FULL, QUICK
    preset = QUICK if args.quick else FULL
    result = size.run_size(args.protocol, sizes=tuple(args.sizes),
                           runs=args.runs or (1 if args.quick else preset['runs']),
                           seed=args.seed, environment=args.environment,
                           n_per_action=args.n_per_action or preset['n_per_action'],
                           max_iter=preset['max_iter'], progress=progress,
                           runner=args.runner)
    _print_tables(result)
    return result


def _cmd_environment(args, progress):
    from snet_ros.experiments import environment
    from snet_ros.experiments._common import FULL, QUICK
    preset = QUICK if args.quick else FULL
    kwargs = {}
    if args.environments:
        kwargs['environments'] = tuple(args.environments)
    result = environment.run_environment(
        runs=args.runs or (1 if args.quick else preset['runs']), seed=args.seed,
        n_per_action=args.n_per_action or preset['n_per_action'], max_iter=preset['max_iter'],
        progress=progress, runner=args.runner, **kwargs)
    _print_tables(result)
    return result


def _cmd_drone(args, progress):
    from snet_ros.experiments import drone
    from snet_ros.experiments._common import FULL, QUICK
    preset = QUICK if args.quick else FULL
    result = drone.run_drone(args.recording, sizes=tuple(args.sizes),
                             runs=args.runs or (1 if args.quick else preset['runs']),
                             seed=args.seed, max_iter=preset['max_iter'], progress=progress,
                             runner=args.runner)
    _print_tables(result)
    return result


def _cmd_report(args, progress):
    from snet_ros.experiments import report
    command = 'snet-experiment ' + ' '.join(sys.argv[1:]) if sys.argv[1:2] == ['report'] \
        else None
    out = report.make_report(args.out, quick=args.quick, runs=args.runs, seed=args.seed,
                             environment=args.environment, recording=args.recording,
                             progress=progress, command=command, runner=args.runner)
    print(f"report: {out['html']}")
    print(f"results: {out['json']}")
    print(f"took {out['wall_s']:.0f} s")
    for line in out.get('claims', ()):
        print(line)
    return None


_COMMANDS = {'compare': _cmd_compare, 'size': _cmd_size, 'environment': _cmd_environment,
             'drone': _cmd_drone, 'report': _cmd_report}


def main(args=None):
    """Entry point of ``snet-experiment``; returns the exit code."""
    from ._cli import command_line_args
    argv = command_line_args(args)
    parsed = build_parser().parse_args(argv)
    prog = f'snet-experiment {parsed.command}'
    try:
        _check_args(parsed)
        if parsed.jobs < 1:
            raise _BadOption(f'--jobs: must be >= 1, got {parsed.jobs}')
        _check_outputs(parsed)
    except _BadOption as err:
        _stderr(f'{prog}: error: {err}')
        return 2
    from snet_ros.core.parallel import TaskRunner
    from snet_ros.experiments._common import Progress
    log = ProgressLog()
    progress = Progress(log)
    t0 = time.perf_counter()
    try:
        with TaskRunner(parsed.jobs, parsed.scheduler, say=progress) as runner:
            parsed.runner = runner
            result = _COMMANDS[parsed.command](parsed, progress)
    except (ValueError, OSError) as err:
        log.fail()
        _stderr(f'{prog}: error: {" ".join(str(err).split())}')
        return 2
    except BaseException:
        log.fail()
        raise
    if result is not None:
        result.setdefault('settings', {})['command'] = 'snet-experiment ' + ' '.join(argv)
        result['settings']['wall_s'] = time.perf_counter() - t0
        result['settings']['workers'] = runner.describe()
        if getattr(parsed, 'json', None):
            try:
                _write_json(parsed.json, result)
            except OSError as err:
                # the run is finished: never lose it to a path that broke meanwhile
                log.fail()
                kept = _keep_results(result, parsed.command)
                _stderr(f'{prog}: error: cannot write --json {parsed.json} '
                        f'({" ".join(str(err).split())}); results kept in {kept}')
                return 2
            progress(f'wrote {parsed.json}')
    log.done()
    return 0


if __name__ == '__main__':
    sys.exit(main())
