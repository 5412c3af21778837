# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Errors raised while turning sensor streams into triplets.

All derive from :class:`StreamError`, itself a ``ValueError``, so a node can catch one class,
count the sample as dropped and keep running.
"""

__all__ = ['StreamError', 'ImageFormatError', 'MotionError', 'TimeOrderError',
           'UnknownActionError']


class StreamError(ValueError):
    """A sample of a sensor stream cannot be used."""


class ImageFormatError(StreamError):
    """An image message has an unsupported encoding, a wrong size, or does not decode."""


class MotionError(StreamError):
    """A pose is not finite (NaN or inf) or otherwise unusable (e.g. a zero quaternion)."""


class TimeOrderError(StreamError):
    """A stream's time went backwards or repeated a stamp."""


class UnknownActionError(StreamError):
    """A combination of motion bins was not seen when the action coder was fitted."""
