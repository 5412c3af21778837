# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``snet-inspect model.npz --out DIR``: draw the maps of a saved SNet model.

Works on any file written by :meth:`snet_ros.core.model.SNet.save`, including the learner
node's (extra arrays and metadata are ignored, except a ``protocol`` entry ``'xy'``/``'rz'`` in
the user metadata, which labels the action grid). Writes PNGs and an ``index.html`` showing
them: the RF map with its Voronoi split, the RF overlap, the MF map (on the 9x9 action grid if
the model has 81 actions; over the motion axes of a MotionQuantiser, a dx/dy grid per dz/dyaw
bin, when the file embeds one, as replay's models do, or ``--quantiser`` names one, such as the
collector's; in id order otherwise), and for a few actions the flow map and the predictor
matrix ``P^q``.
"""

import html
import json
import os
from pathlib import Path
import shutil
import sys
import tempfile

import numpy as np

from ._cli import ArgumentParser, replace_folder

__all__ = ['main', 'inspect_model', 'pick_actions', 'OUTPUT_MARKER']

#: A folder snet-inspect wrote carries this file; only such a folder is replaced whole.
OUTPUT_MARKER = '.snet_inspect_output'


def pick_actions(n_actions, grid_shape=None, count=4):
    """Return a few action ids to draw: grid corners and edge middles, else evenly spaced ids."""
    if grid_shape is not None:
        rows, cols = grid_shape
        cells = [(rows - 1, cols - 1), (rows // 2, cols - 1), (rows - 1, cols // 2), (0, 0),
                 (rows // 2, 0), (0, cols // 2)]
        return [r * cols + c for r, c in cells[:count]]
    return sorted({int(v) for v in np.linspace(0, n_actions - 1, min(count, n_actions))})


def _action_label(q, protocol, grid_shape):
    if protocol is not None:
        params = protocol.action_params[q]
        return f'{q}: u = ({params[0]:g}, {params[1]:g})'
    if grid_shape is not None:
        return f'{q} (grid row {q // grid_shape[1]}, col {q % grid_shape[1]})'
    return str(q)


def load_any_model(path):
    """Read a batch model file or an ``OnlineSNet`` checkpoint; return ``(model, user)``.

    A batch file holds an ``SNet`` or a ``ResidualSNet`` (replay's ``model.npz`` is whichever
    validation chose); both have ``S_``, ``M_`` and ``predictors``.

    ``user`` is the extra metadata a batch file carries (an online checkpoint has none). The
    learner node writes either kind to its ``model_path``, depending on its mode.
    """
    from snet_ros.core.errors import ModelFileError
    from snet_ros.core.online import OnlineSNet
    from snet_ros.core.selection import load_model
    try:
        model, _, user = load_model(path, with_extras=True)
        return model, user
    except ModelFileError as batch_err:
        try:
            return OnlineSNet.load(path).to_snet(), {}
        except ModelFileError:
            raise batch_err from None


def _quantiser_bins(model_path, quantiser_path):
    """``(table, n_bins)`` of ``quantiser_path``, or of the quantiser the model embeds, or None."""
    from snet_ros.io.quantiser import MotionQuantiser
    if quantiser_path is not None:
        q = MotionQuantiser.load(quantiser_path)
        return q.coder_.table_, q.n_bins_
    from .replay import ReplayError, load_replay_model
    try:
        _, q, _ = load_replay_model(model_path)
    except (ReplayError, ValueError, KeyError, OSError):
        return None
    return q.coder_.table_, q.n_bins_


def _check_out(out, model_path):
    """Refuse an ``out`` whose replacement would delete what snet-inspect did not write."""
    from ._cli import output_problem
    out_real = Path(os.path.realpath(out))
    for inside, what in ((Path(os.path.realpath(model_path)), 'the model file'),
                         (Path(os.getcwd()).resolve(), 'the working directory')):
        if inside == out_real or out_real in inside.parents:
            msg = f'snet-inspect (--out): {out} holds {what}; choose a new folder'
            raise ValueError(msg)
    problem = output_problem(out, 'folder')
    if problem is not None:
        msg = f'snet-inspect (--out): {out} cannot be written: {problem}'
        raise ValueError(msg)
    if out_real.is_dir() and any(out_real.iterdir()) and not (out_real / OUTPUT_MARKER).is_file():
        msg = (f'snet-inspect (--out): {out} is a non-empty folder snet-inspect did not write '
               f'(no {OUTPUT_MARKER}); choose a new or empty folder')
        raise ValueError(msg)


def inspect_model(path, out_dir, actions=None, threshold=0.25, quantiser=None):
    """Draw the maps of the model at ``path`` into ``out_dir``; return the written paths.

    ``out_dir`` is written whole or not at all: the files go to a temporary folder beside it,
    which then replaces it. It must be new, empty, or an earlier snet-inspect output.

    ``quantiser`` (a :meth:`MotionQuantiser.save` file) lays the MF map out over its motion
    axes; by default the quantiser embedded in the model file is used, if any.

    Raises
    ------
    snet_ros.core.errors.ModelFileError
        If the file is neither a readable SNet model nor an OnlineSNet checkpoint, or its
        maps cannot be drawn (the message names the file).
    ValueError
        For out-of-range ``actions`` or an ``out_dir`` that may not be replaced.
    """
    from snet_ros.core.errors import ModelFileError
    from snet_ros.core.persistence import _umask
    model, user = load_any_model(path)
    out = Path(os.path.abspath(out_dir))
    n_actions = model.n_actions_
    grid_shape = (9, 9) if n_actions == 81 else None
    if actions is None:
        actions = pick_actions(n_actions, grid_shape)
    bad = [q for q in actions if not 0 <= int(q) < n_actions]
    if bad:
        msg = f'snet-inspect (--actions): ids {bad} out of range [0, {n_actions})'
        raise ValueError(msg)
    _check_out(out, path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f'.{out.name}.tmp-', dir=out.parent))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        (tmp / OUTPUT_MARKER).write_text('written by snet-inspect; replaced whole by the '
                                         'next snet-inspect to this folder\n')
        try:
            names = _draw(model, user, path, tmp, actions, threshold, quantiser)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as err:
            msg = f'{path}: cannot draw its maps: {" ".join(str(err).split())}'
            raise ModelFileError(msg) from err
        replace_folder(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return [out / name for name in names]


def _draw(model, user, path, out, actions, threshold, quantiser=None):
    """Write the PNGs and index.html of ``model`` into ``out``; return the file names."""
    from snet_ros.viz import figures, maps
    shape = model.retina_shape_
    S, M = model.S_, model.M_
    n_actions = model.n_actions_
    grid_shape = (9, 9) if n_actions == 81 else None
    protocol = None
    if grid_shape is not None and isinstance(user, dict) and user.get('protocol') in ('xy', 'rz'):
        from snet_ros.sim import get_protocol
        protocol = get_protocol(user['protocol'])
    written = []

    def save(name, fig_or_rgb, caption):
        p = out / name
        if isinstance(fig_or_rgb, np.ndarray):
            p.write_bytes(maps.encode_png(fig_or_rgb))
        else:
            figures.save_figure(fig_or_rgb, p, dpi=90)
        written.append((p, caption))

    save('rf_map.png', figures.rf_map_figure(S, shape, voronoi=True),
         'Receptive fields (argmax colour, Voronoi split of the centroids)')
    save('rf_overlap.png', maps.rf_overlap_map(S, shape, scale=16),
         'RF overlap: hue = blend of RF colours, brightness = total weight')
    axes = {}
    if protocol is not None:
        rows, cols = protocol.grid_shape
        g = protocol.action_params.reshape(rows, cols, 2)
        axes = dict(row_values=list(g[:, 0, 1]), col_values=list(g[0, :, 0]),
                    row_label=protocol.axis_labels[1], col_label=protocol.axis_labels[0])
    bins = None if protocol is not None else _quantiser_bins(path, quantiser)
    if bins is not None and M.shape[0] <= len(bins[0]) and len(bins[1]) <= 4:
        save('mf_map.png', maps.mf_axes_map(M, *bins),
             f'Movement fields over the motion axes (bins {list(map(int, bins[1]))}): a dx '
             '(across) by dy (down) grid per dz (down) and dyaw (across) bin')
    else:
        save('mf_map.png', figures.mf_map_figure(M, grid_shape, **axes),
             'Movement fields on the 9x9 action grid' if grid_shape else
             f'Movement fields of {n_actions} actions (no grid: id order)')
    for q in actions:
        q = int(q)
        Pq = model.predictors([q])[0]
        label = _action_label(q, protocol, grid_shape)
        vec = protocol.action_params[q] if protocol is not None and protocol.name == 'xy' \
            else None
        save(f'flow_action{q}.png',
             figures.flow_map_figure(S, Pq, shape, threshold=threshold, action_name=label,
                                     voronoi=True, action_vector=vec),
             f'Flow map, action {label} (links with P^q > {threshold:g})')
        save(f'predictor_action{q}.png',
             figures.predictor_matrix_figure(Pq, title=f'P^q, action {label}'),
             f'Predictor matrix, action {label}')
    if model.history_:
        save('training.png', figures.training_curves_figure(model.history_),
             'Training curves')
    info = {'file': str(path), 'n_sensors': int(S.shape[0]), 'n_motors': int(M.shape[1]),
            'n_actions': int(n_actions), 'retina_shape': list(shape),
            'n_iter': int(model.n_iter_), 'used_rfs': int(len(maps.used_rfs(S))),
            'rfs_contiguous': bool(maps.contiguous_rfs(S, shape)),
            'parameter_counts': model.parameter_counts()}
    body = ''.join(f'<figure><img src="{html.escape(p.name)}" alt="{html.escape(c)}">'
                   f'<figcaption>{html.escape(c)}</figcaption></figure>' for p, c in written)
    page = ('<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>snet-inspect: '
            f'{html.escape(Path(path).name)}</title><style>body{{font-family:sans-serif}}'
            'figure{display:inline-block;vertical-align:top;margin:0.5em}'
            'figcaption{font-size:0.8em;max-width:28em}</style></head><body>'
            f'<h1>{html.escape(Path(path).name)}</h1><pre>'
            f'{html.escape(json.dumps(info, indent=1))}</pre>{body}</body></html>')
    (out / 'index.html').write_text(page, encoding='utf-8')
    return [p.name for p, _ in written] + ['index.html']


def main(args=None):
    """Entry point of ``snet-inspect``; returns the exit code."""
    from ._cli import command_line_args
    argv = command_line_args(args)
    parser = ArgumentParser(prog='snet-inspect',
                                     description='Draw the maps of a saved SNet model (.npz).')
    parser.add_argument('model', help='model file written by SNet.save (or the learner node)')
    parser.add_argument('--out', required=True, help='output folder for PNGs and index.html')
    parser.add_argument('--actions', type=int, nargs='+', default=None,
                        help='action ids whose flow map and predictor to draw')
    parser.add_argument('--threshold', type=float, default=0.25,
                        help='flow-map link threshold on P^q entries (default 0.25)')
    parser.add_argument('--quantiser', default=None,
                        help="MotionQuantiser file (e.g. the collector's quantiser_path) to lay "
                        'the MF map out over the motion axes; default: the one the model '
                        'file embeds, if any')
    parsed = parser.parse_args(argv)
    from snet_ros.core.errors import ModelFileError
    try:
        paths = inspect_model(parsed.model, parsed.out, parsed.actions, parsed.threshold,
                              parsed.quantiser)
    except (ModelFileError, ValueError, OSError) as err:
        print(f'snet-inspect: error: {" ".join(str(err).split())}', file=sys.stderr)
        return 2
    for p in paths:
        print(p)
    return 0


if __name__ == '__main__':
    sys.exit(main())
