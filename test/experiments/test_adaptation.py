# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The adaptation experiment: a switch of environment, online vs periodic batch, honesty check."""

import json

import pytest

from snet_ros.experiments import adaptation
from snet_ros.experiments.adaptation import recovery, run_adaptation, run_plateau_check

TINY = {'env_size': 96, 'retina_shape': (7, 7), 'n_sensors': 4, 'n_motors': 4, 'n_before': 100,
        'n_after': 300, 'eval_every': 50, 'n_offline_per_action': 3, 'offline_max_iter': 4,
        'n_test_per_action': 2, 'retrain_every': 150, 'retrain_window': 300,
        'retrain_max_iter': 2, 'offline_solvers': ('fast',), 'warm_max_iter': 3,
        'online_params': {'forgetting': 0.99, 'warmup': 50, 's_every': 10, 's_steps': 3},
        'refine_every': 20}
TINY_PLATEAU = {'env_size': 96, 'retina_shape': (7, 7), 'n_sensors': 4, 'n_motors': 4,
                'n_per_action': 3, 'passes': 2, 'batch_max_iter': 4, 'batch_size': 27,
                'batch_solvers': ('fast',), 'refine_rounds': 3}


@pytest.fixture(scope='module')
def result():
    return run_adaptation('texture', 'dstripes', seed=0, **TINY)


def test_recovery_finds_the_first_and_the_settled_points():
    curve = [(0, 0.5), (100, 0.2), (200, 0.3), (300, 0.21), (400, 0.2)]
    rec = recovery(curve, reference=0.2, tolerance=0.1)
    assert rec['target'] == pytest.approx(0.22)
    assert rec['first'] == 100 and rec['settled'] == 300
    assert recovery([(0, 0.5), (100, 0.4)], 0.2) == {'target': pytest.approx(0.22),
                                                     'first': None, 'settled': None}


def test_the_switch_makes_the_error_jump_for_both_learners(result):
    ref = result['reference']
    assert ref['model_a_on_b_rmse'] > 1.5 * ref['offline_b_rmse']
    for name in ('online', 'batch'):
        curve = dict((t, r) for t, r in result[name]['curve'])
        assert curve[100] > 1.5 * result[name]['rmse_before_switch']
        assert curve[0] == pytest.approx(ref['offline_a_rmse'])


def test_both_learners_are_evaluated_on_the_same_schedule(result):
    times = [t for t, _ in result['online']['curve']]
    assert times == [t for t, _ in result['batch']['curve']] == list(range(0, 401, 50))
    assert set(result['online']['recovery_at']) == {'0.1', '0.25', '0.5'}
    assert len(result['batch']['retrain_s']) == 2     # at 150 and 300 triplets
    assert result['online']['update_ms']['p50'] > 0


def test_online_learning_lowers_the_error_after_the_switch(result):
    curve = dict((t, r) for t, r in result['online']['curve'])
    assert curve[400] < 0.8 * curve[100]


def test_idle_time_refinement_is_a_third_learner_on_the_same_stream(result):
    refined, online = result['online_refine'], result['online']
    assert [t for t, _ in refined['curve']] == [t for t, _ in online['curve']]
    assert refined['curve'][0] == online['curve'][0]         # the same start
    assert refined['curve'] != online['curve']               # the rounds changed the model
    assert refined['refine_ms']['p50'] > 0
    without = run_adaptation('texture', 'dstripes', seed=0, **{**TINY, 'refine_every': 0})
    assert without['online_refine'] is None
    assert without['online']['curve'] == online['curve']


def test_same_seed_gives_the_same_curves(result):
    again = run_adaptation('texture', 'dstripes', seed=0, **TINY)
    assert again['online']['curve'] == result['online']['curve']
    assert again['batch']['curve'] == result['batch']['curve']
    assert again['reference'].keys() == result['reference'].keys()


def test_the_reference_is_the_best_of_the_offline_solvers():
    res = run_adaptation('texture', 'dstripes', seed=0,
                         **{**TINY, 'n_after': 50, 'offline_solvers': ('fast', 'alternating')})
    runs = res['reference']['offline_runs']
    assert [(r['env'], r['solver']) for r in runs] == [
        ('A', 'fast'), ('A', 'alternating'), ('B', 'fast'), ('B', 'alternating')]
    assert res['reference']['offline_b_rmse'] == min(r['test_rmse'] for r in runs[2:])
    assert [r['solver'] for r in res['reference']['warm_runs']] == ['fast', 'alternating']


def test_plateau_check_reports_the_gap_per_pass():
    res = run_plateau_check('texture', seed=0, **TINY_PLATEAU)
    assert [run['s_block'] for run in res['online_runs']] == ['S', 'joint']
    for run in res['online_runs']:
        assert len(run['online_rmse']) == len(run['gap']) == 2
        assert run['online_params']['forgetting'] == 1.0
        assert run['online_params']['s_block'] == run['s_block']
        assert run['gap'][-1] == pytest.approx(run['online_rmse'][-1] / res['batch_rmse'] - 1)
        assert 1 <= run['n_refine_rounds'] <= 3
        assert run['refined_gap'] == pytest.approx(run['refined_rmse'] / res['batch_rmse'] - 1)


def test_main_prints_the_table_and_writes_json(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(adaptation.QUICK, 'adaptation', TINY)
    monkeypatch.setitem(adaptation.QUICK, 'plateau', TINY_PLATEAU)
    out = tmp_path / 'adaptation.json'
    assert adaptation.main(['--quick', '--json', str(out)]) == 0
    printed = capsys.readouterr().out
    assert 'texture -> dstripes' in printed and 'periodic batch' in printed
    assert '<- switch' in printed and 'honesty' in printed and 'refinement rounds' in printed
    data = json.loads(out.read_text())
    assert set(data) == {'adaptation', 'plateau'}
    assert data['adaptation']['config']['seed'] == 0
