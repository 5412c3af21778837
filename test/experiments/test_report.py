# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The HTML report: figures, tables and a real browser.

Figures decode with the expected content, tables match results.json, and a real headless
browser loads every image.
"""

import base64
import html
from html.parser import HTMLParser
import json
from pathlib import Path
import re
import shutil
import subprocess

import cv2
import numpy as np
import pytest

from snet_ros.experiments import claims, report
from snet_ros.experiments.tables import fmt_pm, fmt_rmse, tables_for
from snet_ros.viz import figures, maps

CHROMIUM = shutil.which('chromium') or ('/usr/bin/chromium'
                                        if Path('/usr/bin/chromium').exists() else None)
TINY_PLAN = {'compare': {'runs': 2, 'n_per_action': 3, 'max_iter': 3, 'tanh_max_iter': 10,
                         'env_size': 256},
             'size': {'runs': 1, 'n_per_action': 3, 'max_iter': 3, 'env_size': 256},
             'environment': {'runs': 1, 'n_per_action': 2, 'max_iter': 2, 'env_size': 256},
             'drone': {'runs': 1, 'max_iter': 2}}


@pytest.fixture(scope='module')
def tiny_report(tmp_path_factory):
    out = tmp_path_factory.mktemp('report')
    paths = report.make_report(out, plan=TINY_PLAN, seed=1, command='test tiny report')
    return {'dir': out, 'html': paths['html'].read_text(encoding='utf-8'),
            'results': json.loads(paths['json'].read_text())}


class _TableParser(HTMLParser):
    """Collect every <table id=...> as a list of rows of cell texts, and every <img src>."""

    def __init__(self):
        super().__init__()
        self.tables, self.images, self._table, self._row, self._cell = {}, [], None, None, None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == 'table':
            self._table = self.tables.setdefault(attrs.get('id'), [])
        elif tag == 'tr' and self._table is not None:
            self._row = []
        elif tag in ('td', 'th') and self._row is not None:
            self._cell = ''
        elif tag == 'img':
            self.images.append(attrs)

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data

    def handle_endtag(self, tag):
        if tag in ('td', 'th') and self._cell is not None:
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == 'tr' and self._row is not None:
            self._table.append(self._row)
            self._row = None
        elif tag == 'table':
            self._table = None


def _parse(page):
    p = _TableParser()
    p.feed(page)
    return p


def _decode(uri):
    assert uri.startswith('data:image/png;base64,')
    img = cv2.imdecode(np.frombuffer(base64.b64decode(uri.split(',', 1)[1]), np.uint8),
                       cv2.IMREAD_COLOR)
    assert img is not None
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def _rows(table):
    return {row[0]: row for row in table[1:]}


# -- tables ----------------------------------------------------------------------------------

def test_report_tables_are_those_made_from_results_json(tiny_report):
    parsed = _parse(tiny_report['html']).tables
    expected = {}
    for key in ('compare_xy', 'compare_rz', 'size', 'environment', 'drone'):
        # The drone experiment reads the shipped bags/ardrone_sim.bag: it must run, not skip.
        assert 'skipped' not in tiny_report['results'][key], tiny_report['results'][key]
        for t in tables_for(tiny_report['results'][key]):
            expected[t.key] = [t.columns] + t.rows
    t = claims.claims_table(tiny_report['results']['claims'])
    expected[t.key] = [t.columns] + t.rows
    assert set(parsed) == set(expected)
    for key, rows in expected.items():
        assert parsed[key] == [[str(c) for c in r] for r in rows], key


def test_report_compare_tables_match_the_json_numbers(tiny_report):
    parsed = _parse(tiny_report['html']).tables
    for prot in ('xy', 'rz'):
        res = tiny_report['results'][f'compare_{prot}']
        models = res['models']
        for num, net in (('I', 'NNet'), ('II', 'nNNet')):
            rows = _rows(parsed[f'compare-{prot}-table{num}'])
            rmse = rows['Average RMSE']
            snet, other = models['SNet'], models[net]
            assert rmse[1] == f"{snet['rmse_mean']:.4f} ± {snet['rmse_std']:.4f}"
            assert rmse[2] == f"{other['rmse_mean']:.4f} ± {other['rmse_std']:.4f}"
            ratio = models[net]['rmse_mean'] / models['SNet']['rmse_mean']
            assert float(rmse[3]) == pytest.approx(ratio, abs=0.006)
            assert float(rows['Parameters != 0'][1]) == pytest.approx(
                models['SNet']['params_nonzero'], abs=0.5)
            assert float(rows['Parameters >= 1e-3'][2]) == pytest.approx(
                models[net]['params_ge_1e-3'], abs=0.5)
            assert rows['All parameters'][4] == str(res['paper']['SNet']['all'])
        runs = parsed[f'compare-{prot}-runs'][1:]
        for row, rec in zip(runs, res['runs'], strict=True):
            assert row[1] == str(rec['seed'])
            assert float(row[2]) == pytest.approx(rec['rmse']['SNet'], abs=5e-5)
            assert row[5] == ('yes' if rec['snet_beat_both'] else 'no')
        models_rows = _rows(parsed[f'compare-{prot}-models'])
        for name, m in models.items():
            assert models_rows[name][1] == fmt_pm(m['rmse_mean'], m['rmse_std'])


def test_report_size_environment_and_drone_tables_match_the_json(tiny_report):
    parsed = _parse(tiny_report['html']).tables
    res = tiny_report['results']
    rows = _rows(parsed['size-table'])
    for e in res['size']['sizes']:
        row = rows[str(e['n_sensors'])]
        assert row[1] == fmt_pm(e['rmse_mean'], e['rmse_std'])
        assert row[3] == ' '.join(str(v) for v in e['empty_runs'])
    for row, cell in zip(parsed['environment-table'][1:], res['environment']['cells'],
                         strict=True):
        assert row[0] == cell['environment']
        assert float(row[2]) == pytest.approx(cell['best_iter_mean'], abs=0.5)
    assert 'skipped' not in res['drone'], res['drone']
    rows = _rows(parsed['drone-table'])
    for e in res['drone']['sizes']:
        assert rows[f"SNet {e['n_sensors']} RFs"][1] == fmt_pm(e['rmse_mean'], e['rmse_std'])
    assert rows['identity'][1].startswith(
        fmt_rmse(res['drone']['references']['identity']['rmse_mean']))


# -- figures ---------------------------------------------------------------------------------

def test_report_is_self_contained_with_decodable_images(tiny_report):
    page = tiny_report['html']
    images = _parse(page).images
    assert len(images) >= 30
    for attrs in images:
        img = _decode(attrs['src'])
        assert img.shape[0] > 50 and img.shape[1] > 50
        assert img.std() > 1.0          # not a blank canvas
        assert attrs.get('alt')
    assert not re.search(r'(src|href)="(?!data:|#)', page)
    assert 'http://' not in page and 'https://' not in page


def test_report_rf_map_has_one_colour_per_used_rf(tiny_report):
    ex = tiny_report['results']['compare_xy']['example']
    S = np.asarray(ex['S'])
    img = _decode(report._png(figures.rf_map_figure(S, (15, 15), voronoi=True)))
    palette = maps.categorical_palette(S.shape[0])
    present = {k for k, c in enumerate(palette)
               if np.count_nonzero(np.all(img == c, axis=2)) >= 20}
    winners = {int(k) for k in np.unique(maps.rf_argmax_labels(S, (15, 15))) if k >= 0}
    assert present == winners


def _segment_distance(p, a, b):
    d = b - a
    t = np.clip(((p - a) @ d) / max(float(d @ d), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * d), axis=1)


def test_report_flow_maps_draw_arrows_only_for_links_above_threshold(tiny_report):
    ex = tiny_report['results']['compare_xy']['example']
    S = np.asarray(ex['S'])
    scale = 32
    cent = (maps.rf_centroids(S, (15, 15))[:, ::-1] + 0.5) * scale
    for flow in ex['flows']:
        Pq = np.asarray(flow['Pq'])
        links = maps.flow_links(S, Pq, 0.25)
        drawn = maps.flow_map(S, Pq, (15, 15), threshold=0.25, scale=scale, self_links=False)
        bare = maps.flow_map(S, Pq, (15, 15), threshold=np.inf, scale=scale, self_links=False)
        ys, xs = np.nonzero(np.any(drawn != bare, axis=2))
        assert (len(ys) > 0) == (len(links) > 0)
        if not links:
            continue
        pts = np.stack([xs, ys], axis=1).astype(np.float64)
        near = np.full(len(pts), np.inf)
        for t, r, _ in links:
            near = np.minimum(near, _segment_distance(pts, cent[t], cent[r]))
        # Every changed pixel is on some link's arrow: its shaft (offset sideways by
        # 0.08 * scale) or its head (at most 0.45 * scale long).
        assert near.max() < 0.6 * scale


def test_flow_map_has_no_arrow_when_no_entry_exceeds_threshold():
    S = np.kron(np.eye(3), np.ones((1, 3)))
    Pq = np.full((3, 3), 0.2)
    assert maps.flow_links(S, Pq, 0.25) == []
    np.testing.assert_array_equal(maps.flow_map(S, Pq, (3, 3), scale=16, self_links=False),
                                  maps.flow_map(S, Pq, (3, 3), threshold=np.inf, scale=16,
                                                self_links=False))


# -- the page in a real browser --------------------------------------------------------------

_PROBE = """<script>
window.__failed = [];
window.addEventListener('error', function (e) {
  window.__failed.push((e.target && (e.target.src || e.target.href)) || String(e.message));
}, true);
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var out = document.createElement('pre');
  out.id = 'probe';
  out.textContent = JSON.stringify({
    n_images: imgs.length,
    widths: imgs.map(function (i) { return i.complete ? i.naturalWidth : -1; }),
    failed: window.__failed,
    resources: performance.getEntriesByType('resource').map(function (r) { return r.name; })
  });
  document.body.appendChild(out);
});
</script>"""


def _chromium(args, tmp_path, timeout=120):
    cmd = [CHROMIUM, '--headless', '--no-sandbox', '--disable-gpu',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--no-first-run', f'--user-data-dir={tmp_path / "chromium-profile"}'] + args
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


def check_in_browser(html_path, tmp_path):
    """Open the page in headless chromium: every image decodes, nothing fails; screenshot."""
    page = Path(html_path).read_text(encoding='utf-8')
    probe = tmp_path / 'probe.html'
    probe.write_text(page.replace('<head>', '<head>' + _PROBE, 1), encoding='utf-8')
    run = _chromium(['--virtual-time-budget=10000', '--dump-dom', probe.as_uri()], tmp_path)
    m = re.search(r'<pre id="probe">(.*?)</pre>', run.stdout, re.S)
    assert m, f'no probe output; stderr: {run.stderr[-2000:]}'
    info = json.loads(m.group(1).replace('&quot;', '"').replace('&amp;', '&'))
    assert info['n_images'] == page.count('<img ')
    assert info['n_images'] > 0
    assert all(w > 0 for w in info['widths']), info['widths']
    assert info['failed'] == []
    assert [r for r in info['resources'] if not r.startswith('data:')] == []
    shot = tmp_path / 'report_screenshot.png'
    _chromium(['--hide-scrollbars', '--window-size=1280,2400', f'--screenshot={shot}',
               Path(html_path).as_uri()], tmp_path)
    img = cv2.imread(str(shot))
    assert img is not None and img.shape[:2] == (2400, 1280)
    assert img.std() > 5
    return shot


def test_report_shows_the_claims_the_start_panels_and_the_flight_path(tiny_report):
    page, res = tiny_report['html'], tiny_report['results']
    c = res['claims']
    for key in ('rf_size_eccentricity', 'rf_size_uniformity', 'mf_angular_grouping',
                'border_error'):
        assert html.escape(c[key]['sentence']) in page
    for name in ('ExpXY', 'ExpRZ'):
        assert f'Fig. 6 ({name}): receptive fields of run 0 at initialisation' in page
        assert f'Fig. 7 ({name}): movement fields of run 0 at initialisation' in page
    assert 'RF effective area against the distance' in page
    track = res['drone']['track']
    assert len(track['x']) >= 2 and 'Fig. 13: flight path of' in page
    assert len(res['compare_rz']['runs'][1]['fields']['S']) == 9


@pytest.mark.skipif(CHROMIUM is None, reason='chromium not installed (scripts/setup.sh with '
                                             'CI=true or SNET_WITH_BROWSER=1 installs it)')
def test_report_loads_in_headless_chromium_with_every_image_decoded(tiny_report, tmp_path):
    shot = check_in_browser(tiny_report['dir'] / 'report.html', tmp_path)
    assert shot.stat().st_size > 10_000


@pytest.mark.slow
def test_quick_report_command_writes_report_and_json(tmp_path, capsys):
    """The real ``snet-experiment report --quick`` (about 2-4 min on a shared 2-core machine)."""
    from snet_ros.tools.experiment import main
    assert main(['report', '--out', str(tmp_path / 'out'), '--quick']) == 0
    out = capsys.readouterr().out
    wall = float(re.search(r'took (\d+) s', out).group(1))
    print(f'report --quick took {wall:.0f} s')
    results = json.loads((tmp_path / 'out' / 'results.json').read_text())
    assert results['meta']['quick'] is True
    page = (tmp_path / 'out' / 'report.html').read_text(encoding='utf-8')
    assert 'Quick report' in page
    if CHROMIUM is not None:
        check_in_browser(tmp_path / 'out' / 'report.html', tmp_path)


def test_tables_cli_prints_every_table_of_results_json_as_markdown(tiny_report, capsys):
    from snet_ros.experiments.tables import main, report_tables

    path = tiny_report['dir'] / 'results.json'
    assert main([str(path), '--markdown']) == 0
    out = capsys.readouterr().out
    tables = report_tables(tiny_report['results'])
    assert len(tables) == out.count('\n|---|')
    for table in tables:
        assert f'**{table.title}**' in out
        for row in table.rows:
            assert '| ' + ' | '.join(str(c) for c in row) + ' |' in out


def test_tables_cli_names_a_file_that_is_not_results(tmp_path, capsys):
    from snet_ros.experiments.tables import main

    bad = tmp_path / 'notes.json'
    bad.write_text('{"hello": 1}')
    with pytest.raises(SystemExit) as exc:
        main([str(bad)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'notes.json' in err[0]
