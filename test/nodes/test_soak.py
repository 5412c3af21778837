# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""A ten-minute flight (one minute of wall time) through bench/soak.py: behaviour only.

No triplet is lost or duplicated between the collector, the learner and a listener, and
predictions flow every flight minute through several retrains. Memory is the full soak's
business (bench/soak.py, figures in bench/SOAK.md): one minute is too short to judge it.
"""

import importlib.util
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow
SOAK = Path(__file__).resolve().parents[2] / 'bench' / 'soak.py'


def test_short_soak_loses_no_triplet_and_keeps_predicting(ros_domain_id, tmp_path):
    spec = importlib.util.spec_from_file_location('soak', SOAK)
    soak = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(soak)
    result = soak.run_soak(flight_s=600.0, time_scale=10.0, camera_rate_hz=20.0, warmup_min=2,
                           train_every=150, buffer_size=300, workdir=tmp_path,
                           log=lambda text: None, domain_id=ros_domain_id)
    checks = result['checks']
    assert checks['no_triplet_duplicated'] and checks['no_triplet_lost'], result['triplets']
    assert result['triplets']['published'] >= 1000
    assert checks['predictions_every_minute'], result['predictions']
    assert result['n_trainings'] >= 4
