# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Atomic, pickle-free ``.npz`` files that carry their kind, format version and config.

Every file the package writes for later loading (models, quantisers, triplet sets, checkpoints)
goes through here, so all of them share one lifecycle: write to a temporary file in the same
folder, fsync, then ``os.replace``. A reader never sees a half-written file, and a crash mid-write
leaves the previous file intact.
"""

from __future__ import annotations

from collections.abc import Mapping
import contextlib
import glob
import io
import json
import os
import re
import tempfile
import threading
import time
from typing import Any
import zipfile

import numpy as np

from .errors import ModelFileError

__all__ = ['save_npz_atomic', 'load_npz', 'read_kind', 'write_bytes_atomic',
           'remove_stale_temp_files', 'model_file_errors', 'WRITE_PAUSE_ENV']

_META_KEY = '__meta__'

#: Test-only hook: when this environment variable names a file that exists, every
#: :func:`write_bytes_atomic` sleeps for the seconds the file holds between writing the
#: temporary file and renaming it, so a test can kill the process in the middle of a write.
WRITE_PAUSE_ENV = 'SNET_ROS_TEST_WRITE_PAUSE_FILE'

_umask_lock = threading.Lock()


def _umask():
    """Return the process umask, read without changing it where Linux allows (/proc)."""
    try:
        with open('/proc/self/status', encoding='ascii') as fh:
            for line in fh:
                if line.startswith('Umask:'):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _umask_lock:  # os.umask can only be read by setting it
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _test_pause():
    flag = os.environ.get(WRITE_PAUSE_ENV)
    if flag and os.path.exists(flag):
        with open(flag, encoding='ascii') as fh:
            time.sleep(float(fh.read().strip() or 0))


def _temp_prefix(path):
    return '.' + os.path.basename(path) + '.'


# a temporary file is '.<name>.<pid>-<random>.tmp': the pid tells whether its writer lives
_TEMP_RE = re.compile(r'^(?P<pid>\d+)-[^.]+\.tmp$')


def _pid_alive(pid):
    """Tell whether process ``pid`` runs (a zombie, dead but not reaped, does not count)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii', errors='replace') as fh:
            return fh.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except (OSError, IndexError):
        return True


