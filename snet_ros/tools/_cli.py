# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""What every command-line tool of snet_ros shares: reading its arguments."""

import sys
from typing import Optional, Sequence


def command_line_args(args: Optional[Sequence[str]] = None) -> list[str]:
    """Return the tool's own arguments: ``args`` (or ``sys.argv[1:]``) without ROS arguments.

    ``ros2 run snet_ros replay ... --ros-args -r __node:=x`` appends ROS arguments that argparse
    would refuse. rclpy strips them when it is importable; otherwise every ``--ros-args ...``
    block (up to ``--`` or the end) is dropped here by the same rule.
    """
    argv = list(sys.argv[1:] if args is None else args)
    try:
        from rclpy.utilities import remove_ros_args
    except Exception:  # noqa: BLE001 - no (working) rclpy: strip by hand
        remove_ros_args = None
    if remove_ros_args is not None:
        # remove_ros_args keeps argv[0]; give it a placeholder and drop it again.
        return list(remove_ros_args(args=['_'] + argv))[1:]
    out, skipping = [], False
    for arg in argv:
        if arg == '--ros-args':
            skipping = True
        elif skipping and arg == '--':
            skipping = False
        elif not skipping:
            out.append(arg)
    return out
