# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``snet-experiment``: subcommands print the tables, progress goes to stderr, --json works."""

import json
from pathlib import Path

import pytest

from snet_ros.tools import experiment


def test_compare_prints_tables_counts_and_writes_json(tmp_path, capsys):
    out = tmp_path / 'res.json'
    rc = experiment.main(['compare', '--protocol', 'rz', '--quick', '--runs', '1',
                          '--n-per-action', '3', '--json', str(out)])
    assert rc == 0
    cap = capsys.readouterr()
    assert 'Table I, ExpRZ: SNet vs NNet' in cap.out
    assert 'Table II, ExpRZ: SNet vs nNNet' in cap.out
    assert 'SNet beat both nets in' in cap.out and 'RFs contiguous in' in cap.out
    assert 'oracle warp' in cap.out
    assert 'SNet fitted in' in cap.err and 'nNNet fitted in' in cap.err   # progress on stderr
    res = json.loads(out.read_text())
    for name in ('SNet', 'NNet', 'nNNet'):
        entry = res['models'][name]
        for key in ('rmse_mean', 'rmse_std', 'rmse_runs', 'params_all', 'params_nonzero',
                    'params_ge_1e-3'):
            assert key in entry
    s = res['settings']
    assert s['seed'] == 0 and s['runs'] == 1 and s['protocol'] == 'rz'
    assert s['environment'] == 'texture' and s['n_per_action']['train'] == 3
    assert s['version'] and s['command'].startswith('snet-experiment compare')


def test_compare_reports_a_missing_environment_file_without_traceback(tmp_path, capsys):
    rc = experiment.main(['compare', '--quick', '--environment', str(tmp_path / 'no.png')])
    assert rc == 2
    assert 'no such image file' in capsys.readouterr().err


def test_parser_knows_every_subcommand():
    parser = experiment.build_parser()
    for cmd in ('compare', 'size', 'environment', 'drone'):
        assert parser.parse_args([cmd]).command == cmd
    assert parser.parse_args(['report', '--out', 'x', '--quick']).quick
    with pytest.raises(SystemExit):
        parser.parse_args(['report'])          # --out is required


def test_drone_subcommand_names_a_bad_recording(tmp_path, capsys):
    rc = experiment.main(['drone', '--quick', '--recording', str(tmp_path / 'nope.bag')])
    assert rc == 2
    assert 'cannot build triplets' in capsys.readouterr().err


def test_console_script_points_to_main():
    setup = (Path(__file__).resolve().parents[2] / 'setup.py').read_text()
    assert 'snet-experiment = snet_ros.tools.experiment:main' in setup