def remove_stale_temp_files(path):
    """Delete the temporary files a killed writer of ``path`` left beside it; return them.

    Only files named like :func:`write_bytes_atomic`'s temporaries *of this path* whose
    writing process no longer exists are removed, so a live writer is never disturbed. Called
    by every :func:`write_bytes_atomic` and :func:`load_npz`, so a node that was killed
    mid-write cleans up when it next loads or saves its file.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    prefix = _temp_prefix(path)
    removed = []
    for tmp in glob.glob(os.path.join(glob.escape(folder), glob.escape(prefix) + '*.tmp')):
        match = _TEMP_RE.match(os.path.basename(tmp)[len(prefix):])
        if match is None or _pid_alive(int(match['pid'])):
            continue
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
            removed.append(tmp)
    return removed


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` (bytes) to ``path`` atomically: temp file, fsync, rename.

    The file gets the mode ``0o666 & ~umask``, like any file the user creates. Temporary files
    that a killed writer of ``path`` left behind are removed first.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    remove_stale_temp_files(path)
    fd, tmp = tempfile.mkstemp(prefix=f'{_temp_prefix(path)}{os.getpid()}-', suffix='.tmp',
                               dir=folder)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600
        with os.fdopen(fd, 'wb') as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        _test_pause()
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    try:  # make the rename itself durable
        dir_fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dir_fd)
    except OSError:
        pass
    finally:
        os.close(dir_fd)


def save_npz_atomic(path: str | os.PathLike, arrays: Mapping[str, np.ndarray], *, kind: str,
                    version: int, config: dict[str, Any] | None = None,
                    extra: dict[str, Any] | None = None) -> None:
    """Save ``arrays`` to ``path`` as an uncompressed npz, atomically.

    Parameters
    ----------
    path : str or PathLike
    arrays : dict of str -> ndarray
        No object arrays: the file must load with ``allow_pickle=False``.
    kind : str
        What the file holds, e.g. ``'snet_ros.SNet'``; checked on load.
    version : int
        The format version of that kind; checked on load.
    config : dict, optional
        JSON-serialisable settings needed to rebuild the object.
    extra : dict, optional
        JSON-serialisable extra metadata (training history, quantiser edges, ...).
    """
    from snet_ros import __version__
    meta = {'kind': kind, 'format_version': int(version), 'config': config or {},
            'extra': extra or {}, 'snet_ros_version': __version__}
    payload = {}
    for key, value in arrays.items():
        arr = np.asarray(value)
        if arr.dtype == object:
            msg = f'save_npz_atomic ({key}): object arrays cannot be saved without pickle'
            raise ValueError(msg)
        payload[key] = arr
    payload[_META_KEY] = np.frombuffer(json.dumps(meta).encode('utf-8'), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **payload)
    write_bytes_atomic(path, buf.getvalue())


# Array kinds a package file may hold: bool, signed and unsigned integers, floats.
_ARRAY_KINDS = 'biuf'


def load_npz(path: str | os.PathLike, *, kind: str, version: int
             ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Load a file written by :func:`save_npz_atomic`; return ``(arrays, meta)``.

    ``meta`` is a dict whose ``config`` and ``extra`` are dicts; every array is a plain
    bool, integer or float array.

    Raises
    ------
    ModelFileError
        If the file is missing, truncated, not an npz, lacks metadata or has malformed
        metadata, holds a non-numeric array, is of another kind, or has a different format
        version. The message names the file.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        msg = f'{path}: no such file'
        raise ModelFileError(msg)
    remove_stale_temp_files(path)
    _check_zip_end(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as err:
        msg = f'{path}: not a readable npz file ({err})'
        raise ModelFileError(msg) from err
    raw = arrays.pop(_META_KEY, None)
    if raw is None:
        msg = f'{path}: has no snet_ros metadata; not a file this package wrote'
        raise ModelFileError(msg)
    try:
        meta = json.loads(raw.tobytes().decode('utf-8'))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        msg = f'{path}: its metadata is corrupt ({err})'
        raise ModelFileError(msg) from err
    if not isinstance(meta, dict):
        msg = f'{path}: its metadata is a JSON {type(meta).__name__}, not an object'
        raise ModelFileError(msg)
    if meta.get('kind') != kind:
        msg = f"{path}: holds a {meta.get('kind')!r}, expected a {kind!r}"
        raise ModelFileError(msg)
    if meta.get('format_version') != version:
        msg = (f"{path}: format version {meta.get('format_version')} is not supported "
               f'(this snet_ros reads version {version})')
        raise ModelFileError(msg)
    for key in ('config', 'extra'):
        if not isinstance(meta.get(key), dict):
            what = 'missing' if key not in meta else f'a {type(meta[key]).__name__}'
            msg = f'{path}: metadata {key!r} is {what}, expected an object'
            raise ModelFileError(msg)
    for key, arr in arrays.items():
        if arr.dtype.kind not in _ARRAY_KINDS or arr.dtype.fields is not None:
            msg = f'{path}: array {key} has dtype {arr.dtype}, expected numbers'
            raise ModelFileError(msg)
    return arrays, meta


def _check_zip_end(path):
    """Refuse a file whose zip end record is not at its very end (a truncated file).

    np.savez writes no zip comment, so the 22-byte end record closes the file. Without this
    check, a truncated model file whose embedded quantiser (a whole npz stored inside it)
    survived would be read as that quantiser.
    """
    try:
        with open(path, 'rb') as fh:
            fh.seek(0, os.SEEK_END)
            size = fh.tell()
            fh.seek(max(0, size - 22))
            tail = fh.read(22)
    except OSError as err:
        msg = f'{path}: cannot read ({err.strerror or err})'
        raise ModelFileError(msg) from err
    if size < 22 or tail[:4] != b'PK\x05\x06':
        msg = (f'{path}: not a readable npz file (truncated: no zip end record at its end '
               f'of {size} bytes)')
        raise ModelFileError(msg)


@contextlib.contextmanager
def model_file_errors(path, what):
    """Turn any error raised while rebuilding an object from a loaded file into ModelFileError.

    A file can be a valid npz with valid JSON and still hold nonsense (a config value of the
    wrong type, a history of numbers, a string where a count belongs); whatever the
    constructor or a conversion raises then becomes one ModelFileError naming the file.
    """
    try:
        yield
    except ModelFileError:
        raise
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, OverflowError,
            np.linalg.LinAlgError) as err:
        text = ' '.join(str(err).split())
        msg = f'{path}: invalid {what} file ({type(err).__name__}: {text})'
        raise ModelFileError(msg) from err


def check_history(path, history):
    """Return ``history`` as a list of dicts, or raise ModelFileError naming ``path``."""
    if not isinstance(history, list) or not all(isinstance(h, dict) for h in history):
        msg = f'{path}: metadata history must be a list of objects'
        raise ModelFileError(msg)
    return [dict(h) for h in history]


def read_kind(path: str | os.PathLike) -> str | None:
    """Return the ``kind`` a :func:`save_npz_atomic` file declares (None if it has none).

    Raises
    ------
    ModelFileError
        If the file is missing, truncated, not a readable npz, or its metadata is not an
        object.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        msg = f'{path}: no such file'
        raise ModelFileError(msg)
    _check_zip_end(path)        # a truncated file may still open as the npz it embeds
    try:
        with np.load(path, allow_pickle=False) as npz:
            if _META_KEY not in npz.files:
                return None
            raw = npz[_META_KEY]
        meta = json.loads(raw.tobytes().decode('utf-8'))
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, UnicodeDecodeError) as err:
        msg = f'{path}: not a readable npz file ({err})'
        raise ModelFileError(msg) from err
    if not isinstance(meta, dict):
        msg = f'{path}: metadata must be a JSON object, got {type(meta).__name__}'
        raise ModelFileError(msg)
    return meta.get('kind')
