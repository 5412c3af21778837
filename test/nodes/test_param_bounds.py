# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Bounded node parameters: in ``ros2 param describe``, refused at start-up and when set."""

import subprocess
import sys

import pytest

from snet_ros.nodes import collector_node, learner_node, sim_node
from snet_ros.nodes._params import declare

TABLES = {'sim': sim_node.PARAMS, 'collector': collector_node.PARAMS,
          'learner': learner_node.PARAMS}
NUMERIC = [(node, p) for node, table in TABLES.items() for p in table
           if isinstance(p.default, (int, float)) and not isinstance(p.default, bool)]


@pytest.mark.parametrize('node, param', NUMERIC, ids=[f'{n}.{p.name}' for n, p in NUMERIC])
def test_every_numeric_parameter_has_an_upper_bound_and_its_default_passes(node, param):
    assert param.check is not None, f'{node}.{param.name} is not checked'
    assert param.check(param.default) is None, f'{node}.{param.name}: default refused'
    bounds = getattr(param.check, 'bounds', None)
    if bounds is None:      # a custom check: it must still refuse a huge value
        assert param.check(1e300) is not None, f'{node}.{param.name} takes 1e300'
        return
    lo, hi = bounds
    assert param.check(hi) is None and param.check(hi * 2 + 1) is not None
    assert param.check(float('nan')) is not None


@pytest.fixture
def rclpy_context(ros_domain_id):
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


def _node(context, overrides=()):
    import rclpy
    from rclpy.parameter import Parameter

    return rclpy.create_node('bounds_test', context=context, parameter_overrides=[
        Parameter(name, value=value) for name, value in overrides])


def test_the_bounds_are_in_the_descriptor_that_ros2_param_describe_shows(rclpy_context):
    node = _node(rclpy_context)
    try:
        declare(node, learner_node.PARAMS)
        (n_sensors,) = node.describe_parameters(['n_sensors'])
        assert (n_sensors.integer_range[0].from_value,
                n_sensors.integer_range[0].to_value) == (1, 4096)
        (val_fraction,) = node.describe_parameters(['val_fraction'])
        assert val_fraction.floating_point_range[0].to_value == 0.5
        (mode,) = node.describe_parameters(['mode'])
        assert not mode.integer_range and not mode.floating_point_range
    finally:
        node.destroy_node()


def test_a_set_outside_the_bounds_is_refused_with_the_reason(rclpy_context):
    from rclpy.parameter import Parameter

    node = _node(rclpy_context)
    try:
        declare(node, learner_node.PARAMS)
        (result,) = node.set_parameters([Parameter('train_every', value=10**9)])
        assert not result.successful
        assert 'train_every' in result.reason or '1000000' in result.reason
        assert node.get_parameter('train_every').value == 200
        (ok,) = node.set_parameters([Parameter('train_every', value=500)])
        assert ok.successful
    finally:
        node.destroy_node()


def test_a_buffer_size_typo_stops_the_learner_at_start(ros_domain_id, tmp_path):
    proc = subprocess.run(
        [sys.executable, '-m', 'snet_ros.nodes.learner_node', '--ros-args', '-p',
         'buffer_size:=500000000', '-p', 'model_path:=none'], capture_output=True, text=True,
        timeout=60, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    # one line naming the parameter and its range, no traceback
    assert proc.stderr.strip().splitlines() == [
        'learner: error: parameter buffer_size refused: Parameter buffer_size out of range. '
        'Min: 1, Max: 1000000, value: 500000000'], proc.stderr[-2000:]


@pytest.mark.parametrize('module, args, line', [
    ('learner_node', ['plateau_tol:=0', 'model_path:=none'],
     "learner: error: parameter plateau_tol refused: Trying to set parameter 'plateau_tol' to "
     "'0' of type 'INTEGER', expecting type 'DOUBLE'"),
    ('collector_node', ['retina_height:=100', 'retina_width:=100', 'quantiser_path:=none'],
     'collector: error: parameter retina_width refused: retina_height x retina_width = 10000 '
     'pixels, more than 4096 (64x64)'),
    ('sim_node', ['env_size:=16'],
     'sim: error: parameter env_size refused: Parameter env_size out of range. Min: 32, Max: '
     '8192, value: 16'),
])
def test_a_wrong_type_or_size_is_one_line_and_exit_2(ros_domain_id, tmp_path, module, args,
                                                      line):
    argv = [sys.executable, '-m', f'snet_ros.nodes.{module}', '--ros-args']
    for arg in args:
        argv += ['-p', arg]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert proc.stderr.strip().splitlines() == [line], proc.stderr[-2000:]


def test_a_wide_retina_that_replay_accepts_is_accepted():
    from snet_ros.nodes.collector_node import PARAMS
    (height,) = [p for p in PARAMS if p.name == 'retina_height']
    (width,) = [p for p in PARAMS if p.name == 'retina_width']
    assert height.check(16) is None and width.check(128) is None
