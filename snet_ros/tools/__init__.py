# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Command-line tools at the edge of the package.

``replay`` (recording -> model and report) and ``make_sample_bags`` (the sample recordings shipped
in ``bags/``).
"""
