# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Contiguous receptive fields emerge (paper IV-B) at the node tests' size, as a rate.

One fit's RFs are not always contiguous: now and then one field ends in two pieces. So the rate
over a fixed set of seeds is asserted, never one fit retried until it passes. The size is the
end-to-end node test's learner: 9x9 retina, 6 RFs and 6 MFs, about 250 triplets, 200
iterations, SNet's default start.
"""

import warnings

import numpy as np
import pytest

from snet_ros.core.errors import ConvergenceWarning
from snet_ros.core.model import SNet
from snet_ros.sim import ACT_XY, make_environment, make_triplets
from snet_ros.viz.maps import contiguous_rfs

N_FITS = 12
# Measured 18 of 20 contiguous on seeds 0..19; with a true rate of 0.9, 7 or fewer of 12
# happen with probability 0.004.
MIN_CONTIGUOUS = 8


@pytest.mark.slow
def test_most_fits_at_the_node_size_have_contiguous_receptive_fields():
    env = make_environment('texture', 256, random_state=0)
    contiguous = []
    for seed in range(N_FITS):
        data = make_triplets(env, ACT_XY, n_per_action=3, retina_shape=(9, 9),
                             random_state=seed)
        model = SNet(6, 6, n_actions=int(data.n_actions), retina_shape=(9, 9), max_iter=200,
                     random_state=seed)
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', ConvergenceWarning)
            model.fit(data.I0, data.I1, data.actions)
        contiguous.append(contiguous_rfs(model.S_, (9, 9)))
    print(f'\ncontiguous RFs in {sum(contiguous)} of {N_FITS} fits: {np.flatnonzero(contiguous)}')
    assert sum(contiguous) >= MIN_CONTIGUOUS, contiguous
