# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Issue 11 part 2: at the defaults, replay's model.npz beats the trivial predictors and nets."""

import importlib.util
import json
from pathlib import Path

import numpy as np

from snet_ros.core.triplets import Triplets
from snet_ros.tools.replay import load_replay_model, main

REPO = Path(__file__).resolve().parents[2]


def test_model_npz_of_the_shipped_down_looking_bag_beats_identity_patch_mean_and_nets(
        tmp_path, capsys):
    out = tmp_path / 'out'
    code = main([str(REPO / 'bags' / 'ardrone_sim.bag'), '--out', str(out), '--quiet'])
    capsys.readouterr()
    assert code == 0
    report = json.loads((out / 'report.json').read_text())
    models = report['models']
    chosen = report['model_file']['model']
    best = models[chosen]['test_rmse']
    for other in ('identity', 'patch_mean', 'tanh_nnet', 'linear_nnet'):
        assert best < models[other]['test_rmse'], (chosen, other, models)
    # chosen by validation among the forward-model candidates, not by test
    candidates = [n for n in models if n.startswith(('snet_', 'residual_')) or n == 'local']
    assert chosen == min(candidates, key=lambda n: models[n]['val_rmse'])
    # the file is that model: it reproduces the reported test RMSE on the test triplets
    model, quantiser, extra = load_replay_model(out / 'model.npz')
    assert extra['model'] == chosen and quantiser.n_actions_ == model.n_actions_
    triplets = Triplets.load(out / 'triplets.npz')
    test = triplets.subset(np.load(out / 'split.npz')['test'])
    assert np.all(test.on_chain)            # the test set keeps the non-overlapping pairs
    assert model.rmse(*test.as_fit_args()) == best
    # the scripts behind docs/FORWARD_MODEL.md's tables run on this output
    table = _bench('forward_model_table').row('D1', out)
    assert f'**{best:.4f}**' in table and f'| {chosen} |' in table
    assert _bench('forward_model_variants').main([str(out), '--quick']) == 0
    printed = capsys.readouterr().out
    assert 'x identity' in printed and 'local, 3 bands, 5x5 (default)' in printed


def _bench(name):
    spec = importlib.util.spec_from_file_location(name, REPO / 'bench' / f'{name}.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
