# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``/diagnostics``: each node reports a status named after it, with levels from its counters.

The first test also checks where the files go: the learner's model and the collector's
quantiser default to ``$ROS_HOME/snet_ros/`` (``ROS_HOME`` is the test's own folder, see the
``ros_home`` fixture), created at start.
"""

import os
import signal
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
from rclpy.qos import QoSProfile

from snet_ros.io.images import image_fields
from snet_ros.nodes import _diagnostics as _diag

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
LEVEL = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', DiagnosticStatus.STALE: 'STALE'}


def _statuses(listener, name):
    return [s for msg in listener.got('/diagnostics') for s in msg.status if s.name == name]


def _last(listener, name):
    found = _statuses(listener, name)
    return found[-1] if found else None


def _values(status):
    return {kv.key: kv.value for kv in status.values}


def _wait_level(listener, name, level, procs, timeout=30, contains=''):
    def ok():
        last = _last(listener, name)
        return last is not None and last.level == level and contains in last.message
    listener.wait_for(ok, timeout, f'{name} at {LEVEL[level]} ({contains!r})', procs)
    return _last(listener, name)


def _record(listener):
    listener.record(DiagnosticArray, '/diagnostics', QoSProfile(depth=100))


# -- the shared helper, without DDS ---------------------------------------------------------------

def test_worst_keeps_the_most_severe_findings_and_an_ok_message_otherwise():
    E, W = _diag.ERROR, _diag.WARN
    assert _diag.worst([], 'all fine') == (_diag.OK, 'all fine')
    assert _diag.worst([(W, 'a'), (E, 'b'), (W, 'c'), (E, 'd')], 'fine') == (E, 'b; d')
    assert _diag.worst([(W, 'a')], 'fine') == (W, 'a')


def test_diagnostic_array_holds_one_named_status_with_text_values():
    from builtin_interfaces.msg import Time

    msg = _diag.diagnostic_array(Time(sec=5), 'learner', _diag.WARN, 'careful',
                           {'n': 3, 'rmse': 0.123456789, 'model': None, 'mode': 'batch'})
    assert msg.header.stamp.sec == 5 and len(msg.status) == 1
    status = msg.status[0]
    assert status.name == 'learner' and status.level == WARN and status.message == 'careful'
    assert _values(status) == {'n': '3', 'rmse': '0.123457', 'model': '', 'mode': 'batch'}


def test_recent_counts_the_growth_over_the_window_only():
    class FakeNode:
        def create_publisher(self, *args):
            return None

        def create_timer(self, *args):
            return None

    diag = _diag.DiagnosticsPublisher(FakeNode(), dict, None, window_s=10.0)
    t0 = diag.history[0][0]
    # counters start at 0: what happened before the first tick counts
    assert diag.recent(t0 + 1, {'n_bad': 2, 'mode': 'x', 'flag': True}) == {'n_bad': 2}
    assert diag.recent(t0 + 5, {'n_bad': 3}) == {'n_bad': 3}
    assert diag.recent(t0 + 12, {'n_bad': 3}) == {'n_bad': 1}     # since the tick at t0 + 1
    assert diag.recent(t0 + 25, {'n_bad': 3}) == {'n_bad': 0}     # the problem is 20 s old


# -- the nodes over DDS ---------------------------------------------------------------------------

def test_each_node_reports_its_own_status_and_files_go_under_ros_home(node_procs, listener,
                                                                     ros_home):
    _record(listener)
    node_procs.start('sim', 'sim_node', {'camera_rate_hz': 10.0, 'camera_width': 32,
                                         'camera_height': 32})
    node_procs.start('collector', 'collector_node', {'retina_height': 7, 'retina_width': 7})
    node_procs.start('learner', 'learner_node', {'n_sensors': 4, 'n_motors': 4})
    listener.wait_for(lambda: all(_last(listener, n) for n in ('sim', 'collector', 'learner')),
                      40, 'a status from each node', node_procs)
    sim = _wait_level(listener, 'sim', OK, node_procs)
    assert 'texture' in sim.message and int(_values(sim)['n_frames']) > 0
    # the collector hears the sim's camera and odometry and warms its quantiser up
    collector = _wait_level(listener, 'collector', OK, node_procs, contains='warming up')
    values = _values(collector)
    assert int(values['n_images']) > 0 and int(values['n_poses']) > 0
    assert values['quantiser_path'] == str(ros_home / 'snet_ros' / 'quantiser.npz')
    learner = _wait_level(listener, 'learner', OK, node_procs)
    values = _values(learner)
    assert values['mode'] == 'batch' and values['n_received'] == '0'
    assert 'waiting for snet/triplets' in learner.message
    model_path = ros_home / 'snet_ros' / 'snet_model.npz'
    assert values['model_path'] == str(model_path)
    assert model_path.parent.is_dir()                      # created on start
    assert str(model_path) in node_procs.log('learner')   # the resolved path is logged
    # every message holds exactly one status, stamped
    assert all(len(m.status) == 1 and m.header.stamp.sec > 0
               for m in listener.got('/diagnostics'))
    # Ctrl-C on a learner without a model writes nothing; the ROS logs went to ROS_HOME too
    node_procs.stop('learner')
    assert not model_path.exists()
    assert (ros_home / 'log').is_dir()


def test_collector_reports_error_when_every_image_is_dropped_then_warns(node_procs, listener):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Image

    _record(listener)
    node_procs.start('collector', 'collector_node', {'retina_height': 7, 'retina_width': 7})
    images = listener.node.create_publisher(Image, 'camera/image_raw', QoSProfile(depth=50))
    odom = listener.node.create_publisher(Odometry, 'odom', QoSProfile(depth=50))
    listener.wait_for(lambda: images.get_subscription_count() >= 1
                      and odom.get_subscription_count() >= 1, 30, 'the collector', node_procs)
    status = _wait_level(listener, 'collector', WARN, node_procs, contains='no camera images')
    assert 'no poses' in status.message
    rng = np.random.default_rng(0)
    t0 = 1000 * 10**9

    def image(k, broken=False):
        msg = Image(**image_fields(rng.uniform(0, 1, (16, 16)), 'mono8'))
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t0 + k * 250_000_000, 10**9)
        if broken:
            msg.step = 3     # a 16-pixel mono8 row needs 16 bytes
        return msg

    for k in range(5):
        images.publish(image(k, broken=True))
    status = _wait_level(listener, 'collector', ERROR, node_procs, contains='were dropped')
    assert 'all 5 images' in status.message
    for k in range(5, 25):
        pose = Odometry()
        pose.header.stamp = image(k).header.stamp
        pose.pose.pose.orientation.w = 1.0
        odom.publish(pose)
        images.publish(image(k))
        time.sleep(0.02)
    status = _wait_level(listener, 'collector', WARN, node_procs, contains='malformed')
    values = _values(status)
    assert values['n_malformed_images'] == '5' and int(values['n_images']) == 25
    assert 'no camera images' not in status.message


def test_learner_warns_after_its_model_worker_is_restarted(node_procs, listener):
    _record(listener)
    node_procs.start('learner', 'learner_node', {'status_period_s': 0.3})
    first = _wait_level(listener, 'learner', OK, node_procs)
    pid = int(_values(first)['worker_pid'])
    os.kill(pid, signal.SIGKILL)
    status = _wait_level(listener, 'learner', WARN, node_procs, contains='worker restarts')
    values = _values(status)
    assert values['n_worker_restarts'] == '1' and int(values['worker_pid']) != pid
    assert node_procs.alive('learner')


def test_sim_warns_when_an_environment_switch_fails(node_procs, listener, tmp_path):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    _record(listener)
    node_procs.start('sim', 'sim_node', {'camera_width': 16, 'camera_height': 16})
    _wait_level(listener, 'sim', OK, node_procs)
    not_an_image = tmp_path / 'notes.txt'
    not_an_image.write_text('not an image')
    params = AsyncParameterClient(listener.node, 'sim')
    assert params.wait_for_services(timeout_sec=10)
    future = params.set_parameters([Parameter('environment', value=str(not_an_image))])
    listener.wait_for(future.done, 10, 'set_parameters', node_procs)
    assert all(r.successful for r in future.result().results)  # a file: accepted, then fails
    status = _wait_level(listener, 'sim', WARN, node_procs, contains='cannot switch')
    values = _values(status)
    assert values['environment'] == 'texture' and int(values['n_switch_errors']) > 0
