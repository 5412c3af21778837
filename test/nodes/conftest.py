# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Fixtures for the node tests: node processes, a listening rclpy node, a colcon install."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
PY_DIR = f'python{sys.version_info.major}.{sys.version_info.minor}'


def _ros_args(params, remaps=()):
    args = ['--ros-args']
    for name, value in params.items():
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        args += ['-p', f'{name}:={value}']
    for remap in remaps:
        args += ['-r', remap]
    return args


class NodeProcesses:
    """Start node entry points as subprocesses; all are stopped at teardown."""

    def __init__(self, tmp_path, env=None):
        self.tmp_path = tmp_path
        self.env = dict(os.environ if env is None else env)
        self.env.setdefault('PYTHONPATH', str(REPO_ROOT))
        self.env['PYTHONUNBUFFERED'] = '1'
        self.env['OMP_NUM_THREADS'] = self.env['OPENBLAS_NUM_THREADS'] = '1'
        self.procs = {}

    def start(self, name, module, params=None, remaps=(), executable=None, env=None):
        """Run ``python -m snet_ros.nodes.<module>`` (or ``executable``) with ROS args."""
        cmd = [str(executable)] if executable else [sys.executable, '-m',
                                                    f'snet_ros.nodes.{module}']
        cmd += _ros_args(params or {}, remaps)
        log = open(self.tmp_path / f'{name}.log', 'w')
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                env={**self.env, **(env or {})}, cwd=self.tmp_path)
        self.procs[name] = (proc, log)
        return proc

    def log(self, name):
        return (self.tmp_path / f'{name}.log').read_text()

    def alive(self, name):
        return self.procs[name][0].poll() is None

    def stop(self, name, sig=signal.SIGINT, timeout=10.0):
        proc, log = self.procs[name]
        if proc.poll() is None:
            proc.send_signal(sig)
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)
        log.close()
        return proc.returncode

    def stop_all(self):
        for name in list(self.procs):
            self.stop(name)


@pytest.fixture(autouse=True)
def ros_home(tmp_path, monkeypatch):
    """Point ``ROS_HOME`` (node files, ROS logs) into the test's folder, never ``~/.ros``."""
    path = tmp_path / 'ros_home'
    monkeypatch.setenv('ROS_HOME', str(path))
    return path


@pytest.fixture
def node_procs(tmp_path, ros_domain_id):
    """Return a :class:`NodeProcesses` in the test's own ROS domain."""
    procs = NodeProcesses(tmp_path)
    try:
        yield procs
    finally:
        procs.stop_all()


class Listener:
    """An rclpy node in the test process, spun in a thread, that records messages."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('test_listener', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages = {}
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 -- the context was shut down
            pass

    def record(self, msg_type, topic, qos=None):
        """Keep every message of ``topic`` in ``self.messages[topic]``."""
        from rclpy.qos import QoSProfile

        self.messages[topic] = []

        def callback(msg):
            with self.lock:
                self.messages[topic].append(msg)

        self.node.create_subscription(msg_type, topic, callback, qos or QoSProfile(depth=200))

    def got(self, topic):
        with self.lock:
            return list(self.messages[topic])

    def wait_for(self, predicate, timeout, what='condition', procs=None):
        """Poll ``predicate()`` until true; fail with ``what`` after ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return
            time.sleep(0.1)
        logs = ''
        if procs is not None:
            logs = '\n'.join(f'--- {n}\n{procs.log(n)[-3000:]}' for n in procs.procs)
        pytest.fail(f'timed out after {timeout} s waiting for {what}\n{logs}')

    def close(self):
        import rclpy

        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def listener(ros_domain_id):
    """Return a :class:`Listener` in the test's own ROS domain."""
    lis = Listener()
    try:
        yield lis
    finally:
        lis.close()


def last_json(messages):
    """Return the JSON dict of the last ``std_msgs/String`` in ``messages`` (or {})."""
    import json

    return json.loads(messages[-1].data) if messages else {}


@pytest.fixture
def json_status():
    """:func:`last_json` as a fixture."""
    return last_json


@pytest.fixture(scope='session')
def colcon_install(tmp_path_factory):
    """``colcon build`` of the repo into a temp workspace; return the install base."""
    colcon = Path(sys.executable).parent / 'colcon'
    if not colcon.exists():
        pytest.skip(f'colcon not installed next to {sys.executable}')
    ws = tmp_path_factory.mktemp('colcon_nodes_ws')
    env = dict(os.environ)
    for name in ('AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'CMAKE_PREFIX_PATH'):
        env.pop(name, None)
    env['COLCON_HOME'] = str(ws / 'colcon_home')
    env['PYTHONDONTWRITEBYTECODE'] = '1'
    cmd = [str(colcon), '--log-base', str(ws / 'log'), 'build', '--base-paths', str(REPO_ROOT),
           '--build-base', str(ws / 'build'), '--install-base', str(ws / 'install'),
           '--packages-select', 'snet_ros', '--event-handlers', 'console_direct-']
    proc = subprocess.run(cmd, cwd=ws, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f'colcon build failed:\n{proc.stdout}\n{proc.stderr}'
    return ws / 'install'


@pytest.fixture(scope='session')
def installed(colcon_install):
    """``(bin_dir, env)``: the colcon-built executables and what ``setup.bash`` would add."""
    prefix = colcon_install / 'snet_ros'
    env = {'PYTHONPATH': str(prefix / 'lib' / PY_DIR / 'site-packages'),
           'AMENT_PREFIX_PATH': str(prefix)}
    return prefix / 'lib' / 'snet_ros', env
