# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""snet-inspect draws the residual and local forward models replay may write to model.npz."""

import numpy as np
import pytest

from snet_ros.core.local import LocalResidual
from snet_ros.core.residual import ResidualSNet
from snet_ros.tools.inspect_model import main


@pytest.mark.filterwarnings('ignore::snet_ros.core.errors.ConvergenceWarning')
@pytest.mark.parametrize('make', [
    lambda: ResidualSNet(4, 2, movement='free', max_iter=2, retina_shape=(5, 5)),
    lambda: LocalResidual(retina_shape=(5, 5)),
])
def test_inspect_draws_the_maps_of_every_form(make, tmp_path, capsys):
    rng = np.random.default_rng(0)
    I0 = rng.random((40, 25))
    I1 = I0 + 0.05 * rng.standard_normal(I0.shape)
    actions = rng.integers(0, 3, 40)
    model = make().fit(I0, I1, actions)
    model.save(tmp_path / 'm.npz')
    assert main([str(tmp_path / 'm.npz'), '--out', str(tmp_path / 'maps')]) == 0
    capsys.readouterr()
    for name in ('rf_map.png', 'mf_map.png', 'flow_action0.png', 'index.html'):
        assert (tmp_path / 'maps' / name).is_file(), name
