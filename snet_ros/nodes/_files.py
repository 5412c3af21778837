# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Where the nodes keep their files: under ``$ROS_HOME/snet_ros/`` unless told otherwise.

ROS keeps per-user state in ``$ROS_HOME`` (default ``~/.ros``; logs go to its ``log/``), so a
node started by ``ros2 launch`` from any directory finds and writes the same files, and a source
tree is never littered with checkpoints. A path parameter means:

- ``''`` (the default): ``$ROS_HOME/snet_ros/<default_name>``;
- ``'none'``: no file;
- anything else: that path (``~`` expanded, made absolute against the working directory).
"""

import os

__all__ = ['OFF', 'ros_home', 'resolve_path']

#: The value of a path parameter that turns the file off.
OFF = 'none'


def ros_home() -> str:
    """``$ROS_HOME`` or ``~/.ros``, absolute."""
    return os.path.abspath(os.path.expanduser(os.environ.get('ROS_HOME') or '~/.ros'))


def resolve_path(value: str, default_name: str) -> str:
    """Return the absolute file path that ``value`` means ('' for :data:`OFF`).

    Creates the folder the file goes in, so a first save cannot fail for a missing folder.
    """
    if value.strip().lower() == OFF:
        return ''
    if value:
        path = os.path.abspath(os.path.expanduser(value))
    else:
        path = os.path.join(ros_home(), 'snet_ros', default_name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    return path
