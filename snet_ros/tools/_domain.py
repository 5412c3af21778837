# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""A ROS_DOMAIN_ID no other snet_ros process on this machine is using (demo, tests, soak)."""

import errno
import fcntl
from pathlib import Path
import random
import tempfile

#: 0 is everybody's default; 1..101 are valid on Linux with the default ports.
DOMAIN_IDS = range(1, 102)
LOCK_DIR = Path(tempfile.gettempdir()) / 'snet_ros_domain_ids'


def lock_free_domain_id():
    """Lock a free domain id across processes; return ``(domain_id, open lock file)``.

    The id is held by an advisory lock on a file in :data:`LOCK_DIR` for as long as the lock
    file stays open, so concurrent demos, test workers and soaks never share one.

    Raises
    ------
    RuntimeError
        If every id of :data:`DOMAIN_IDS` is in use.
    """
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    ids = list(DOMAIN_IDS)
    random.SystemRandom().shuffle(ids)
    for domain_id in ids:
        lock = open(LOCK_DIR / f'{domain_id}.lock', 'a+')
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
