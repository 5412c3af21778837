# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The Jazzy ``main()`` lifecycle shared by every node of the package."""

import rclpy
from rclpy.executors import ExternalShutdownException

__all__ = ['spin_node']


def spin_node(make_node, args=None, on_exit=None):
    """``rclpy.init``, build the node, spin until Ctrl-C or shutdown, then clean up.

    Parameters
    ----------
    make_node : callable
        Returns the node (called after ``rclpy.init``).
    args : list of str, optional
        Command-line arguments for ``rclpy.init``.
    on_exit : callable, optional
        Called with the node before it is destroyed (the learner saves its model there).
    """
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if on_exit is not None:
                on_exit(node)
            node.destroy_node()
        rclpy.try_shutdown()
