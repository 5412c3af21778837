# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The package builds with colcon into the layout ``ros2 run snet_ros <node>`` expects."""

import ast
import os
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
ROS_EXECUTABLES = ('sim', 'collector', 'learner', 'replay')
PY_DIR = f'python{sys.version_info.major}.{sys.version_info.minor}'


def _colcon():
    # The colcon of the interpreter running the tests, so it builds for that interpreter.
    return Path(sys.executable).parent / 'colcon'


def _clean_env(tmp_path):
    """Environment for colcon: no stale prefixes of other workspaces, no user defaults."""
    env = dict(os.environ)
    # A sourced workspace or /opt/ros elsewhere would leak into the build (and colcon warns
    # about every listed prefix that doesn't exist); the ros-jazzy wheels need none of them.
    for name in ('AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'CMAKE_PREFIX_PATH'):
        env.pop(name, None)
    env['COLCON_HOME'] = str(tmp_path / 'colcon_home')
    env['PYTHONDONTWRITEBYTECODE'] = '1'
    return env


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory):
    """Run ``colcon build`` of the repo once into a temp workspace; return the install base."""
    colcon = _colcon()
    if not colcon.exists():
        pytest.skip(f'colcon not installed next to {sys.executable}')
    ws = tmp_path_factory.mktemp('colcon_ws')
    cmd = [
        str(colcon), '--log-base', str(ws / 'log'),
        'build',
        '--base-paths', str(REPO_ROOT),
        '--build-base', str(ws / 'build'),
        '--install-base', str(ws / 'install'),
        '--packages-select', 'snet_ros',
        '--event-handlers', 'console_direct-',
    ]
    proc = subprocess.run(
        cmd, cwd=ws, env=_clean_env(ws), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f'colcon build failed:\n{proc.stdout}\n{proc.stderr}'
    return ws / 'install'


def test_colcon_build_installs_ros_executables_in_lib_snet_ros(colcon_install):
    for name in ROS_EXECUTABLES:
        path = colcon_install / 'snet_ros' / 'lib' / 'snet_ros' / name
        assert path.is_file(), f'missing {path}'
        assert os.access(path, os.X_OK), f'not executable: {path}'


def test_colcon_build_installs_package_xml_and_ament_marker(colcon_install):
    share = colcon_install / 'snet_ros' / 'share'
    package_xml = share / 'snet_ros' / 'package.xml'
    assert package_xml.is_file()
    assert ET.parse(package_xml).getroot().findtext('name') == 'snet_ros'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'snet_ros').is_file()


def test_colcon_build_installs_config_yaml_under_share(colcon_install):
    sources = sorted(p.name for p in (REPO_ROOT / 'config').glob('*.yaml'))
    assert sources, 'config/*.yaml is empty'
    installed = colcon_install / 'snet_ros' / 'share' / 'snet_ros' / 'config'
    assert sorted(p.name for p in installed.glob('*.yaml')) == sources


def test_colcon_installed_package_imports_from_install_tree(colcon_install, tmp_path):
    site = colcon_install / 'snet_ros' / 'lib' / PY_DIR / 'site-packages'
    env = _clean_env(tmp_path)
    # What sourcing install/setup.bash would add; cwd is elsewhere so the checkout can't win.
    env['PYTHONPATH'] = str(site)
    proc = subprocess.run(
        [sys.executable, '-c', 'import snet_ros; print(snet_ros.__file__)'],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert Path(proc.stdout.strip()).resolve().is_relative_to(site.resolve())


def test_colcon_installs_the_built_in_photographs_with_their_licence(colcon_install, tmp_path):
    site = colcon_install / 'snet_ros' / 'lib' / PY_DIR / 'site-packages'
    textures = site / 'snet_ros' / 'sim' / 'textures'
    assert sorted(p.name for p in textures.iterdir()) == ['SOURCE.md', 'brick.png', 'grass.png',
                                                           'gravel.png']
    env = _clean_env(tmp_path)
    env['PYTHONPATH'] = str(site)
    proc = subprocess.run(
        [sys.executable, '-c', "from snet_ros.sim import get_environment as g; "
         "print(g('gravel').shape)"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == '(512, 512)'


def test_package_xml_declares_ament_python_and_apache_license():
    root = ET.parse(REPO_ROOT / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.findtext('export/build_type') == 'ament_python'
    assert root.findtext('license') == 'Apache-2.0'
    exec_depends = {e.text for e in root.findall('exec_depend')}
    assert {'rclpy', 'sensor_msgs', 'python3-numpy', 'python3-opencv'} <= exec_depends


def test_pip_only_dependencies_stay_out_of_package_xml_and_in_install_requires():
    # rosbags and pymavlink have no rosdep key; listing them would make
    # `rosdep install --from-paths . --ignore-src` fail for every dependency.
    root = ET.parse(REPO_ROOT / 'package.xml').getroot()
    depends = {e.text for e in root if e.tag.endswith('depend')}
    pip_only = {'rosbags', 'pymavlink'}
    assert not pip_only & depends, f'package.xml lists pip-only packages: {pip_only & depends}'
    setup_py = ast.parse((REPO_ROOT / 'setup.py').read_text())
    requires = next(ast.literal_eval(kw.value) for node in ast.walk(setup_py)
                    if isinstance(node, ast.Call) for kw in node.keywords
                    if kw.arg == 'install_requires')
    assert pip_only <= set(requires), f'setup.py install_requires lacks {pip_only - set(requires)}'


def test_ros_domain_id_fixture_gives_a_locked_localhost_domain(ros_domain_id):
    assert 1 <= ros_domain_id <= 101
    assert os.environ['ROS_DOMAIN_ID'] == str(ros_domain_id)
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    # Another process asking now (a demo, a soak, another test run) gets a different id.
    code = ('from snet_ros.tools._domain import lock_free_domain_id; '
            'print(lock_free_domain_id()[0])')
    env = {**os.environ, 'PYTHONPATH': str(REPO_ROOT)}
    proc = subprocess.run(
        [sys.executable, '-c', code], capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout) != ros_domain_id
