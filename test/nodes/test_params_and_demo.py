# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Parameters: YAML defaults match the nodes, bad values are refused; the demo runs."""

from pathlib import Path
import py_compile
import subprocess
import sys

import numpy as np
import pytest
import yaml

from snet_ros.nodes import collector_node, learner_node, sim_node
from snet_ros.tools.inspect_model import load_any_model

REPO_ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize('module, node', [(sim_node, 'sim'), (collector_node, 'collector'),
                                          (learner_node, 'learner')])
def test_config_yaml_holds_every_parameter_with_its_default(module, node):
    config = yaml.safe_load((REPO_ROOT / 'config' / f'{node}.yaml').read_text())
    values = config[node]['ros__parameters']
    assert values == {p.name: p.default for p in module.PARAMS}
    assert all(p.description for p in module.PARAMS)


def test_an_invalid_parameter_stops_the_node_at_start_with_the_reason(ros_domain_id):
    proc = subprocess.run(
        [sys.executable, '-m', 'snet_ros.nodes.collector_node', '--ros-args', '-p',
         'image_transport:=carrier_pigeon'], capture_output=True, text=True, timeout=60,
        cwd=REPO_ROOT)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "collector: error: parameter image_transport refused: must be one of ('raw', "
        "'compressed'), got 'carrier_pigeon'"], proc.stderr[-2000:]


def test_launch_file_compiles():
    py_compile.compile(str(REPO_ROOT / 'launch' / 'snet.launch.py'), doraise=True)


def _demo(tmp_path, *args, duration, timeout):
    model_path = tmp_path / 'm.npz'
    proc = subprocess.run(
        [sys.executable, '-m', 'snet_ros.tools.demo', '--duration', str(duration),
         '--print-every', '2', '--model-path', str(model_path), *args], capture_output=True,
        text=True, timeout=timeout, cwd=REPO_ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = [line for line in proc.stdout.splitlines() if 'collector:' in line]
    assert lines and 'learner:' in lines[-1]
    return proc.stdout, lines[-1], model_path


@pytest.mark.slow
def test_demo_starts_three_nodes_shows_progress_and_stops_cleanly(ros_domain_id, tmp_path):
    # The flight clock starts once the nodes report, so triplets flow within the 12 s however
    # slowly the machine started them. Whether the first training (250 triplets) ends within
    # them depends on the load; either way the demo's last words must match the file.
    out, last, model_path = _demo(tmp_path, duration=12, timeout=200)
    assert f'ROS_DOMAIN_ID={ros_domain_id}' in out
    assert 'nodes up after' in out
    assert ' 0 triplets' not in last and ' 0 received' not in last, last
    if model_path.exists():
        model, _ = load_any_model(model_path)
        assert f'snet-inspect {model_path}' in out and np.all(np.isfinite(model.S_)), out
    else:
        assert 'no model was saved' in out and 'snet-inspect' not in out, out


@pytest.mark.slow
def test_demo_in_online_mode_saves_the_model_it_names(ros_domain_id, tmp_path):
    # The online learner starts after 100 triplets and checkpoints on Ctrl-C.
    out, last, model_path = _demo(tmp_path, '--mode', 'online', duration=30, timeout=120)
    assert ' 0 triplets' not in last and ' 0 received' not in last, last
    assert f'model in {model_path}' in out and f'snet-inspect {model_path}' in out, out
    model, _ = load_any_model(model_path)
    assert model.S_.shape == (6, 81) and np.all(np.isfinite(model.P_))


def test_demo_progress_splits_exafference_by_the_sims_object():
    from snet_ros.tools.demo import DT_NS, _exafference_summary

    stamps = [k * DT_NS for k in range(1, 11)]
    state = {'scores': [(t, 5.0 if k in (4, 5, 6) else 1.0) for k, t in enumerate(stamps)],
             'object': {t: k in (4, 5) for k, t in enumerate(stamps)}}
    # frame 6 (stamped at its i1) still has the object in its i0
    assert _exafference_summary(state) == (' | exafference: object in view 5.00 (n=3), '
                                           'not 1.00 (n=7)')
    state = {'scores': [(t, 1.0) for t in stamps], 'object': {}}
    assert _exafference_summary(state) == ' | exafference 1.00 (no object yet)'
