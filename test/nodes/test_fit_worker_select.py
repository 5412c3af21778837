# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner's batch fit chooses its model with the shared selection (no ROS, no process)."""

import os

import numpy as np
import pytest

from snet_ros.core.local import LocalResidual
from snet_ros.core.residual import ResidualSNet
from snet_ros.nodes._fit_worker import _Worker, snet_from_reply


def _request(motion=True, n=120, side=5, seed=0):
    rng = np.random.default_rng(seed)
    I0 = rng.random((n, side * side)).astype(np.float32)
    I1 = (I0 + 0.01 * rng.standard_normal(I0.shape)).astype(np.float32)  # nothing moves
    actions = rng.integers(0, 4, n)
    req = {'I0': I0, 'I1': I1, 'actions': actions, 'val': np.arange(90, n),
           'params': {'n_sensors': 4, 'n_motors': 2, 'n_actions': 4,
                      'retina_shape': [side, side], 'max_iter': 8, 'patience': 10,
                      'random_state': 0, 'time_budget_s': None}}
    if motion:
        req['motion'] = rng.standard_normal((n, 4))
    return req


@pytest.mark.parametrize('motion', [True, False])
def test_fit_keeps_the_candidate_with_the_lower_validation_rmse(motion):
    req = _request(motion)
    reply = _Worker(os.getppid()).fit(req)
    cands = reply['summary']['candidates']
    assert set(cands) == {'snet', 'residual', 'local'}
    best = min(cands, key=cands.get)
    assert reply['form'] == {'snet': 'paper', 'residual': 'residual', 'local': 'local'}[best]
    # on "nothing moves" data a form that contains the identity wins
    assert reply['form'] in ('residual', 'local') and cands['snet'] > cands[best]
    model = snet_from_reply(req['params'], reply, 25, 4)
    assert isinstance(model, (ResidualSNet, LocalResidual))
    val = req['val']
    rmse = model.rmse(req['I0'][val], req['I1'][val], req['actions'][val])
    assert rmse == pytest.approx(reply['summary']['rmse'], rel=1e-6)
    assert rmse == pytest.approx(cands[best], rel=1e-6)
    assert rmse < reply['summary']['patch_mean_rmse']


@pytest.mark.parametrize('form', ['residual', 'local'])
def test_each_form_comes_back_from_its_reply(form):
    req = _request()
    req['forms'] = (form,)
    reply = _Worker(os.getppid()).fit(req)
    assert reply['form'] in ('paper', form)
    model = snet_from_reply(req['params'], reply, 25, 4)
    cands = reply['summary']['candidates']
    best = min(cands, key=cands.get)
    val = req['val']
    assert model.rmse(req['I0'][val], req['I1'][val], req['actions'][val]) == pytest.approx(
        cands[best], rel=1e-6)


def test_paper_only_request_gives_an_snet():
    req = _request()
    req['forms'] = ('paper',)
    reply = _Worker(os.getppid()).fit(req)
    assert reply['form'] == 'paper' and set(reply['summary']['candidates']) == {'snet'}
    model = snet_from_reply(req['params'], reply, 25, 4)
    assert type(model).__name__ == 'SNet'
