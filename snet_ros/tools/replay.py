# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Replay a recorded flight into triplets, trained SNets and baselines, and a report.

Usage::

    replay PATH [PATH ...] [--image-topic T] [--odom-topic T] [--dt 0.5] [--retina 15]
           [--bins 4] [--frame world|body] [--sensors 9 16] [--motors 9] [--out DIR] [--json]
           [--seed 0] [--pose-frame ned|enu] [--rate-hz HZ] [--max-iter N]
           [--jobs N | --scheduler ADDRESS] ...

(also ``ros2 run snet_ros replay`` and ``snet-replay``; ROS arguments are stripped).

Pipeline
--------
1. :func:`snet_ros.io.recordings.open_recording` streams frames and poses out of a ROS 1 bag,
   a ROS 2 bag (sqlite3 / mcap), a CSV log or an image folder with a pose file.
2. :func:`snet_ros.io.triplet_builder.build_triplets` pairs every frame with the frame ``--dt``
   later (``--pairs overlap``; ``chain``: each pair starts where the previous one ended),
   resizes them to the retina, interpolates the poses at both frame times and quantises
   ``(dx, dy, dz, dyaw)`` (``--frame body``: in the heading frame) with ``--bins`` 1-D k-means
   bins per axis (the collector's code, not a copy).
3. :func:`snet_ros.core.splits.split_overlapping` (:func:`~snet_ros.core.splits.split_blocks`
   for non-overlapping pairs) splits the time-ordered triplets into contiguous blocks for
   train / validation / test, purging the boundary triplets; the test set holds only
   non-overlapping pairs.
4. The forward-model candidates of :mod:`snet_ros.core.selection` (``--forms``: the paper's
   SNet and the residual SNet with each ``--sensors`` count, paper IV-G: 9 and 16, and the
   local residual model) and the baselines (linear and tanh NNet, identity, patch mean) are
   fitted; the iterative ones stop early on the validation set.
5. Everything is written into a temporary folder beside ``--out`` which is then renamed to
   ``--out``: a failed run leaves no half-written output.

Several recordings
------------------
``replay a.bag b.bag c.mcap`` replays each into its own folder ``replay_<name>`` (``<name>``
the file name without its extension, which must differ between the recordings); with
``--out DIR`` those folders are made inside ``DIR``. With one recording ``--out`` is the
output folder itself, as before. Every output folder obeys the rules of
:func:`check_out_folder`, checked for all of them before anything is read; a bad recording
stops the whole run before any folder is written.

``--jobs N`` reads the recordings and fits their models (every SNet size and baseline of
every recording is a task) on N worker processes with one BLAS thread each, ``--scheduler
ADDRESS`` on a Dask cluster (:class:`snet_ros.core.parallel.TaskRunner`). Each model keeps
its seed, so the results are those of ``--jobs 1``.

Output files
------------
``model.npz``: the forward-model candidate with the lowest validation RMSE (training RMSE
without a validation set), an SNet, ResidualSNet or LocalResidual, with the fitted quantiser
embedded (``extra_arrays['quantiser_npz']``, the bytes of a :meth:`MotionQuantiser.save` file;
read both with :func:`load_replay_model`);
``model_<k>.npz`` for every paper SNet, ``model_residual_<k>.npz``, ``model_local.npz``;
``quantiser.npz``; ``triplets.npz``; ``split.npz``; ``report.json``; ``rf_map_<tag>.png``,
``mf_map_<tag>.png``; ``rmse_map_<model>.png`` (per-pixel test RMSE, one
colour scale for all models).

Exit codes: 0 success, 2 bad input (one line on stderr naming the file and the problem),
1 an unexpected internal error, 130 interrupted.
"""

import argparse
import json
import os
from pathlib import Path
import shutil
import sys
import tempfile
import time

import numpy as np

from ._cli import ArgumentParser, ProgressLog, command_line_args, output_problem, replace_folder

__all__ = ['ReplayError', 'build_parser', 'load_replay_model', 'main', 'replay']


class ReplayError(Exception):
    """Bad input to the replay: the message is one line naming the file and the problem."""


# ---------------------------------------------------------------------------------------------
# command line

def build_parser():
    """Return the argparse parser of ``replay``."""
    parser = ArgumentParser(
        prog='replay', description='Turn a recorded flight into triplets, a trained SNet and a '
        'report (paper IV-G defaults).')
    parser.add_argument('path', type=Path, nargs='+',
                        help='ROS 1 .bag, ROS 2 bag folder / .mcap / .db3, .csv log, or image '
                        'folder with a pose .txt; several: each to its own output folder')
    rec = parser.add_argument_group('recording')
    rec.add_argument('--image-topic', help='image topic (bags; default: auto-pick)')
    rec.add_argument('--odom-topic', help='Odometry or Navdata topic (bags; default: auto-pick)')
    rec.add_argument('--pose-frame', choices=('ned', 'enu'),
                     help="world frame of a pose folder's pose file (default: ned)")
    rec.add_argument('--rate-hz', type=float, help='frame rate of a pose folder (default: 10)')
    tri = parser.add_argument_group('triplets')
    tri.add_argument('--dt', type=float, default=0.5, help='seconds between the frames of a '
                     'pair (0.5)')
    tri.add_argument('--retina', type=int, nargs='+', default=[15], metavar='N',
                     help='retina size: N (square) or H W (15)')
    tri.add_argument('--bins', type=int, default=4, help='k-means bins per motion axis (4)')
    tri.add_argument('--frame', choices=('world', 'body'), default='body',
                     help='frame of (dx, dy): body (the heading frame: a body-fixed camera '
                     'sees the same image motion for the same body move whatever the '
                     'heading) or world (the frame the poses come in) (body)')
    tri.add_argument('--pairs', choices=('overlap', 'chain'), default='overlap',
                     help='overlap: pair every frame with the frame dt later (about dt x fps '
                     'times the triplets; the test set keeps the non-overlapping ones); chain: '
                     'only non-overlapping pairs (overlap)')
    tri.add_argument('--max-overlap', type=int, default=5, metavar='K',
                     help='with --pairs overlap, at most about K pairs start per dt (a 30 fps '
                     'stream then gives 5x the non-overlapping pairs, not 15x) (5)')
    tri.add_argument('--interpolation', choices=('area', 'bilinear'), default='area',
                     help="resizing to the retina (area: the collector's anti-aliased "
                     "default; bilinear: the paper's literal choice)")
    fit = parser.add_argument_group('models')
    fit.add_argument('--sensors', type=int, nargs='+', default=[9, 16], metavar='K',
                     help='SNet receptive field counts (9 16)')
    fit.add_argument('--motors', type=int, default=9, help='SNet movement fields (9)')
    fit.add_argument('--forms', nargs='+', choices=('paper', 'residual', 'local'),
                     default=['paper', 'residual', 'local'],
                     help="forward-model forms to fit and choose among by validation RMSE: "
                     "paper (i1' = S^T P S i0), residual (i1' = i0 + S^T (P - Q) S i0), local "
                     "(i1' = i0 + move-weighted local filters of i0) (all)")
    fit.add_argument('--hidden', type=int, default=9, help='hidden units of the NNets (9)')
    fit.add_argument('--max-iter', type=int, default=None,
                     help='iteration cap of SNet and the tanh NNet (default: their own)')
    fit.add_argument('--no-baselines', action='store_true', help='fit only the SNets')
    fit.add_argument('--val-fraction', type=float, default=0.1, help='(0.1)')
    fit.add_argument('--test-fraction', type=float, default=0.2, help='(0.2)')
    fit.add_argument('--blocks', type=int, default=10, help='contiguous split blocks (10)')
    fit.add_argument('--seed', type=int, default=0, help='seeds k-means, split and models (0)')
    out = parser.add_argument_group('output')
    out.add_argument('--out', type=Path, default=None,
                     help='output folder (default: replay_<recording name>); a new or empty '
                     'folder, or one an earlier replay wrote (replaced whole). With several '
                     'recordings: the folder that holds their replay_<name> folders')
    out.add_argument('--json', action='store_true', help='print the report to stdout')
    out.add_argument('--quiet', action='store_true', help='no progress on stderr')
    out.add_argument('--debug', action='store_true', help='tracebacks for internal errors')
    work = parser.add_argument_group('workers')
    work.add_argument('--jobs', type=int, default=1, metavar='N',
                      help='worker processes for the recordings and models, one BLAS thread '
                      'each (1: in this process); results do not depend on it')
    work.add_argument('--scheduler', metavar='ADDRESS', default=None,
                      help='send the recordings and models to the Dask scheduler at ADDRESS '
                      '(tcp://host:8786); needs pip install snet_ros[cluster]')
    return parser


# Option ranges. The upper limits keep a typo from costing gigabytes or hours: 64x64 is the
# largest retina bench/bench_scaling.py measures (the solver's memory grows with the square
# of the pixel count), the paper's counts are 9-25 fields and 9 movement fields, and
# --bins b gives up to b**4 actions.
LIMITS = {'dt': (1e-6, 3600.0), 'rate_hz': (1e-3, 1e6), 'retina_pixels': (1, 64 * 64),
          'sensors': (1, 256), 'motors': (1, 256), 'hidden': (1, 4096), 'bins': (1, 16),
          'max_iter': (1, 10**7), 'blocks': (1, 10**4), 'seed': (0, 2**32 - 1)}


def _in_range(name, value, unit=''):
    lo, hi = LIMITS[name]
    if not lo <= value <= hi:  # also refuses NaN
        flag = '--' + name.replace('_', '-')
        raise ReplayError(f'{flag}: must be between {lo:g} and {hi:g}{unit}, got {value}')


def _check_opts(opts):
    _in_range('dt', opts.dt, ' s')
    if opts.rate_hz is not None:
        _in_range('rate_hz', opts.rate_hz, ' Hz')
    if len(opts.retina) not in (1, 2) or min(opts.retina) < 1:
        raise ReplayError(f'--retina: expected N or H W >= 1, got {opts.retina}')
    rows, cols = (opts.retina * 2)[:2]
    n_pixels = rows * cols
    if n_pixels > LIMITS['retina_pixels'][1]:
        raise ReplayError(f'--retina: {rows}x{cols} = {n_pixels} pixels, more than the limit '
                          f'of {LIMITS["retina_pixels"][1]} (64x64)')
    for name in ('bins', 'motors', 'hidden', 'max_iter', 'blocks', 'seed'):
        if getattr(opts, name) is not None:
            _in_range(name, getattr(opts, name))
    for k in opts.sensors:
        if k > n_pixels:
            # each receptive field needs pixels of its own; SNet cannot fit more fields
            raise ReplayError(f"--sensors {k}: at most the retina's {n_pixels} pixels "
                              f'({rows}x{cols}); use a larger --retina or fewer sensors')
        _in_range('sensors', k)
    val, test = opts.val_fraction, opts.test_fraction
    if not 0.0 <= val < 1.0:
        raise ReplayError(f'--val-fraction: must be in [0, 1), got {val}')
    if not 0.0 < test < 1.0:
        raise ReplayError(f'--test-fraction: must be in (0, 1), got {test}')
    if not val + test < 1.0:
        raise ReplayError(f'--test-fraction: --val-fraction {val:g} + --test-fraction {test:g} '
                          'must be below 1, leaving triplets to train on')
    if getattr(opts, 'max_overlap', None) is not None and not 1 <= opts.max_overlap <= 100:
        raise ReplayError(f'--max-overlap: must be in 1..100, got {opts.max_overlap}')
    if getattr(opts, 'jobs', 1) < 1:
        raise ReplayError(f'--jobs: must be >= 1, got {opts.jobs}')


# ---------------------------------------------------------------------------------------------
# recording -> triplets

class _Progress:
    """Time-stamped progress lines through a :class:`ProgressLog` (held 10 s on a pipe)."""

    def __init__(self, quiet):
        self.log = ProgressLog(quiet)
        self.start = time.perf_counter()

    def __call__(self, text):
        self.log(f'[replay {time.perf_counter() - self.start:6.1f} s] {text}')


class _FrameTimes:
    """Pass frames through, keeping the count, first/last time and the smallest/largest step."""

    def __init__(self, frames):
        self.frames = frames
        self.n = 0
        self.first = self.last = None
        self.min_step = self.max_step = None

    def __iter__(self):
        for t_ns, image in self.frames:
            t = int(t_ns)
            if self.last is not None:
                step = t - self.last
                self.min_step = step if self.min_step is None else min(self.min_step, step)
                self.max_step = step if self.max_step is None else max(self.max_step, step)
            else:
                self.first = t
            self.last = t
            self.n += 1
            yield t_ns, image


def _why_no_triplets(path, frames, poses, stats, dt_s, tol_s, gap_factor):
    """One sentence on why no triplet could be formed, with what would help."""
    if frames.n == 0:
        return 'the image stream has no frames'
    if frames.n == 1:
        return 'the image stream has only 1 frame; a triplet needs two frames dt apart'
    span = (frames.last - frames.first) / 1e9
    period = (frames.last - frames.first) / (frames.n - 1) / 1e9
    if span < dt_s - tol_s:
        return (f'the {frames.n} frames span only {span:.3f} s, less than --dt {dt_s:g} s, so '
                f'no two frames are dt apart; try --dt {max(span, period):.3g} or less')
    if stats.n_gaps and not stats.n_pairs:
        return (f'consecutive frames are {frames.min_step / 1e9:.3g}-{frames.max_step / 1e9:.3g} '
                f's apart, more than {gap_factor:g} x --dt = {gap_factor * dt_s:.3g} s, so every '
                f'pair breaks as a gap; try --dt {frames.max_step / 1e9:.3g} or more')
    if stats.n_pairs and stats.n_no_pose == stats.n_pairs:
        if not poses:
            return f'{stats.n_pairs} frame pairs but the motion stream has no poses'
        p0, p1 = poses[0].t_ns, poses[-1].t_ns
        return (f'{stats.n_pairs} frame pairs, but none has poses around both of its frames '
                f'(frames {(frames.first - p0) / 1e9:+.3f}..{(frames.last - p0) / 1e9:+.3f} s, '
                f'poses 0..{(p1 - p0) / 1e9:.3f} s relative to the first pose, '
                f'{len(poses)} poses; pose gaps over 0.5 s are not interpolated)')
    return f'builder counters {stats.as_dict()}'


def _single_path(path):
    """``path``, or the one element of a list of paths (``parse_args`` gives a list)."""
    if isinstance(path, (list, tuple)):
        if len(path) != 1:
            msg = f'expected one recording, got {len(path)}'
            raise ReplayError(msg)
        return Path(path[0])
    return Path(path)


def _for_recording(opts, path):
    """Copy ``opts`` for the one recording ``path``."""
    return argparse.Namespace(**{**vars(opts), 'path': Path(path)})


def _open(opts):
    from snet_ros.io.recordings import open_recording
    kwargs = {}
    if opts.pose_frame is not None:
        kwargs['frame'] = opts.pose_frame
    if opts.rate_hz is not None:
        kwargs['rate_hz'] = opts.rate_hz
    return open_recording(opts.path, image_topic=opts.image_topic, odom_topic=opts.odom_topic,
                          **kwargs)


def _recording_info(rec):
    info = {'path': str(rec.path), 'kind': rec.kind, 'image_topic': rec.image_topic,
            'motion_topic': rec.motion_topic, 'picked': dict(rec.picked),
            'topics': dict(rec.topics), 'duration_s': float(rec.duration_s),
            'n_images': rec.n_images}
    for name in ('ros_version', 'motion_type'):
        if getattr(rec, name, None) is not None:
            info[name] = getattr(rec, name)
    return info


def load_triplets(opts, progress=None):
    """Stream the recording of ``opts`` into triplets.

    Returns
    -------
    triplets : Triplets
    quantiser : MotionQuantiser
    stats : BuilderStats
    info : dict
        The recording's topics, picks and what was read.

    Raises
    ------
    ReplayError
        For every bad input, and when no triplet can be formed (saying why).
    """
    from snet_ros.io.errors import StreamError
    from snet_ros.io.recordings import RecordingError
    from snet_ros.io.triplet_builder import build_triplets

    opts = _for_recording(opts, _single_path(opts.path))
    progress = progress or (lambda text: None)
    retina = tuple(opts.retina) * 2 if len(opts.retina) == 1 else tuple(opts.retina)
    tol_s, gap_factor = 0.02 * opts.dt, 2.0
    try:
        with _open(opts) as rec:
            info = _recording_info(rec)
            for role, note in rec.picked.items():
                progress(f'{role}: {note}')
            poses = list(rec.poses())
            progress(f'{len(poses)} poses read')
            frames = _FrameTimes(rec.images())
            try:
                triplets, quantiser, stats = build_triplets(
                    frames, poses, retina_shape=retina, dt_s=opts.dt, n_bins=opts.bins,
                    frame=opts.frame, random_state=opts.seed, return_stats=True,
                    tolerance_s=tol_s, max_gap_factor=gap_factor,
                    interpolation=opts.interpolation,
                    overlap=(int(getattr(opts, 'max_overlap', 5))
                             if getattr(opts, 'pairs', 'chain') == 'overlap' else False))
            except StreamError as err:
                if 'no triplets could be built' not in str(err):
                    raise
                stats = _stats_from_message(err)
                why = _why_no_triplets(opts.path, frames, poses, stats, opts.dt, tol_s,
                                       gap_factor)
                msg = f'{opts.path}: no triplet can be formed at --dt {opts.dt:g} s: {why}'
                raise ReplayError(msg) from err
    except RecordingError as err:
        raise ReplayError(str(err)) from err
    except StreamError as err:
        raise ReplayError(f'{opts.path}: {err}') from err
    info['n_frames_read'] = frames.n
    progress(f'{frames.n} frames read; {len(triplets)} triplets, {quantiser.n_actions_} '
             f'actions (bins per axis {quantiser.n_bins_.tolist()})')
    return triplets, quantiser, stats, info


class _CountersOnly:
    def __init__(self, counters):
        self.__dict__.update(counters)
        self._counters = counters

    def as_dict(self):
        return dict(self._counters)


def _stats_from_message(err):
    """build_triplets puts its counters in the error text; read them back (dict literal)."""
    import ast
    text = str(err)
    try:
        counters = ast.literal_eval(text[text.index('{'):text.rindex('}') + 1])
    except (ValueError, SyntaxError):
        counters = {}
    defaults = {'n_pairs': 0, 'n_gaps': 0, 'n_no_pose': 0}
    return _CountersOnly({**defaults, **counters})


# ---------------------------------------------------------------------------------------------
# models

def _make_models(opts, n_actions, retina):
    from snet_ros.core.baselines import IdentityPredictor, LinearNNet, PatchMeanPredictor, TanhNNet
    from snet_ros.core.selection import make_candidates
    cap = {} if opts.max_iter is None else {'max_iter': opts.max_iter}
    models = make_candidates(opts.sensors, opts.motors, n_actions=n_actions, retina_shape=retina,
                             random_state=opts.seed, max_iter=opts.max_iter,
                             forms=getattr(opts, 'forms', ('paper', 'residual', 'local')))
    if not opts.no_baselines:
        models['linear_nnet'] = LinearNNet(n_hidden=opts.hidden, n_actions=n_actions)
        models['tanh_nnet'] = TanhNNet(n_hidden=opts.hidden, n_actions=n_actions,
                                       random_state=opts.seed, **cap)
        models['identity'] = IdentityPredictor(n_actions=n_actions)
        models['patch_mean'] = PatchMeanPredictor(n_actions=n_actions)
    return models


def _is_snet(name):
    """Tell whether ``name`` is a forward-model candidate (paper SNet, residual SNet, local)."""
    return name.startswith(('snet_', 'residual_')) or name == 'local'


def _check_some_snet(models, results, path):
    """Raise ReplayError when no forward model could be fitted: a run without one fails."""
    if any(_is_snet(name) for name in models):
        return
    why = '; '.join(f'{name}: {res["error"]}' for name, res in results.items()
                    if _is_snet(name) and 'error' in res)
    raise ReplayError(f'{path}: no SNet could be fitted ({why or "none was asked for"})')


def _fit_one(triplets, split, opts, name, action_motion, say):
    """Fit the model ``name`` of :func:`_make_models`; return ``(model or None, result)``.

    A task of :class:`snet_ros.core.parallel.TaskRunner`: it may run in a worker process.
    ``action_motion`` (n_actions, k), the move behind each id, feeds the residual and local
    forms (:func:`snet_ros.core.selection.fit_candidates`).
    """
    from snet_ros.core.selection import fit_candidates
    sets = {set_name: triplets.subset(idx) for set_name, idx in
            (('train', split.train), ('val', split.val), ('test', split.test)) if idx.size}
    val = sets['val'].as_fit_args() if 'val' in sets else None
    test = sets['test'].as_fit_args() if 'test' in sets else None
    model = _make_models(opts, triplets.n_actions, triplets.retina_shape)[name]
    _, results = fit_candidates({name: model}, sets['train'].as_fit_args(), val,
                                action_motion=action_motion, evaluate={'test': test})
    res = results[name]
    if 'error' in res:
        say(f'{name}: fit failed: {res["error"]}')
        return None, res
    if not _is_snet(name):
        res.pop('form', None)
        res.pop('best_iter', None)
    res['parameter_counts'] = model.parameter_counts()
    test_rmse = res['test_rmse']
    say(f'{name}: train RMSE {res["train_rmse"]:.4f}, test RMSE '
        f'{"n/a" if test_rmse is None else format(test_rmse, ".4f")} '
        f'({res["n_iter"]} iterations, {res["fit_time_s"]:.1f} s)')
    return model, res


def fit_models(triplets, split, opts, progress=None, runner=None, action_motion=None):
    """Fit every model on ``split.train`` (early stopping on ``split.val``); score all sets.

    ``runner`` (:class:`snet_ros.core.parallel.TaskRunner`) fits the models as independent
    tasks; default: one after another in this process. ``action_motion`` (n_actions, k), the
    move behind each id (the quantiser's centres), feeds the residual SNets' movement fields;
    if None it is the mean move of each id's triplets.

    Returns
    -------
    models : dict of str to fitted estimator
        Models whose fit failed are left out.
    results : dict of str to dict
        Per model: ``train_rmse``, ``val_rmse``, ``test_rmse`` (None for an empty set),
        ``fit_time_s``, ``n_iter``, ``parameter_counts``, ``warnings`` (or ``error``).
    """
    from snet_ros.core.parallel import TaskRunner
    from snet_ros.core.residual import action_motion_from
    progress = progress or (lambda text: None)
    runner = runner if runner is not None else TaskRunner()
    if action_motion is None and triplets.motion is not None:
        action_motion = action_motion_from(triplets.motion, triplets.actions,
                                           triplets.n_actions)
    names = list(_make_models(opts, triplets.n_actions, triplets.retina_shape))
    outputs = runner.map(_fit_one, [(triplets, split, opts, name, action_motion)
                                    for name in names], say=progress)
    fitted, results = {}, {}
    for name, (model, res) in zip(names, outputs):
        results[name] = res
        if model is not None:
            fitted[name] = model
    return fitted, results


# ---------------------------------------------------------------------------------------------
# output

def _quantiser_bytes(quantiser, folder):
    path = Path(folder) / 'quantiser.npz'
    quantiser.save(path)
    return path, np.frombuffer(path.read_bytes(), dtype=np.uint8)


def load_replay_model(path):
    """Read a replay ``model.npz``: return ``(model, MotionQuantiser, user extra dict)``.

    The model is an :class:`~snet_ros.core.model.SNet` or a
    :class:`~snet_ros.core.residual.ResidualSNet`, whichever validation chose.
    """
    from snet_ros.core.selection import load_model
    from snet_ros.io.quantiser import MotionQuantiser
    model, arrays, extra = load_model(path, with_extras=True)
    raw = arrays.get('quantiser_npz')
    if raw is None:
        msg = f'{path}: has no embedded quantiser (not written by replay)'
        raise ReplayError(msg)
    with tempfile.TemporaryDirectory() as tmp:
        qpath = Path(tmp) / 'quantiser.npz'
        qpath.write_bytes(np.asarray(raw, dtype=np.uint8).tobytes())
        quantiser = MotionQuantiser.load(qpath)
    return model, quantiser, extra


def _write_png(path, rgb):
    from snet_ros.core.persistence import write_bytes_atomic
    from snet_ros.viz.maps import encode_png
    write_bytes_atomic(path, encode_png(rgb))


def _write_outputs(folder, triplets, quantiser, split, models, results, report):
    """Write every file into ``folder`` (a fresh temporary folder); return the file names."""
    from snet_ros.core.metrics import rmse_per_pixel
    from snet_ros.core.persistence import write_bytes_atomic
    from snet_ros.viz.maps import mf_map_of_moves, rf_map, rmse_map_image

    folder = Path(folder)
    _, qbytes = _quantiser_bytes(quantiser, folder)
    triplets.save(folder / 'triplets.npz', extra={'split': split.as_dict()})
    np.savez(folder / 'split.npz', train=split.train, val=split.val, test=split.test,
             purged=split.purged)
    from snet_ros.core.selection import select_best
    snets = {name: m for name, m in models.items() if _is_snet(name)}
    best, key = select_best(results, names=snets)
    for name, model in snets.items():
        # the paper's SNets keep their file names (model_9.npz); the others carry their form
        tag = str(model.n_sensors) if name.startswith('snet_') else name
        user = {'model': name, 'quantiser': 'extra_arrays quantiser_npz',
                'settings': report['settings'], 'recording': report['recording']['path']}
        model.save(folder / f'model_{tag}.npz', extra_arrays={'quantiser_npz': qbytes},
                   extra=user)
        if name == best:
            shutil.copyfile(folder / f'model_{tag}.npz', folder / 'model.npz')
        _write_png(folder / f'rf_map_{tag}.png', rf_map(model.S_, triplets.retina_shape))
        mf = mf_map_of_moves(model.M_, quantiser.coder_.table_, quantiser.n_bins_)
        _write_png(folder / f'mf_map_{tag}.png', mf)
    report['model_file'] = None if best is None else {
        'file': 'model.npz', 'model': best, 'form': results[best].get('form'),
        'chosen_by': f'lowest {key} among the SNet candidates'}
    eval_set = split.test if len(split.test) else split.train
    data = triplets.subset(eval_set)
    maps = {name: rmse_per_pixel(model.predict(data.I0, data.actions), data.I1)
            for name, model in models.items()}
    vmax = max((float(v.max()) for v in maps.values()), default=1.0) or 1.0
    for name, per_pixel in maps.items():
        _write_png(folder / f'rmse_map_{name}.png',
                   rmse_map_image(per_pixel, triplets.retina_shape, vmax=vmax))
    report['rmse_maps'] = {'set': 'test' if len(split.test) else 'train', 'vmin': 0.0,
                           'vmax': vmax}
    report['files'] = sorted(p.name for p in folder.iterdir()) + ['report.json']
    write_bytes_atomic(folder / 'report.json',
                       (json.dumps(report, indent=2, default=_json_default) + '\n').encode())
    return report['files']


def _json_default(value):
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


# A folder replay wrote carries this file; only such a folder may be replaced whole.
OUTPUT_MARKER = '.snet_replay_output'


def _is_within(path, folder):
    """Return True if ``path`` is ``folder`` or lies anywhere below it (both resolved)."""
    return path == folder or folder in path.parents


def check_out_folder(out, inputs, cwd=None):
    """Refuse an ``--out`` whose replacement would delete anything replay did not write.

    ``out`` is replaced whole at the end of a run, so it must not equal or contain an input
    recording or the working directory, and an existing non-empty ``out`` must carry
    :data:`OUTPUT_MARKER` (it was written by an earlier replay).

    Parameters
    ----------
    out : Path
        The output folder.
    inputs : iterable of Path
        The recordings the run reads.
    cwd : Path, optional
        The working directory (default: :func:`os.getcwd`).

    Raises
    ------
    ReplayError
        Naming ``out`` and what it would delete.
    """
    out_real = Path(os.path.realpath(out))
    cwd_real = Path(os.path.realpath(cwd if cwd is not None else os.getcwd()))
    for path in inputs:
        path_real = Path(os.path.realpath(path))
        if _is_within(path_real, out_real):
            raise ReplayError(f'{out}: --out holds the input {path}; replacing it would delete '
                              'the recording (choose a new folder)')
    if _is_within(cwd_real, out_real):
        raise ReplayError(f'{out}: --out is the working directory or lies above it; replacing '
                          'it would delete your files (choose a new folder)')
    if out_real.exists():
        if not out_real.is_dir():
            raise ReplayError(f'{out}: --out exists and is not a folder')
        if any(out_real.iterdir()) and not (out_real / OUTPUT_MARKER).is_file():
            raise ReplayError(f'{out}: --out is a non-empty folder that replay did not write '
                              f'(no {OUTPUT_MARKER}); choose a new or empty folder')


def _publish(tmp, out):
    """Move the finished folder ``tmp`` to ``out``, replacing an old replay output whole."""
    if out.exists() and not out.is_dir():
        raise ReplayError(f'{out}: --out exists and is not a folder')
    if out.exists() and any(out.iterdir()) and not (out / OUTPUT_MARKER).is_file():
        # Checked before the run too; repeated in case the folder changed during the fit.
        raise ReplayError(f'{out}: --out is a non-empty folder that replay did not write '
                          f'(no {OUTPUT_MARKER}); nothing was replaced')
    replace_folder(tmp, out)


def _check_out_writable(out):
    """Refuse, before any work, an ``--out`` that cannot be created or written."""
    problem = output_problem(out, 'folder')
    if problem is not None:
        raise ReplayError(f'{out}: --out cannot be written: {problem}')


def _write_and_publish(out, triplets, quantiser, split, models, results, report):
    """Write every output into a temporary folder beside ``out``, then move it to ``out``."""
    from snet_ros.core.persistence import _umask
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f'.{out.name}.tmp-', dir=parent))
    try:
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700; the output is the user's
        (tmp / OUTPUT_MARKER).write_text('written by snet_ros replay; this folder is '
                                         'replaced whole by the next replay to it\n')
        _write_outputs(tmp, triplets, quantiser, split, models, results, report)
        _publish(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


# ---------------------------------------------------------------------------------------------
# driver

def out_folders(paths, out=None):
    """Return the output folder of each recording (absolute paths), in order.

    One recording: ``out`` itself (default ``replay_<stem>``). Several: ``out/replay_<stem>``
    (default: in the working directory); the stems must differ.

    Raises
    ------
    ReplayError
        If two recordings would share an output folder.
    """
    paths = [Path(p) for p in paths]
    if len(paths) == 1:
        folder = out if out is not None else Path(f'replay_{paths[0].stem}')
        return [Path(os.path.abspath(folder))]
    parent = Path(os.path.abspath(out if out is not None else '.'))
    folders, seen = [], {}
    for path in paths:
        folder = parent / f'replay_{path.stem}'
        if folder in seen:
            raise ReplayError(f'{path}: its output folder {folder} is also that of '
                              f'{seen[folder]}; replay recordings with different names, or '
                              'one at a time with their own --out')
        seen[folder] = path
        folders.append(folder)
    return folders


def _load_one(opts, say):
    """Read one recording into triplets (a TaskRunner task); ``(triplets, ..., seconds)``."""
    start = time.perf_counter()
    triplets, quantiser, stats, info = load_triplets(opts, say)
    return triplets, quantiser, stats.as_dict(), info, time.perf_counter() - start


def _prefixed(progress, prefix):
    return progress if not prefix else (lambda text: progress(prefix + text))


def replay(opts, progress=None, runner=None):
    """Run the whole replay for parsed ``opts``; return the report (dict).

    With several recordings in ``opts.path`` the list of their reports, in order (see
    "Several recordings" above). ``runner`` (:class:`snet_ros.core.parallel.TaskRunner`)
    reads the recordings and fits the models; default: one after another in this process.

    Raises
    ------
    ReplayError
        For bad input; nothing is written then.
    """
    from snet_ros import __version__
    from snet_ros.core.parallel import TaskRunner
    from snet_ros.core.splits import split_blocks, split_overlapping

    progress = progress or (lambda text: None)
    runner = runner if runner is not None else TaskRunner()
    start = time.perf_counter()
    _check_opts(opts)
    paths = list(opts.path) if isinstance(opts.path, (list, tuple)) else [opts.path]
    folders = out_folders(paths, opts.out)
    for folder in folders:
        check_out_folder(folder, paths)
        _check_out_writable(folder)
    per = [_for_recording(opts, path) for path in paths]
    prefixes = [''] if len(paths) == 1 else [f'{Path(p).name}: ' for p in paths]
    loaded = []
    # a bad recording raises here, before any model is fitted or folder written
    for k, out in enumerate(runner.map(_load_one, [(o,) for o in per], say=progress)):
        loaded.append(out)
    jobs, splits = [], []
    for k, (o, (triplets, quantiser, _, _, _)) in enumerate(zip(per, loaded)):
        if triplets.on_chain is not None and not np.all(triplets.on_chain):
            # overlapping pairs: no frame in two sets, the test set the non-overlapping pairs
            split = split_overlapping(triplets.start_ns, triplets.stamps_ns, triplets.on_chain,
                                      o.blocks, o.val_fraction, o.test_fraction, o.seed)
        else:
            split = split_blocks(len(triplets), o.blocks, o.val_fraction, o.test_fraction,
                                 o.seed)
        splits.append(split)
        _prefixed(progress, prefixes[k])(f'split: {split.note}')
        names = list(_make_models(o, triplets.n_actions, triplets.retina_shape))
        moves = quantiser.action_motions()
        jobs += [(k, name, (triplets, split, o, name, moves)) for name in names]
    fits = runner.map(_fit_one, [args for _, _, args in jobs], say=progress)
    reports = []
    for k, (o, out, split) in enumerate(zip(per, folders, splits)):
        triplets, quantiser, stats, info, t_read = loaded[k]
        models, results = {}, {}
        for (owner, name, _), (model, res) in zip(jobs, fits):
            if owner == k:
                results[name] = res
                if model is not None:
                    models[name] = model
        _check_some_snet(models, results, paths[k])
        reports.append(_finish(o, out, triplets, quantiser, stats, info, t_read, split,
                               models, results, __version__, start,
                               _prefixed(progress, prefixes[k])))
    return reports[0] if len(reports) == 1 else reports


def _finish(opts, out, triplets, quantiser, stats, info, t_read, split, models, results,
            version, start, progress):
    """Build the report of one recording and publish its folder ``out``; return the report."""
    settings = {'dt_s': opts.dt, 'retina_shape': list(triplets.retina_shape),
                'n_bins': opts.bins, 'frame': opts.frame, 'interpolation': opts.interpolation,
                'pairs': opts.pairs, 'max_overlap': opts.max_overlap, 'forms': list(opts.forms),
                'sensors': list(dict.fromkeys(opts.sensors)), 'motors': opts.motors,
                'hidden': opts.hidden, 'max_iter': opts.max_iter, 'seed': opts.seed,
                'pose_frame': opts.pose_frame, 'rate_hz': opts.rate_hz,
                'val_fraction': opts.val_fraction, 'test_fraction': opts.test_fraction,
                'blocks': opts.blocks}
    report = {
        'recording': info, 'settings': settings,
        'n_triplets': len(triplets), 'n_actions': int(quantiser.n_actions_),
        'n_non_overlapping': int(len(triplets) if triplets.on_chain is None
                                 else np.count_nonzero(triplets.on_chain)),
        'n_actions_used': int(np.unique(triplets.actions).size),
        'bins_per_axis': quantiser.n_bins_.tolist(),
        'motion_range': {'min': triplets.motion.min(axis=0).tolist(),
                         'max': triplets.motion.max(axis=0).tolist(),
                         'axes': ['dx', 'dy', 'dz', 'dyaw']},
        'builder_stats': stats, 'split': split.as_dict(), 'models': results,
        'snet_ros_version': version,
        'timing_s': {'read_and_triplets': round(t_read, 3)},
    }
    report['out'] = str(out)
    report['timing_s']['total'] = round(time.perf_counter() - start, 3)
    try:
        _write_and_publish(out, triplets, quantiser, split, models, results, report)
    except OSError as err:
        raise ReplayError(f'{out}: cannot write the output ({err}); nothing was '
                          'written') from err
    progress(f'wrote {out} ({len(report["files"])} files)')
    return report


def main(args=None):
    """Entry point of ``replay`` / ``snet-replay``; returns the exit code."""
    argv = command_line_args(args)
    parser = build_parser()
    opts = parser.parse_args(argv)
    progress = _Progress(opts.quiet)
    from snet_ros.core.parallel import TaskRunner, WorkerSetupError
    try:
        with TaskRunner(max(1, opts.jobs), opts.scheduler) as runner:
            report = replay(opts, progress, runner)
    except (ReplayError, WorkerSetupError) as err:
        progress.log.fail()
        print(f'replay: error: {" ".join(str(err).split())}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        progress.log.fail()
        print('replay: interrupted; nothing written', file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - one line unless --debug
        progress.log.fail()
        if opts.debug:
            raise
        print(f'replay: internal error ({type(err).__name__}): {" ".join(str(err).split())} '
              f'(rerun with --debug for the traceback)', file=sys.stderr)
        return 1
    progress.log.done()
    if opts.json:
        print(json.dumps(report, indent=2, default=_json_default))
    return 0


if __name__ == '__main__':
    sys.exit(main())
