# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Atomic writes under faults: a killed writer's temp file is cleaned, a live one's is not."""

import os
import signal
import subprocess
import sys
import time

import numpy as np

from snet_ros.core.persistence import (
    WRITE_PAUSE_ENV,
    load_npz,
    remove_stale_temp_files,
    save_npz_atomic,
    write_bytes_atomic,
)

WRITER = """
import sys
from snet_ros.core.persistence import write_bytes_atomic
write_bytes_atomic(sys.argv[1], b'new' * 1000)
"""


def _temps(folder, name):
    return sorted(folder.glob(f'.{name}.*.tmp'))


def _start_paused_writer(path, pause):
    pause.write_text('60')
    env = {**os.environ, WRITE_PAUSE_ENV: str(pause),
           'PYTHONPATH': os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, '-c', WRITER, str(path)], env=env)
    deadline = time.monotonic() + 30
    while not _temps(path.parent, path.name) and time.monotonic() < deadline:
        time.sleep(0.02)
    return proc


def test_kill_9_between_temp_file_and_rename_keeps_the_old_file(tmp_path):
    path = tmp_path / 'f.npz'
    save_npz_atomic(path, {'a': np.arange(3)}, kind='k', version=1)
    before = path.read_bytes()
    proc = _start_paused_writer(path, tmp_path / 'pause')
    assert _temps(tmp_path, 'f.npz'), 'the writer never reached its pause'
    # a live writer's temporary file is left alone by a reader
    arrays, _ = load_npz(path, kind='k', version=1)
    assert _temps(tmp_path, 'f.npz')
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert path.read_bytes() == before and _temps(tmp_path, 'f.npz')
    # the next load (or save) of the file removes what the killed writer left
    arrays, _ = load_npz(path, kind='k', version=1)
    np.testing.assert_array_equal(arrays['a'], np.arange(3))
    assert not _temps(tmp_path, 'f.npz')


def test_stale_temp_cleaning_touches_only_this_files_dead_writers(tmp_path):
    dead = subprocess.Popen([sys.executable, '-c', 'pass'])
    dead.wait()
    names = [f'.f.npz.{dead.pid}-abc.tmp', f'.f.npz.{os.getpid()}-def.tmp',
             f'.g.npz.{dead.pid}-abc.tmp', '.f.npz.notapid.tmp', 'f.npz.mine']
    for name in names:
        (tmp_path / name).write_bytes(b'x')
    removed = remove_stale_temp_files(tmp_path / 'f.npz')
    assert [os.path.basename(p) for p in removed] == [names[0]]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names[1:])
    write_bytes_atomic(tmp_path / 'g.npz', b'data')
    assert not (tmp_path / names[2]).exists() and (tmp_path / 'g.npz').read_bytes() == b'data'
