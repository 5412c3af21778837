# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Tables made from experiment results, rendered as text (CLI) or HTML (report).

A :class:`Table` holds already formatted cells, so the terminal and the report show the same
strings; the tests parse the HTML and compare each cell with the JSON results.
"""

from dataclasses import dataclass, field
import html
import math

__all__ = ['Table', 'fmt_rmse', 'fmt_pm', 'fmt_count', 'fmt_ratio', 'compare_tables',
           'size_tables', 'environment_tables', 'drone_tables', 'tables_for', 'report_tables']

_PROTOCOL_NAME = {'xy': 'ExpXY', 'rz': 'ExpRZ'}


@dataclass
class Table:
    """A titled table of strings; ``key`` is a stable id (the HTML ``id``)."""

    key: str
    title: str
    columns: list
    rows: list
    note: str = ''
    row_keys: list = field(default_factory=list)

    def to_text(self):
        """Plain text with aligned columns."""
        cells = [self.columns] + self.rows
        widths = [max(len(str(row[i])) for row in cells) for i in range(len(self.columns))]
        line = '  '.join('-' * w for w in widths)
        out = [self.title, line]
        for j, row in enumerate(cells):
            out.append('  '.join(str(c).ljust(w) if i == 0 else str(c).rjust(w)
                                 for i, (c, w) in enumerate(zip(row, widths))))
            if j == 0:
                out.append(line)
        if self.note:
            out.append(self.note)
        return '\n'.join(out)

    def to_markdown(self):
        """Return a GitHub-flavoured Markdown table, its title in bold above and note below."""
        def row(cells):
            return '| ' + ' | '.join(str(c).replace('|', '\\|') for c in cells) + ' |'
        align = ['---'] + ['---:'] * (len(self.columns) - 1)
        out = [f'**{self.title}**', '', row(self.columns), '|' + '|'.join(align) + '|']
        out += [row(r) for r in self.rows]
        if self.note:
            out += ['', self.note]
        return '\n'.join(out)

    def to_html(self):
        """Return a ``<table>`` with a caption; first column as row headers."""
        head = ''.join(f'<th scope="col">{html.escape(str(c))}</th>' for c in self.columns)
        body = []
        for row in self.rows:
            cells = [f'<th scope="row">{html.escape(str(row[0]))}</th>']
            cells += [f'<td>{html.escape(str(c))}</td>' for c in row[1:]]
            body.append('<tr>' + ''.join(cells) + '</tr>')
        note = f'<p class="note">{html.escape(self.note)}</p>' if self.note else ''
        return (f'<table id="{html.escape(self.key)}"><caption>{html.escape(self.title)}'
                f'</caption><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody>'
                f'</table>{note}')


def _missing(v):
    return v is None or (isinstance(v, float) and math.isnan(v))


def fmt_rmse(v):
    """Format an RMSE with 4 decimals ('n/a' if missing)."""
    return 'n/a' if _missing(v) else f'{v:.4f}'


def fmt_pm(mean, sd):
    """``mean ± sd`` with 4 decimals."""
    return 'n/a' if _missing(mean) else f'{mean:.4f} ± {sd:.4f}'


def fmt_count(v):
    """Format a parameter count (a mean over runs) rounded to an integer."""
    return 'n/a' if _missing(v) else f'{v:.0f}'


def fmt_ratio(a, b):
    """Format ``a / b`` with 2 decimals ('n/a' if either is missing or b is 0)."""
    if _missing(a) or _missing(b) or b == 0:
        return 'n/a'
    return f'{a / b:.2f}'


def compare_tables(result):
    """Tables I and II (ours beside the paper's), the references and the per-run table."""
    prot = result['settings']['protocol']
    exp = _PROTOCOL_NAME.get(prot, prot)
    models, paper = result['models'], result['paper']
    rows_def = [('All parameters', 'params_all', 'all', fmt_count),
                ('Parameters != 0', 'params_nonzero', 'nonzero', fmt_count),
                ('Parameters >= 1e-3', 'params_ge_1e-3', 'ge_1e-3', fmt_count)]
    n_runs = result['settings']['runs']
    tables = []
    for num, net in (('I', 'NNet'), ('II', 'nNNet')):
        rows = []
        for label, key, pkey, fmt in rows_def:
            ours_s, ours_n = models['SNet'][key], models[net][key]
            pap_s, pap_n = paper['SNet'][pkey], paper[net][pkey]
            rows.append([label, fmt(ours_s), fmt(ours_n), fmt_ratio(ours_n, ours_s),
                         fmt(pap_s), fmt(pap_n), fmt_ratio(pap_n, pap_s)])
        s, n = models['SNet'], models[net]
        rows.append(['Average RMSE', fmt_pm(s['rmse_mean'], s['rmse_std']),
                     fmt_pm(n['rmse_mean'], n['rmse_std']),
                     fmt_ratio(n['rmse_mean'], s['rmse_mean']),
                     fmt_rmse(paper['SNet']['rmse']), fmt_rmse(paper[net]['rmse']),
                     fmt_ratio(paper[net]['rmse'], paper['SNet']['rmse'])])
        tables.append(Table(
            key=f'compare-{prot}-table{num}',
            title=f'Table {num}, {exp}: SNet vs {net} (ours: mean over {n_runs} runs)',
            columns=['', 'SNet', net, f'{net}/SNet', 'paper SNet', f'paper {net}',
                     f'paper {net}/SNet'],
            rows=rows,
            note=('RMSE is mean ± sample sd over runs (eq. 4, test set); parameter counts are '
                  'means over runs. Paper values are from its own environment image.'
                  + (" The paper's ExpRZ RMSE row is missing from our copy."
                     if paper['SNet']['rmse'] is None else ''))))
    proto = result.get('prototype', {})
    rows = []
    for name in models:
        m = models[name]
        rows.append([name, fmt_pm(m['rmse_mean'], m['rmse_std']),
                     fmt_ratio(m['rmse_mean'], models['SNet']['rmse_mean']),
                     fmt_rmse(proto.get(name))])
    tables.append(Table(
        key=f'compare-{prot}-models', title=f'{exp}: test RMSE of every predictor',
        columns=['model', 'RMSE', 'RMSE / SNet', 'prototype (gravel, 3 seeds)'], rows=rows,
        note="identity: i1' = i0; patch mean: i1' = mean(i0); oracle warp: i0 warped by the "
             'true action (pixels from outside i0 get its mean).'))
    tests = result.get('paired_tests')
    if tests:
        rows = []
        for net, t in tests.items():
            p = t['p_value']
            rows.append([f'SNet vs {net}', str(t['n_runs']), f"{t['snet_lower']}",
                         'n/a' if t['median_diff'] is None else f"{t['median_diff']:+.4f}",
                         'n/a' if t['statistic'] is None else f"{t['statistic']:g}",
                         'n/a' if p is None else f'{p:.3g}',
                         'yes' if t['significant'] else 'no'])
        notes = sorted({t['note'] for t in tests.values() if t['note']})
        tables.append(Table(
            key=f'compare-{prot}-tests',
            title=f'Fig. 4, {exp}: paired Wilcoxon signed-rank test of the test RMSEs over runs',
            columns=['pair', 'runs', 'SNet lower in', 'median SNet - net', 'W', 'p',
                     'p < 0.05'],
            rows=rows,
            note=('Two-sided, paired by run (each run fits every model on the same data); the '
                  'paper calls the difference in Fig. 4 significant without naming a test.'
                  + ''.join(f' {n}.' for n in notes))))
    rows = []
    for rec in result['runs']:
        rows.append([str(rec['run']), str(rec['seed']), fmt_rmse(rec['rmse']['SNet']),
                     fmt_rmse(rec['rmse']['NNet']), fmt_rmse(rec['rmse']['nNNet']),
                     'yes' if rec['snet_beat_both'] else 'no',
                     'yes' if rec['rfs_contiguous'] else 'no',
                     str(rec['snet_n_iter']), f"{rec['fit_s']['SNet']:.1f}"])
    summ = result['summary']
    tables.append(Table(
        key=f'compare-{prot}-runs', title=f'{exp}: per run',
        columns=['run', 'seed', 'SNet RMSE', 'NNet RMSE', 'nNNet RMSE', 'SNet beat both',
                 'RFs contiguous', 'SNet iterations', 'SNet fit (s)'],
        rows=rows,
        note=(f"SNet beat both nets in {summ['snet_beat_both']} of {summ['runs']} runs; "
              f"RFs contiguous in {summ['rfs_contiguous']} of {summ['runs']} runs "
              "(each used RF's argmax region one 4-connected piece).")))
    return tables


def size_tables(result):
    """ExpSize: RMSE and empty RFs per number of RFs; paper counts and trivial predictors."""
    rows = []
    for entry in result['sizes']:
        paper = entry.get('paper_empty')
        rows.append([str(entry['n_sensors']), fmt_pm(entry['rmse_mean'], entry['rmse_std']),
                     f"{entry['empty_mean']:.1f}", ' '.join(str(v) for v in entry['empty_runs']),
                     'n/a' if paper is None else str(paper)])
    for name, ref in result.get('references', {}).items():
        rows.append([name, fmt_pm(ref['rmse_mean'], ref['rmse_std']), '', '', ''])
    return [Table(
        key='size-table', title=f"ExpSize ({_PROTOCOL_NAME.get(result['settings']['protocol'])}"
                                f", nm = 9): influence of the number of RFs",
        columns=['RFs', 'test RMSE', 'empty RFs (mean)', 'empty RFs per run', 'paper empty'],
        rows=rows, note=result['settings']['empty_definition'])]


def environment_tables(result):
    """Environment type: iterations to convergence and RMSE per environment and protocol."""
    rows = []
    for entry in result['cells']:
        rows.append([entry['environment'], _PROTOCOL_NAME.get(entry['protocol']),
                     f"{entry['best_iter_mean']:.0f}", f"{entry['n_iter_mean']:.0f}",
                     fmt_pm(entry['rmse_mean'], entry['rmse_std']),
                     fmt_rmse(entry.get('identity_mean')), fmt_rmse(entry.get('patch_mean_mean')),
                     f"{entry['contiguous']} of {len(entry['rmse_runs'])}"])
    return [Table(
        key='environment-table', title='Influence of the environment type (9 RFs, 9 MFs)',
        columns=['environment', 'protocol', 'iterations to convergence', 'iterations run',
                 'test RMSE', 'identity', 'patch mean', 'RFs contiguous'],
        rows=rows, note='Iterations to convergence: the iteration with the best validation '
                        'RMSE (the parameters kept), mean over runs; iterations run include '
                        'the patience window after it. They count iterations of our joint '
                        "L-BFGS-B solver, not of the paper's alternating Algorithm 1 (Fig. "
                        '12), so only their order across environments compares. Identity and '
                        'patch mean: mean test RMSE of the trivial predictors on the same test '
                        'sets.')]


def drone_tables(result):
    """Drone recording: RMSE of SNet with 9 and 16 RFs and of the references."""
    rows = []
    for entry in result['sizes']:
        rows.append([f"SNet {entry['n_sensors']} RFs",
                     fmt_pm(entry['rmse_mean'], entry['rmse_std']),
                     f"{entry['n_used_mean']:.1f}", f"{entry['n_iter_mean']:.0f}"])
    sel = result.get('selected')
    chosen = ''
    if sel:
        rows.append(['chosen by validation, body-frame moves (replay, learner)',
                     fmt_pm(sel['rmse_mean'], sel['rmse_std']), '', ''])
        counts = {}
        for name in sel['chosen_runs']:
            counts[name] = counts.get(name, 0) + 1
        chosen = (" Chosen by validation: what replay and the learner keep, the lowest "
                  "validation RMSE among the paper's SNet, the residual SNet and the local "
                  'residual model, on the same frame pairs and blocks with the moves in the '
                  f"body frame ({result['settings'].get('n_actions_body')} action ids); per "
                  'run: '
                  + ', '.join(f'{k} {v}x' for k, v in sorted(counts.items())) + '.')
    for name, ref in result['references'].items():
        rows.append([name, fmt_pm(ref['rmse_mean'], ref['rmse_std']), '', ''])
    s = result['settings']
    return [Table(
        key='drone-table', title=f"Real recording: {s['recording_name']}",
        columns=['model', 'test RMSE', 'used RFs', 'iterations'], rows=rows,
        note=(f"{s['n_triplets']} triplets, {s['n_actions']} action ids (4 bins per degree of "
              f"freedom), dt = {s['dt_s']} s; split {s['split']}.{chosen}"))]


def tables_for(result):
    """Return the tables of any experiment result."""
    kind = result['experiment']
    return {'compare': compare_tables, 'size': size_tables, 'environment': environment_tables,
            'drone': drone_tables}[kind](result)


def report_tables(results):
    """Every table of a report's ``results.json`` (or of one experiment's JSON), in order."""
    if 'experiment' in results:
        return tables_for(results)
    out = []
    for key in ('compare_xy', 'compare_rz', 'size', 'environment', 'drone'):
        res = results.get(key)
        if res and 'skipped' not in res:
            out += tables_for(res)
    if 'claims' in results:
        from .claims import claims_table
        out.append(claims_table(results['claims']))
    return out


def main(argv=None):
    """``python -m snet_ros.experiments.tables JSON``: print the tables of stored results.

    ``JSON`` is a report's ``results.json`` or an experiment's ``--json`` file; ``--markdown``
    prints Markdown (for docs/RESULTS.md), otherwise aligned text.
    """
    import argparse
    import json
    from pathlib import Path

    parser = argparse.ArgumentParser(prog='python -m snet_ros.experiments.tables',
                                     description='Print the tables of stored results.')
    parser.add_argument('results', metavar='JSON', help="a report's results.json, or an "
                                                         "experiment's --json file")
    parser.add_argument('--markdown', action='store_true', help='Markdown instead of text')
    args = parser.parse_args(argv)
    try:
        results = json.loads(Path(args.results).read_text(encoding='utf-8'))
        tables = report_tables(results) if isinstance(results, dict) else []
    except (OSError, ValueError, KeyError, TypeError) as err:
        parser.exit(2, f'{parser.prog}: error: {args.results}: not readable results '
                       f'({type(err).__name__}: {err})\n')
    if not tables:
        parser.exit(2, f'{parser.prog}: error: {args.results}: holds no experiment results '
                       '(expected a report results.json or an experiment --json file)\n')
    for table in tables:
        print(table.to_markdown() if args.markdown else table.to_text())
        print()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
