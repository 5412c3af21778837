# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Path parameters: '' is the ROS_HOME default, 'none' turns the file off, others are paths."""

from snet_ros.nodes._files import resolve_path, ros_home


def test_empty_means_a_file_under_ros_home_whose_folder_is_created(ros_home):
    path = resolve_path('', 'snet_model.npz')
    assert path == str(ros_home / 'snet_ros' / 'snet_model.npz')
    assert (ros_home / 'snet_ros').is_dir()


def test_without_ros_home_the_default_is_under_dot_ros_in_home(monkeypatch, tmp_path):
    monkeypatch.delenv('ROS_HOME')
    monkeypatch.setenv('HOME', str(tmp_path))
    assert ros_home() == str(tmp_path / '.ros')
    assert resolve_path('', 'q.npz') == str(tmp_path / '.ros' / 'snet_ros' / 'q.npz')


def test_none_turns_the_file_off_and_other_values_are_paths(monkeypatch, tmp_path):
    assert resolve_path('none', 'x.npz') == resolve_path(' None ', 'x.npz') == ''
    monkeypatch.setenv('HOME', str(tmp_path))
    assert resolve_path('~/models/m.npz', 'x.npz') == str(tmp_path / 'models' / 'm.npz')
    monkeypatch.chdir(tmp_path)
    assert resolve_path('rel/m.npz', 'x.npz') == str(tmp_path / 'rel' / 'm.npz')
    assert (tmp_path / 'rel').is_dir()
