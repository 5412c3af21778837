# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""One self-contained HTML report of all the paper's experiments (``snet-experiment report``).

:func:`make_report` runs the experiments (compare XY and RZ, ExpSize, environment type, drone),
writes ``results.json`` and renders ``report.html`` from those results alone
(:func:`render_html`): tables from :mod:`snet_ros.experiments.tables`, figures from
:mod:`snet_ros.viz` embedded as base64 PNG data URIs, no external resources.

``results['claims']`` holds the paper's qualitative claims measured on the compare runs of both
protocols (:func:`snet_ros.experiments.claims.compare_claims`), and the drone result the flight
path of its recording (``track``, :func:`snet_ros.experiments.flight.flight_track`, Fig. 13).
"""

import base64
import datetime
import html
import json
from pathlib import Path
import platform
import time

import numpy as np

from snet_ros.core.persistence import write_bytes_atomic
from snet_ros.sim import get_protocol
from snet_ros.viz import figures, maps

from . import claims, compare, drone, flight, size, tables
from . import environment as environment_exp
from ._common import FULL, Progress, package_version

__all__ = ['QUICK_REPORT', 'FULL_REPORT', 'run_all', 'render_html', 'make_report',
           'report_figures']

#: Sizes of ``report --quick``: about 45 s of CPU, so under 5 minutes of wall time even on a
#: 2-core machine shared with several other jobs.
QUICK_REPORT = {'compare': {'runs': 2, 'n_per_action': 15, 'max_iter': 30,
                            'tanh_max_iter': 100, 'env_size': 512},
                'size': {'runs': 1, 'n_per_action': 10, 'max_iter': 20, 'env_size': 512},
                'environment': {'runs': 1, 'n_per_action': 8, 'max_iter': 15, 'env_size': 256},
                'drone': {'runs': 1, 'max_iter': 20}}
FULL_REPORT = {'compare': {'runs': FULL['runs'], 'n_per_action': FULL['n_per_action'],
                           'max_iter': FULL['max_iter']},
               'size': {'runs': FULL['runs'], 'n_per_action': FULL['n_per_action'],
                        'max_iter': FULL['max_iter']},
               'environment': {'runs': FULL['runs'], 'n_per_action': FULL['n_per_action'],
                               'max_iter': FULL['max_iter']},
               'drone': {'runs': FULL['runs'], 'max_iter': FULL['max_iter']}}


def run_all(quick=False, runs=None, seed=0, environment='texture', recording=None,
            progress=None, plan=None, runner=None):
    """Run every experiment; return the results dict that the report is made from.

    ``plan`` (like :data:`QUICK_REPORT`) overrides the sizes; a failing drone experiment (no
    recording) is recorded as ``{'skipped': reason}``. ``runner``
    (:class:`snet_ros.core.parallel.TaskRunner`) runs each experiment's fits (default: in this
    process, one after another).
    """
    progress = progress if isinstance(progress, Progress) else Progress(progress)
    if plan is None:
        plan = QUICK_REPORT if quick else FULL_REPORT
    plan = {k: dict(v) for k, v in plan.items()}
    if runs is not None:
        for v in plan.values():
            v['runs'] = int(runs)
    results = {}
    for prot in ('xy', 'rz'):
        results[f'compare_{prot}'] = compare.run_compare(
            prot, seed=seed, environment=environment, progress=progress, runner=runner,
            **plan['compare'])
    results['size'] = size.run_size('xy', seed=seed, environment=environment,
                                    progress=progress, runner=runner, **plan['size'])
    results['environment'] = environment_exp.run_environment(
        seed=seed, progress=progress, runner=runner, **plan['environment'])
    try:
        results['drone'] = drone.run_drone(recording, seed=seed, progress=progress,
                                           runner=runner, **plan['drone'])
    except ValueError as err:
        progress(f'drone: skipped ({err})')
        results['drone'] = {'experiment': 'drone', 'skipped': str(err)}
    if 'skipped' not in results['drone']:
        try:
            results['drone']['track'] = flight.flight_track(
                results['drone']['settings']['recording'])
        except ValueError as err:
            progress(f'drone: no flight path ({err})')
    progress("claims: measuring the paper's qualitative claims on the compare runs")
    results['claims'] = claims.compare_claims(results['compare_xy'], results['compare_rz'],
                                              random_state=seed)
    results['plan'] = plan
    return results


# -- figures ---------------------------------------------------------------------------------

def _png(fig_or_rgb, dpi=80):
    if isinstance(fig_or_rgb, np.ndarray):
        data = maps.encode_png(fig_or_rgb)
    else:
        data = figures.figure_png_bytes(fig_or_rgb, dpi=dpi)
    return 'data:image/png;base64,' + base64.b64encode(data).decode('ascii')


def _grid_axes(prot):
    """Tick values and labels of the action grid of a protocol (rows, cols)."""
    rows, cols = prot.grid_shape
    grid = prot.action_params.reshape(rows, cols, 2)
    return dict(row_values=list(grid[:, 0, 1]), col_values=list(grid[0, :, 0]),
                row_label=prot.axis_labels[1], col_label=prot.axis_labels[0])


def _compare_figures(res, n_flow_maps=None):
    prot = get_protocol(res['settings']['protocol'])
    ex = res['example']
    shape = tuple(ex['retina_shape'])
    S, M, P = (np.asarray(ex[k]) for k in ('S', 'M', 'P'))
    name = {'xy': 'ExpXY', 'rz': 'ExpRZ'}[prot.name]
    out = []
    box = {k: v['rmse_runs'] for k, v in res['models'].items()}
    out.append((f'Fig. 4 ({name}): test RMSE over runs',
                _png(figures.rmse_boxplot_figure(box, title=f'{name}: RMSE over runs'))))
    out.append((f'Fig. 5 ({name}): RMSE per pixel, mean over runs',
                _png(figures.rmse_maps_figure(res['per_pixel_rmse'], shape,
                                              title=f'{name}: RMSE per pixel'))))
    out.append((f'Fig. 6 ({name}): receptive fields of run 0 (argmax, Voronoi of centroids)',
                _png(figures.rf_map_figure(S, shape, voronoi=True,
                                           title=f'{name}: sensor RFs'))))
    if 'S_init' in ex:
        out.append((f"Fig. 6 ({name}): receptive fields of run 0 at initialisation (the paper's "
                    "random partition, init='partition') and after fitting",
                    _png(figures.init_final_figure(np.asarray(ex['S_init']), S, 'rf', shape,
                                                   title=f'{name}: sensor RFs'))))
    out.append((f'{name}: RF overlap (hue = blend of RF colours, brightness = total weight)',
                _png(maps.rf_overlap_map(S, shape, scale=16))))
    axes = _grid_axes(prot)
    out.append((f'Fig. 7 ({name}): movement fields of run 0 on the action grid',
                _png(figures.mf_map_figure(M, prot.grid_shape, title=f'{name}: motor MFs',
                                           **axes))))
    if 'M_init' in ex:
        out.append((f'Fig. 7 ({name}): movement fields of run 0 at initialisation and after '
                    'fitting',
                    _png(figures.init_final_figure(np.asarray(ex['M_init']), M, 'mf',
                                                   prot.grid_shape, title=f'{name}: motor MFs',
                                                   **axes))))
    first = ex['flows'][0]
    Pq = np.asarray(first['Pq'])
    vec = first['params'] if prot.name == 'xy' else None
    out.append((f"Fig. 8 ({name}), action {first['label']}: predictor P^q",
                _png(figures.predictor_matrix_figure(Pq, title=f"P^q, {first['label']}"))))
    out.append((f"Fig. 8 ({name}), action {first['label']}: MF activations",
                _png(figures.mf_map_figure(M, prot.grid_shape, action=first['action'],
                                           title='MF activations', **axes))))
    out.append((f"Fig. 8 ({name}), action {first['label']}: motion flow map",
                _png(figures.flow_map_figure(S, Pq, shape, threshold=0.25,
                                             action_name=first['label'], voronoi=True,
                                             action_vector=vec))))
    for flow in ex['flows'][1:None if n_flow_maps is None else 1 + n_flow_maps]:
        vec = flow['params'] if prot.name == 'xy' else None
        out.append((f"Fig. 9 ({name}): flow map, action {flow['label']}",
                    _png(figures.flow_map_figure(S, np.asarray(flow['Pq']), shape,
                                                 action_name=flow['label'],
                                                 action_vector=vec), dpi=60)))
    st = ex['strips']
    if st['actions']:
        out.append((f'Fig. 10 ({name}): actual and predicted images (test set)',
                    _png(figures.prediction_strip_figure(
                        np.asarray(st['I0']), np.asarray(st['I1']),
                        {k: np.asarray(v) for k, v in st['pred'].items()}, shape,
                        row_labels=st['labels'], title=f'{name}: i0, i1 and predictions'))))
    out.append((f'{name}: SNet training curves (run 0)',
                _png(figures.training_curves_figure(ex['history'],
                                                    title=f'{name}: SNet training'))))
    hist = [h for h in ex.get('nnet_history', []) if 'train_rmse' in h]
    if hist:
        out.append((f'{name}: nNNet training curves (run 0)',
                    _png(figures.training_curves_figure(hist, title=f'{name}: nNNet training'))))
    return out


def _size_figures(res):
    out = []
    strips = {}
    base = None
    for entry in res['sizes']:
        ex = entry['example']
        shape = tuple(ex['retina_shape'])
        out.append((f"Fig. 11: {entry['n_sensors']} RFs (run 0)",
                    _png(figures.rf_map_figure(np.asarray(ex['S']), shape, voronoi=True,
                                               title=f"{entry['n_sensors']} sensor RFs"))))
        if ex['strips']['actions']:
            base = ex['strips']
            strips[f"{entry['n_sensors']} RFs"] = np.asarray(ex['strips']['pred']['SNet'])
    if base is not None:
        out.append(('Fig. 11: predictions with each number of RFs (same test triplets)',
                    _png(figures.prediction_strip_figure(
                        np.asarray(base['I0']), np.asarray(base['I1']), strips, shape,
                        row_labels=base['labels'], title='ExpSize: i0, i1 and predictions'))))
    return out


def _environment_figures(res):
    out = []
    for label, thumb in res['thumbnails'].items():
        img = np.clip(np.round(np.asarray(thumb) * 255), 0, 255).astype(np.uint8)
        img = np.repeat(np.repeat(img, 2, axis=0), 2, axis=1)
        out.append((f'Environment {label} (96x96 px crop)', _png(img)))
    for cell in res['cells']:
        name = {'xy': 'ExpXY', 'rz': 'ExpRZ'}[cell['protocol']]
        out.append((f"Fig. 12: {cell['environment']}, {name} (converged at iteration "
                    f"{cell['best_iter_runs'][0]})",
                    _png(figures.rf_map_figure(np.asarray(cell['S']),
                                               tuple(cell['retina_shape']),
                                               title=f"{cell['environment']}, {name}"),
                         dpi=60)))
    return out


def _drone_figures(res):
    out = []
    track = res.get('track')
    if track:
        out.append((f"Fig. 13: flight path of {res['settings']['recording_name']} "
                    f"({track['n_poses']} poses, {track['duration_s']:.0f} s; colour = time, "
                    'arrows = yaw)',
                    _png(figures.flight_path_figure(track['t_s'], track['x'], track['y'],
                                                    track['yaw'],
                                                    arrow_every_s=_arrow_step(track)))))
    shape = tuple(res['settings']['retina_shape'])
    pp = {}
    strips = {}
    base = None
    for entry in res['sizes']:
        ex = entry['example']
        ns = entry['n_sensors']
        out.append((f'Fig. 15: {ns} RFs on the recording (run 0)',
                    _png(figures.rf_map_figure(np.asarray(ex['S']), shape, voronoi=True,
                                               title=f'{ns} sensor RFs (recording)'))))
        pp[f'SNet {ns} RFs'] = entry['per_pixel_rmse']
        base = ex['strips']
        strips[f'{ns} RFs'] = np.asarray(ex['strips']['pred'])
    out.append(('Fig. 15: RMSE per pixel on the recording, mean over runs',
                _png(figures.rmse_maps_figure(pp, shape, title='Recording: RMSE per pixel'))))
    if base is not None:
        out.append(('Fig. 14: actual and predicted images (test blocks)',
                    _png(figures.prediction_strip_figure(
                        np.asarray(base['I0']), np.asarray(base['I1']), strips, shape,
                        row_labels=[f'action {a}' for a in base['actions']],
                        title='Recording: i0, i1 and predictions'))))
    ex = res['sizes'][0]['example']
    out.append((f"Movement fields of {res['sizes'][0]['n_sensors']} RFs model (action ids "
                'have no grid: laid out in id order)',
                _png(figures.mf_map_figure(np.asarray(ex['M']), None,
                                           title='Motor MFs (recording)'))))
    return out


def _arrow_step(track):
    """Seconds between yaw arrows: about 30 arrows over the flight, a round number."""
    raw = max(float(track['duration_s']) / 30.0, 1e-3)
    return min((v for v in (1, 2, 5, 10, 20, 30, 60, 120, 300, 600) if v >= raw), default=raw)


def _claims_figures(results):
    c = results.get('claims')
    if not c:
        return []
    e = c['rf_size_eccentricity']
    pts = {name: (e[k]['distance'], e[k]['area'])
           for k, name in (('xy', 'ExpXY'), ('rz', 'ExpRZ'))}
    return [('RF effective area against the distance of its centroid from the retina centre, '
             'all runs pooled (lines: least squares)',
             _png(figures.rf_size_eccentricity_figure(pts)))]


def report_figures(results, quick=False):
    """All figures of the report as ``{section: [(caption, data_uri), ...]}``.

    ``quick`` draws only 2 of the 5 extra flow maps (Fig. 9) per protocol.
    """
    out = {}
    for prot in ('xy', 'rz'):
        out[f'compare_{prot}'] = _compare_figures(results[f'compare_{prot}'],
                                                  n_flow_maps=2 if quick else None)
    out['claims'] = _claims_figures(results)
    out['size'] = _size_figures(results['size'])
    out['environment'] = _environment_figures(results['environment'])
    if 'skipped' not in results['drone']:
        out['drone'] = _drone_figures(results['drone'])
    return out


# -- HTML ------------------------------------------------------------------------------------

_CSS = """
body { font-family: system-ui, sans-serif; margin: 0 auto; max-width: 1200px; padding: 1em 2em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { border-bottom: 2px solid #ccc; margin-top: 2em; }
nav ul { columns: 2; }
table { border-collapse: collapse; margin: 1em 0 0.3em; font-size: 0.9em; }
caption { text-align: left; font-weight: bold; padding-bottom: 0.3em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; }
td { text-align: right; font-variant-numeric: tabular-nums; }
thead th { background: #eee; } tbody th { text-align: left; font-weight: normal; }
p.note { font-size: 0.85em; color: #555; margin: 0 0 1.2em; max-width: 60em; }
.figs { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
figure { margin: 0; border: 1px solid #ddd; padding: 0.4em; background: #fafafa; }
figure img { display: block; max-width: 100%; height: auto; }
figcaption { font-size: 0.8em; color: #444; max-width: 30em; padding-top: 0.3em; }
pre { background: #f4f4f4; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
.summary { background: #eef6ee; border-left: 4px solid #4a4; padding: 0.5em 1em; }
.warn { background: #fbf3e6; border-left: 4px solid #c80; padding: 0.5em 1em; }
ul.claims li { margin-bottom: 0.5em; } span.note { font-size: 0.85em; color: #555; }
"""

_SECTIONS = [
    ('compare_xy', 'Model comparison, ExpXY (IV-B, Table I/II, Figs. 4-10)'),
    ('compare_rz', 'Model comparison, ExpRZ (IV-B, Table I/II, Figs. 4-10)'),
    ('size', 'Influence of sensor size, ExpSize (IV-E, Fig. 11)'),
    ('environment', 'Influence of environment type (IV-F, Fig. 12)'),
    ('drone', 'Real recording, 9 vs 16 RFs (IV-G, Figs. 14, 15)'),
]


def _figs_html(items):
    parts = [f'<figure><img src="{uri}" alt="{html.escape(cap)}">'
             f'<figcaption>{html.escape(cap)}</figcaption></figure>' for cap, uri in items]
    return '<div class="figs">' + ''.join(parts) + '</div>'


def _settings_html(res):
    s = {k: v for k, v in res.get('settings', {}).items() if k != 'empty_definition'}
    wall = res.get('summary', {}).get('wall_s')
    if wall is not None:
        s['wall_s'] = round(float(wall), 1)
    return '<pre>' + html.escape(json.dumps(s, indent=1)) + '</pre>'


def _summary_html(key, res):
    if not key.startswith('compare'):
        return ''
    s = res['summary']
    m = res['models']
    return (f'<p class="summary">SNet beat both nets in {s["snet_beat_both"]} of {s["runs"]} '
            f'runs; RFs contiguous in {s["rfs_contiguous"]} of {s["runs"]} runs. Mean test '
            f'RMSE: SNet {m["SNet"]["rmse_mean"]:.4f}, NNet {m["NNet"]["rmse_mean"]:.4f}, '
            f'nNNet {m["nNNet"]["rmse_mean"]:.4f}.</p>')


_CLAIMS_TITLE = "The paper's qualitative claims, as numbers (IV-B, IV-C, Figs. 5-7)"


def _claims_html(c, figs):
    if not c:
        return (f'<section id="claims"><h2>{html.escape(_CLAIMS_TITLE)}</h2><p class="warn">'
                'Not measured: these results hold no claims.</p></section>')
    items = ''.join(f'<li><b>{"holds" if c[k]["holds"] else "does not hold"}</b> -- '
                    f'{html.escape(c[k]["claim"])}. {html.escape(c[k]["sentence"])} '
                    f'<span class="note">Measure: {html.escape(c[k]["measure"])}.</span></li>'
                    for k in ('rf_size_eccentricity', 'rf_size_uniformity',
                              'mf_angular_grouping', 'border_error'))
    return (f'<section id="claims"><h2>{html.escape(_CLAIMS_TITLE)}</h2>'
            '<p>Measured on every run of the two model comparisons above; each claim holds '
            'when the direction the paper states is seen and its test gives p &lt; '
            f'{c["alpha"]:g} at this report\'s size.</p><ul class="claims">{items}</ul>'
            + claims.claims_table(c).to_html() + _figs_html(figs) + '</section>')


def render_html(results, figs=None, meta=None):
    """Return the report page (a string) made from ``results`` (and its figures)."""
    meta = meta or {}
    quick = meta.get('quick', False)
    figs = report_figures(results, quick=quick) if figs is None else figs
    parts = ['<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             '<title>snet_ros experiments report</title>', f'<style>{_CSS}</style></head><body>',
             "<h1>snet_ros: the SNet paper's experiments (TCDS 2016, section IV)</h1>"]
    if quick:
        parts.append('<p class="warn">Quick report: small data sets, few runs and capped '
                     'iterations. The numbers show the pipeline works; they are not the '
                     "paper's protocol. Run without <code>--quick</code> for that.</p>")
    nav = _SECTIONS[:2] + [('claims', _CLAIMS_TITLE)] + _SECTIONS[2:]
    parts.append('<nav><ul>' + ''.join(f'<li><a href="#{k}">{html.escape(t)}</a></li>'
                                       for k, t in nav)
                 + '<li><a href="#reproduce">Settings and reproduction</a></li></ul></nav>')
    for key, title in _SECTIONS:
        res = results[key]
        parts.append(f'<section id="{key}"><h2>{html.escape(title)}</h2>')
        if 'skipped' in res:
            parts.append(f'<p class="warn">Skipped: {html.escape(res["skipped"])}</p></section>')
            continue
        parts.append(_summary_html(key, res))
        for table in tables.tables_for(res):
            parts.append(table.to_html())
        parts.append(_figs_html(figs.get(key, [])))
        parts.append('<details><summary>Settings</summary>' + _settings_html(res)
                     + '</details></section>')
        if key == 'compare_rz':
            parts.append(_claims_html(results.get('claims'), figs.get('claims', [])))
    cmd = meta.get('command') or 'snet-experiment report --out DIR' + (' --quick' if quick
                                                                        else '')
    info = {'command': cmd, 'seed': meta.get('seed'), 'quick': quick,
            'plan': results.get('plan'), 'version': package_version(),
            'python': platform.python_version(), 'numpy': np.__version__,
            'created': meta.get('created'), 'wall_s': meta.get('wall_s')}
    parts.append('<section id="reproduce"><h2>Settings and reproduction</h2>'
                 f'<p>Reproduce with:</p><pre>{html.escape(cmd)}</pre>'
                 '<p>Run <i>r</i> of every experiment uses seed <code>seed + r</code> for its '
                 'data and models; built-in environments are generated with '
                 '<code>random_state=seed</code>. The numbers in the tables are those of '
                 '<code>results.json</code> next to this file.</p>'
                 f'<pre>{html.escape(json.dumps(info, indent=1, default=str))}</pre></section>')
    parts.append('</body></html>')
    return '\n'.join(parts)


def make_report(out_dir, quick=False, runs=None, seed=0, environment='texture', recording=None,
                progress=None, command=None, plan=None, runner=None):
    """Run everything, write ``out_dir/results.json`` and ``out_dir/report.html``.

    ``runner`` (:class:`snet_ros.core.parallel.TaskRunner`) runs the fits; see :func:`run_all`.

    Returns
    -------
    dict
        ``{'html': Path, 'json': Path, 'wall_s': float, 'claims': list of str}`` (``claims``:
        one sentence per claim, :func:`claims.claim_sentences`)
    """
    progress = progress if isinstance(progress, Progress) else Progress(progress)
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = run_all(quick=quick, runs=runs, seed=seed, environment=environment,
                      recording=recording, progress=progress, plan=plan, runner=runner)
    meta = {'quick': bool(quick), 'seed': int(seed), 'command': command,
            'workers': runner.describe() if runner is not None else None,
            'created': datetime.datetime.now().isoformat(timespec='seconds')}
    results['meta'] = meta
    json_path = out / 'results.json'
    write_bytes_atomic(json_path, json.dumps(results, indent=1).encode('utf-8'))
    progress('drawing figures')
    # Render from the JSON as written, so the page shows exactly what results.json holds.
    results = json.loads(json_path.read_text())
    meta['wall_s'] = round(time.perf_counter() - t0, 1)
    page = render_html(results, meta=meta)
    html_path = out / 'report.html'
    write_bytes_atomic(html_path, page.encode('utf-8'))
    wall = time.perf_counter() - t0
    progress(f'wrote {html_path} ({len(page) / 1e6:.1f} MB) in {wall:.0f} s')
    return {'html': html_path, 'json': json_path, 'wall_s': wall,
            'claims': claims.claim_sentences(results['claims'])}
