# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The comparison experiment (IV-B) as a library function, on tiny data."""

import json

import numpy as np
import pytest

from snet_ros.experiments import compare
from snet_ros.experiments.tables import compare_tables

TINY = dict(runs=2, seed=3, environment='texture', n_per_action=4, max_iter=4, env_size=256,
            tanh_max_iter=20)


@pytest.fixture(scope='module')
def result():
    return compare.run_compare('xy', **TINY)


def test_run_compare_is_json_serialisable(result):
    assert json.loads(json.dumps(result))['experiment'] == 'compare'


def test_run_compare_reports_every_model_with_per_run_values(result):
    assert set(result['models']) == set(compare.MODEL_NAMES)
    for entry in result['models'].values():
        assert len(entry['rmse_runs']) == 2
        assert entry['rmse_mean'] == pytest.approx(np.mean(entry['rmse_runs']))
        assert entry['rmse_std'] == pytest.approx(np.std(entry['rmse_runs'], ddof=1))
        for key in ('params_all', 'params_nonzero', 'params_ge_1e-3'):
            assert key in entry
    assert result['models']['SNet']['params_all'] == 3483
    assert result['models']['NNet']['params_all'] == 5013


def test_run_compare_records_settings_and_seeds(result):
    s = result['settings']
    assert s['seeds'] == [3, 4]
    assert s['protocol'] == 'xy' and s['runs'] == 2
    assert s['n_per_action'] == {'train': 4, 'val': 2, 'test': 4}
    assert s['version']


def test_run_compare_counts_wins_and_contiguity_per_run(result):
    runs = result['runs']
    assert result['summary']['snet_beat_both'] == sum(r['snet_beat_both'] for r in runs)
    assert result['summary']['rfs_contiguous'] == sum(r['rfs_contiguous'] for r in runs)
    for r in runs:
        assert r['snet_beat_both'] == (r['rmse']['SNet'] < min(r['rmse']['NNet'],
                                                               r['rmse']['nNNet']))
        assert r['rfs_contiguous'] == all(n == 1 for n in r['rf_components'].values())


def test_run_compare_same_seed_gives_same_rmse(result):
    again = compare.run_compare('xy', **dict(TINY, runs=1))
    assert again['runs'][0]['rmse'] == pytest.approx(result['runs'][0]['rmse'])


def test_compare_tables_show_ours_beside_the_paper(result):
    t1 = compare_tables(result)[0]
    rows = {row[0]: row for row in t1.rows}
    assert rows['All parameters'][1:4] == ['3483', '5013', '1.44']
    assert rows['Average RMSE'][4] == '0.1004'
    assert 'SNet beat both nets in' in compare_tables(result)[-1].note


def test_action_id_finds_paper_actions_and_refuses_unknown():
    assert compare.action_id('xy', (4, 4)) == 80
    assert compare.action_id('rz', (50, 1.0)) == 9 * 4 + 6
    with pytest.raises(ValueError, match='no action'):
        compare.action_id('xy', (5, 0))


def test_run_compare_refuses_zero_runs():
    with pytest.raises(ValueError, match='runs'):
        compare.run_compare('xy', **dict(TINY, runs=0))


# -- the paper's main outcome --------------------------------------------------------------------

# Large enough for the ranking to hold with a margin: on seeds 0..3 SNet's test RMSE is
# 0.155-0.157, the linear NNet's 0.171-0.173, the tanh nNNet's 0.167-0.169, identity's 0.216,
# the oracle warp's 0.100-0.102 (python /tmp/cmp_probe.py-style loop over run_compare).
RANKED = dict(runs=1, seed=0, environment='texture', n_per_action=20, max_iter=40,
              env_size=256, tanh_max_iter=200)


@pytest.fixture(scope='module')
def ranked():
    return compare.run_compare('xy', **RANKED)['models']


@pytest.mark.slow
def test_snet_beats_identity_and_both_nets_and_the_oracle_beats_snet(ranked):
    rmse = {name: m['rmse_mean'] for name, m in ranked.items()}
    msg = ', '.join(f'{k} {v:.4f}' for k, v in rmse.items())
    assert rmse['SNet'] < 0.97 * min(rmse['NNet'], rmse['nNNet']), msg
    assert rmse['SNet'] < 0.9 * rmse['identity'], msg
    assert rmse['SNet'] < 0.9 * rmse['patch mean'], msg
    # The oracle knows the true warp: the upper bound a learned model stays above.
    assert rmse['oracle warp'] < 0.9 * rmse['SNet'], msg


@pytest.mark.slow
def test_snet_uses_fewer_parameters_than_the_nets(ranked):
    # Table I's other half: SNet's nonzero parameters are far fewer than the nets' (all used).
    assert ranked['SNet']['params_all'] < ranked['NNet']['params_all']
    assert ranked['SNet']['params_nonzero'] < 0.5 * ranked['NNet']['params_nonzero']


def test_paired_tests_match_scipy_wilcoxon_and_flag_significance():
    from scipy.stats import wilcoxon
    rng = np.random.default_rng(0)
    snet = list(0.10 + 0.002 * rng.random(8))
    nnet = [v + 0.01 + 0.001 * k for k, v in enumerate(snet)]     # SNet lower in every run
    tied = list(snet)
    tests = compare.paired_tests({'SNet': snet, 'NNet': nnet, 'nNNet': tied})
    t = tests['NNet']
    ref = wilcoxon(snet, nnet, alternative='two-sided')
    assert t['p_value'] == pytest.approx(ref.pvalue) and t['statistic'] == ref.statistic
    assert t['p_value'] == pytest.approx(2 / 2 ** 8)               # exact: all 8 signs agree
    assert t['significant'] and t['snet_lower'] == 8 and t['median_diff'] < 0
    assert tests['nNNet']['p_value'] is None and not tests['nNNet']['significant']
    assert 'zero' in tests['nNNet']['note']


def test_paired_tests_say_when_too_few_runs_can_reach_significance():
    t = compare.paired_tests({'SNet': [0.1, 0.2], 'NNet': [0.2, 0.3], 'nNNet': [0.3, 0.1]})
    assert t['NNet']['p_value'] == pytest.approx(0.5) and not t['NNet']['significant']
    assert 'cannot reach p < 0.05' in t['NNet']['note']
    with pytest.raises(ValueError, match='pairs them by run'):
        compare.paired_tests({'SNet': [0.1, 0.2], 'NNet': [0.2], 'nNNet': [0.3, 0.1]})


def test_run_compare_reports_and_tabulates_the_paired_tests(result):
    tests = result['paired_tests']
    assert set(tests) == {'NNet', 'nNNet'}
    for net, t in tests.items():
        assert t['n_runs'] == 2
        assert t['snet_lower'] == sum(r['rmse']['SNet'] < r['rmse'][net] for r in result['runs'])
    table = next(t for t in compare_tables(result) if t.key == 'compare-xy-tests')
    assert [row[0] for row in table.rows] == ['SNet vs NNet', 'SNet vs nNNet']
    assert table.rows[0][5] == ('n/a' if tests['NNet']['p_value'] is None
                                else f"{tests['NNet']['p_value']:.3g}")
