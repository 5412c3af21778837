# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Shared pytest fixtures for snet_ros.

Tests run both against an editable install (``scripts/test.sh``) and straight from a checkout
(``/work/venv/bin/python -m pytest`` in the repo root): the repo root is put on ``sys.path`` so
``import snet_ros`` finds this working tree either way.
"""

import errno
import fcntl
from pathlib import Path
import random
import sys
import tempfile

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO_ROOT / '..' / 'shared' / 'data'

# ROS_DOMAIN_ID 0 is everybody's default; 1..101 are valid on Linux with the default ports.
DOMAIN_IDS = range(1, 102)
_DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / 'snet_ros_domain_ids'

if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))


def pytest_configure(config):
    # Also declared in pytest.ini; repeated here so a run with another ini still knows it.
    config.addinivalue_line('markers', 'slow: takes more than a few seconds')


@pytest.fixture(scope='session')
def shared_data():
    """Path to the read-only real data folder (``../shared/data``); skips when absent."""
    path = SHARED_DATA.resolve()
    if not path.is_dir():
        pytest.skip(f'shared data folder not found: {path}')
    return path


def _acquire_domain_id():
    """Lock a free domain id across processes; return ``(domain_id, open lock file)``."""
    _DOMAIN_LOCK_DIR.mkdir(parents=True, exist_ok=True)
    ids = list(DOMAIN_IDS)
    random.SystemRandom().shuffle(ids)
    for domain_id in ids:
        lock = open(_DOMAIN_LOCK_DIR / f'{domain_id}.lock', 'a+')
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            lock.close()
            if err.errno in (errno.EAGAIN, errno.EACCES):
                continue
            raise
        return domain_id, lock
    msg = f'all ROS_DOMAIN_IDs {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1} are in use'
    raise RuntimeError(msg)


@pytest.fixture
def ros_domain_id(monkeypatch):
    """Give the test its own ROS_DOMAIN_ID, limited to this host; restored afterwards.

    The id is held with an advisory file lock in the temp folder, so concurrent test processes
    (xdist workers, other engineers' runs) never share one. Returns the id as an int.
    """
    domain_id, lock = _acquire_domain_id()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        yield domain_id
    finally:
        fcntl.flock(lock, fcntl.LOCK_UN)
        lock.close()
