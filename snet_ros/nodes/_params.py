# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Declaring and validating node parameters from one table per node.

Each node lists its parameters as :class:`Param` entries (name, default, description, check).
:func:`declare` registers the validating ``add_on_set_parameters_callback`` first and then
declares every parameter with its default and description, so an invalid value given on the
command line or in a YAML file is refused at start-up, and an invalid ``ros2 param set`` later
gets ``SetParametersResult(successful=False, reason=...)``. Parameters marked ``static`` are read
once; changing them at run time is refused with a reason saying so.
"""

import math
from typing import Callable, NamedTuple, Optional

__all__ = ['Param', 'declare', 'positive', 'non_negative', 'one_of', 'in_range', 'describe']


class Param(NamedTuple):
    """One node parameter: its default fixes its type."""

    name: str
    default: object
    description: str
    check: Optional[Callable] = None  # value -> error string or None
    static: bool = True


def positive(value):
    """Check ``value > 0`` (and finite)."""
    return None if math.isfinite(value) and value > 0 else f'must be > 0, got {value!r}'


def non_negative(value):
    """Check ``value >= 0`` (and finite)."""
    return None if math.isfinite(value) and value >= 0 else f'must be >= 0, got {value!r}'


def one_of(*choices):
    """Return a check that the value is one of ``choices``."""
    def check(value):
        return None if value in choices else f'must be one of {choices}, got {value!r}'
    return check


def in_range(lo, hi):
    """Return a check that ``lo <= value <= hi``."""
    def check(value):
        ok = math.isfinite(value) and lo <= value <= hi
        return None if ok else f'must be in [{lo}, {hi}], got {value!r}'
    return check


def declare(node, table):
    """Declare the parameters of ``table`` on ``node``; return ``{name: value}``.

    Raises ``rclpy.exceptions.InvalidParameterValueException`` (from ``declare_parameter``)
    when an override fails its check.
    """
    from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult

    by_name = {p.name: p for p in table}
    state = {'started': False}

    def on_set(params):
        for param in params:
            spec = by_name.get(param.name)
            if spec is None:
                continue
            if state['started'] and spec.static:
                reason = f'{param.name} is read at start-up only; restart the node to change it'
                return SetParametersResult(successful=False, reason=reason)
            value = param.value
            if spec.check is not None and value is not None:
                error = spec.check(value)
                if error:
                    return SetParametersResult(successful=False,
                                               reason=f'{param.name}: {error}')
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    values = {}
    for spec in table:
        descriptor = ParameterDescriptor(description=spec.description)
        values[spec.name] = node.declare_parameter(spec.name, spec.default, descriptor).value
    state['started'] = True
    return values




def describe(table):
    """Return the rows of a Markdown table of ``table``: name, default (typed), meaning.

    ``scripts/gen_params_doc.py`` puts them into the README, so the documented parameters are
    the declared ones. The default's spelling gives its ROS type (``'text'`` string, ``1``
    integer, ``1.0`` double, ``true`` bool); "(run time)" marks the parameters ``ros2 param
    set`` may change while the node runs.
    """
    lines = ['| parameter | default | description |', '|---|---|---|']
    for p in table:
        # YAML spelling for booleans, as in config/*.yaml
        shown = str(p.default).lower() if isinstance(p.default, bool) else repr(p.default)
        default = shown.replace('|', '\\|')
        text = p.description.replace('|', '\\|') + ('' if p.static else ' (run time)')
        lines.append(f'| `{p.name}` | `{default}` | {text} |')
    return lines
