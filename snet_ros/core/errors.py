# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Errors and warnings raised by the SNet core."""

__all__ = ['ConvergenceWarning', 'ModelFileError', 'NotFittedError']


class NotFittedError(RuntimeError):
    """An estimator was used before ``fit`` was called."""


class ConvergenceWarning(UserWarning):
    """A solver stopped at ``max_iter`` before its stopping rule was met."""


class ModelFileError(ValueError):
    """A model file is missing, corrupt, of another format version, or of the wrong shape."""
