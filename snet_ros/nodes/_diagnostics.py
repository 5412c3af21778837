# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""``/diagnostics`` for the package's nodes: one ``DiagnosticStatus`` per node, once a second.

Each node gives :class:`DiagnosticsPublisher` two callables: ``counters()`` returns its counters
(a flat ``{name: int}``), and ``assess(counters, recent)`` returns ``(level, message, values)``,
where ``recent[name]`` is how much a counter grew over the last ``window_s`` seconds. A problem
is judged on ``recent``, not on the totals, so a node that dropped one frame an hour ago is OK
again, while the totals stay in ``values`` for the record. The level is one of :data:`OK`,
:data:`WARN`, :data:`ERROR`; :func:`worst` picks the most severe of several findings.

The message is a ``diagnostic_msgs/DiagnosticArray`` with one status named after the node
(``node.get_name()``), published on the absolute topic ``/diagnostics`` (not remapped by a
namespace, as rqt_robot_monitor, diagnostic_aggregator and Foxglove expect it) with the QoS of
``diagnostic_updater``: reliable, volatile, keep last.
"""

from collections import deque
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['OK', 'WARN', 'ERROR', 'QOS', 'TOPIC', 'worst', 'diagnostic_array',
           'DiagnosticsPublisher']

OK, WARN, ERROR = 0, 1, 2
TOPIC = '/diagnostics'
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.VOLATILE)
_LEVELS = {OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN, ERROR: DiagnosticStatus.ERROR}


def worst(findings, ok_message):
    """Most severe of ``findings`` (``[(level, text), ...]``) as ``(level, message)``.

    The message joins the texts of every finding at that level; with no finding above OK it is
    ``ok_message``.
    """
    level = max((lv for lv, _ in findings), default=OK)
    if level == OK:
        return OK, ok_message
    return level, '; '.join(text for lv, text in findings if lv == level)


def _text(value):
    if isinstance(value, float):
        return f'{value:.6g}'
    return '' if value is None else str(value)


def diagnostic_array(stamp, name, level, message, values, hardware_id=''):
    """Build a ``DiagnosticArray`` holding one status.

    Parameters
    ----------
    stamp : builtin_interfaces.msg.Time
    name : str
    level : int
        :data:`OK`, :data:`WARN` or :data:`ERROR`.
    message : str
    values : dict
        Key figures; each becomes a ``KeyValue`` (floats with 6 significant digits, None as '').
    hardware_id : str, default=''
    """
    status = DiagnosticStatus(level=_LEVELS[level], name=name, message=message,
                              hardware_id=hardware_id,
                              values=[KeyValue(key=str(k), value=_text(v))
                                      for k, v in values.items()])
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = stamp
    return msg


class DiagnosticsPublisher:
    """Publish one node's status on ``/diagnostics`` every ``period_s`` seconds.

    Parameters
    ----------
    node : rclpy.node.Node
    counters : callable
        ``() -> {name: int}``.
    assess : callable
        ``(counters, recent) -> (level, message, values)``.
    period_s : float, default=1.0
    window_s : float, default=10.0
        How far back ``recent`` looks: long enough for a person at rqt_robot_monitor to see a
        transient problem, short enough to show recovery.
    """

    def __init__(self, node, counters, assess, period_s=1.0, window_s=10.0):
        self.node = node
        self.counters = counters
        self.assess = assess
        self.window_s = float(window_s)
        self.history = deque([(time.monotonic(), {})])   # counters start at 0
        self.pub = node.create_publisher(DiagnosticArray, TOPIC, QOS)
        self.timer = node.create_timer(period_s, self.publish)

    def recent(self, now, current):
        """Growth of each counter since the oldest snapshot within ``window_s`` of ``now``."""
        self.history.append((now, dict(current)))
        while len(self.history) > 1 and now - self.history[1][0] >= self.window_s:
            self.history.popleft()
        base = self.history[0][1]
        return {k: v - base.get(k, 0) for k, v in current.items()
                if isinstance(v, (int, float)) and not isinstance(v, bool)}

    def publish(self):
        """Assess the node and publish (from its timer; never raises)."""
        try:
            current = self.counters()
            level, message, values = self.assess(current, self.recent(time.monotonic(),
                                                                        current))
            msg = diagnostic_array(self.node.get_clock().now().to_msg(), self.node.get_name(),
                                   level, message, values)
        except Exception as err:  # noqa: BLE001 -- diagnostics must not take the node down
            msg = diagnostic_array(self.node.get_clock().now().to_msg(), self.node.get_name(),
                                   ERROR, f'diagnostics failed: {err!r}', {})
        self.pub.publish(msg)
