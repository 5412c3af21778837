# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The Jazzy ``main()`` lifecycle shared by every node of the package."""

import sys

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException

__all__ = ['spin_node']


def spin_node(make_node, args=None, on_exit=None, name='node'):
    """``rclpy.init``, build the node, spin until Ctrl-C or shutdown, then clean up.

    A parameter refused at start-up (out of its range, failing its check, or of the wrong
    type) ends the process with one line naming it and exit code 2, not a traceback.

    Parameters
    ----------
    make_node : callable
        Returns the node (called after ``rclpy.init``).
    args : list of str, optional
        Command-line arguments for ``rclpy.init``.
    on_exit : callable, optional
        Called with the node before it is destroyed (the learner saves its model there); may
        return a line to log once the node is gone.
    name : str
        The node's name, for the error line and the exit line.

    Returns
    -------
    int
        The exit code: 0, or 2 for a refused parameter.
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (InvalidParameterValueException, InvalidParameterTypeException) as err:
        print(f'{name}: error: {_parameter_error(err)}', file=sys.stderr, flush=True)
        code = 2
    finally:
        said = None
        if node is not None:
            if on_exit is not None:
                said = on_exit(node)
            node.destroy_node()
        rclpy.try_shutdown()
        if said:
            # Logged after destroy_node: rclpy's Ctrl-C handler has already shut the context
            # down, and a node logger would try (and fail, noisily) to publish it to rosout.
            rclpy.logging.get_logger(name).info(said)
    return code


def _parameter_error(err):
    """One line for a refused parameter, from rclpy's exception text."""
    text, _, parameter = str(err).rpartition(': ')
    if isinstance(err, InvalidParameterTypeException):
        # 'Trying to set parameter 'N' to 'V' of type 'T', expecting type 'U': N'
        return f'parameter {parameter} refused: {text}'
    # 'Invalid parameter value (V) for parameter. Reason: R: N'
    reason = text.split('Reason: ', 1)[-1].removeprefix(f'{parameter}: ')
    return f'parameter {parameter} refused: {reason}'
