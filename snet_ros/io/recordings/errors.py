# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Errors raised by the recording readers."""

__all__ = ['RecordingError']


class RecordingError(Exception):
    """A recording is missing, unreadable, corrupt, or does not hold what was asked for.

    The message is one line naming the file and the problem; the lower error (rosbags, OpenCV,
    the OS) is chained as ``__cause__``.
    """
