# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Shared pytest fixtures for snet_ros.

Tests run both against an editable install (``scripts/test.sh``) and straight from a checkout
(``/work/venv/bin/python -m pytest`` in the repo root): the repo root is put on ``sys.path`` so
``import snet_ros`` finds this working tree either way.

Skips never pass silently. Every run ends with the list of skipped tests and their reasons; with
``CI=true`` a skip fails the run unless its test is on :data:`CI_ALLOWED_SKIPS`, because CI
has what today's skips wait for (chromium, colcon, ``../shared``).
"""

import fcntl
import fnmatch
import os
from pathlib import Path
import sys

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO_ROOT / '..' / 'shared' / 'data'

if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from snet_ros.tools._domain import lock_free_domain_id  # noqa: E402 - after the path fix-up

# Skips that are expected in CI too: node-id pattern (fnmatch) -> why the test cannot run there.
# Keep it short; a skip whose reason CI can remove (a missing tool or data set) belongs in
# scripts/setup.sh or the CI image, not here.
CI_ALLOWED_SKIPS: dict[str, str] = {}


def pytest_configure(config):
    # Also declared in pytest.ini; repeated here so a run with another ini still knows it.
    config.addinivalue_line('markers', 'slow: takes more than a few seconds')
    config.pluginmanager.register(SkipGuard(ci=_in_ci()), 'snet_skip_guard')


def _in_ci():
    return os.environ.get('CI', '').strip().lower() == 'true'


def _allowed_in_ci(nodeid):
    """Return why ``nodeid`` may skip in CI, or None when it may not."""
    for pattern, why in CI_ALLOWED_SKIPS.items():
        if fnmatch.fnmatchcase(nodeid, pattern):
            return why
    return None


class SkipGuard:
    """Collect every skip; list them at the end; in CI fail the run on unexplained ones."""

    def __init__(self, ci: bool):
        self.ci = ci
        self.skips: list[tuple[str, str]] = []

    def _record(self, report):
        if not report.skipped or hasattr(report, 'wasxfail'):
            return
        longrepr = report.longrepr
        if isinstance(longrepr, tuple) and len(longrepr) == 3:
            reason = str(longrepr[2]).removeprefix('Skipped: ')
        else:
            reason = str(longrepr)
        self.skips.append((report.nodeid, reason))

    def pytest_runtest_logreport(self, report):
        self._record(report)

    def pytest_collectreport(self, report):
        # A module-level pytest.skip or importorskip skips the whole file at collection.
        self._record(report)

    def unexplained(self):
        return [(nodeid, reason) for nodeid, reason in self.skips
                if _allowed_in_ci(nodeid) is None]

    def pytest_sessionfinish(self, session, exitstatus):
        if self.ci and exitstatus == pytest.ExitCode.OK and self.unexplained():
            session.exitstatus = pytest.ExitCode.TESTS_FAILED

    def pytest_terminal_summary(self, terminalreporter):
        if not self.skips:
            return
        terminalreporter.section(f'{len(self.skips)} skipped', sep='-', bold=True)
        for nodeid, reason in self.skips:
            why = _allowed_in_ci(nodeid)
            note = f'  [allowed in CI: {why}]' if why is not None else ''
            terminalreporter.line(f'SKIPPED {nodeid}: {reason}{note}')
        unexplained = self.unexplained()
        if self.ci and unexplained:
            terminalreporter.line(
                f'error: CI=true and {len(unexplained)} skip(s) are not on CI_ALLOWED_SKIPS in '
                'test/conftest.py. CI has chromium, colcon and ../shared: make the test run '
                'there, or list it with the reason it cannot.', red=True, bold=True)


@pytest.fixture(scope='session')
def shared_data():
    """Path to the read-only real data folder (``../shared/data``); skips when absent."""
    path = SHARED_DATA.resolve()
    if not path.is_dir():
        pytest.skip(f'shared data folder not found: {path}')
    return path


@pytest.fixture
def ros_domain_id(monkeypatch):
    """Give the test its own ROS_DOMAIN_ID, limited to this host; restored afterwards.

    The id is held with an advisory file lock in the temp folder, so concurrent test processes
    (xdist workers, other engineers' runs) never share one. Returns the id as an int.
    """
    domain_id, lock = lock_free_domain_id()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        yield domain_id
    finally:
        fcntl.flock(lock, fcntl.LOCK_UN)
        lock.close()
