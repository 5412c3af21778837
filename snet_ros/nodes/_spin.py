# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The Jazzy ``main()`` lifecycle shared by every node of the package."""

import sys

import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

__all__ = ['spin_node']


def spin_node(make_node, args=None, on_exit=None, name='node'):
    """``rclpy.init``, build the node, spin until Ctrl-C or shutdown, then clean up.

    A parameter refused at start-up (out of its range, or failing its check) ends the process
    with one line naming it and exit code 2, not a traceback.

    Parameters
    ----------
    make_node : callable
        Returns the node (called after ``rclpy.init``).
    args : list of str, optional
        Command-line arguments for ``rclpy.init``.
    on_exit : callable, optional
        Called with the node before it is destroyed (the learner saves its model there).
    name : str
        The node's name, for the error line.

    Returns
    -------
    int
        The exit code: 0, or 2 for a refused parameter.
    """
    # rclpy's own SIGINT handler shuts the context down before ``on_exit`` runs, so what the
    # learner logs on its way out could not reach rosout. Let Ctrl-C be Python's
    # KeyboardInterrupt instead; rclpy still handles SIGTERM (ros2 launch's second signal).
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.SIGTERM)
    node = None
    code = 0
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except InvalidParameterValueException as err:
        # rclpy's text: 'Invalid parameter value (V) for parameter. Reason: R: NAME'
        text, _, parameter = str(err).rpartition(': ')
        reason = text.split('Reason: ', 1)[-1].removeprefix(f'{parameter}: ')
        print(f'{name}: error: parameter {parameter} refused: {reason}', file=sys.stderr,
              flush=True)
        code = 2
    finally:
        if node is not None:
            if on_exit is not None:
                on_exit(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return code
