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

__all__ = ['Param', 'declare', 'one_of', 'in_range', 'count', 'seconds', 'SEED_MAX', 'describe']


class Param(NamedTuple):
    """One node parameter: its default fixes its type."""

    name: str
    default: object
    description: str
    check: Optional[Callable] = None  # value -> error string or None
    static: bool = True


def one_of(*choices):
    """Return a check that the value is one of ``choices``."""
    def check(value):
        return None if value in choices else f'must be one of {choices}, got {value!r}'
    return check


def in_range(lo, hi, *, above=False):
    """Return a check that ``lo <= value <= hi`` (``lo < value`` with ``above``).

    The bounds also go into the parameter's descriptor (``integer_range`` or
    ``floating_point_range``, by the default's type), so ``ros2 param describe`` shows them.
    Every numeric parameter has an upper bound: a typo such as ``buffer_size:=50000000`` is
    refused at start-up rather than found when the memory runs out.
    """
    def check(value):
        ok = math.isfinite(value) and (lo < value if above else lo <= value) and value <= hi
        return None if ok else f"must be in {'(' if above else '['}{lo}, {hi}], got {value!r}"
    check.bounds = (lo, hi)
    return check


def count(hi, lo=1):
    """Return the check of an integer count in ``[lo, hi]``."""
    return in_range(lo, hi)


def seconds(hi=3600.0):
    """Return the check of a duration or period in ``(0, hi]`` seconds."""
    return in_range(0.0, hi, above=True)


#: Upper bound of a seed, as the CLI tools have it (numpy takes any, ROS an int64).
SEED_MAX = 2**32 - 1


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
        descriptor = ParameterDescriptor(description=spec.description,
                                         **_range_fields(spec))
        values[spec.name] = node.declare_parameter(spec.name, spec.default, descriptor).value
    state['started'] = True
    return values


def _range_fields(spec):
    """Descriptor fields of ``spec``'s bounds, for ``ros2 param describe`` (none if unbounded)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange

    bounds = getattr(spec.check, 'bounds', None)
    if bounds is None or isinstance(spec.default, bool):
        return {}
    lo, hi = bounds
    if isinstance(spec.default, int):
        return {'integer_range': [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]}
    if isinstance(spec.default, float):
        return {'floating_point_range': [FloatingPointRange(from_value=float(lo),
                                                            to_value=float(hi), step=0.0)]}
    return {}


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
