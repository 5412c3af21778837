# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Atomic, pickle-free ``.npz`` files that carry their kind, format version and config.

Every file the package writes for later loading (models, quantisers, triplet sets, checkpoints)
goes through here, so all of them share one lifecycle: write to a temporary file in the same
folder, fsync, then ``os.replace``. A reader never sees a half-written file, and a crash mid-write
leaves the previous file intact.
"""

import io
import json
import os
import tempfile
import zipfile

import numpy as np

from .errors import ModelFileError

__all__ = ['save_npz_atomic', 'load_npz', 'read_kind', 'write_bytes_atomic']

_META_KEY = '__meta__'


def write_bytes_atomic(path, data):
    """Write ``data`` (bytes) to ``path`` atomically: temp file, fsync, rename."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix='.' + os.path.basename(path) + '.', suffix='.tmp',
                               dir=folder)
    try:
        with os.fdopen(fd, 'wb') as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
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


def save_npz_atomic(path, arrays, *, kind, version, config=None, extra=None):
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


def load_npz(path, *, kind, version):
    """Load a file written by :func:`save_npz_atomic`; return ``(arrays, meta)``.

    Raises
    ------
    ModelFileError
        If the file is missing, not an npz, lacks metadata, is of another kind, or has a
        different format version. The message names the file.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        msg = f'{path}: no such file'
        raise ModelFileError(msg)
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
    if meta.get('kind') != kind:
        msg = f"{path}: holds a {meta.get('kind')!r}, expected a {kind!r}"
        raise ModelFileError(msg)
    if meta.get('format_version') != version:
        msg = (f"{path}: format version {meta.get('format_version')} is not supported "
               f'(this snet_ros reads version {version})')
        raise ModelFileError(msg)
    return arrays, meta


def read_kind(path):
    """Return the ``kind`` a :func:`save_npz_atomic` file declares (None if it has none).

    Raises
    ------
    ModelFileError
        If the file is missing or not a readable npz.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        msg = f'{path}: no such file'
        raise ModelFileError(msg)
    try:
        with np.load(path, allow_pickle=False) as npz:
            if _META_KEY not in npz.files:
                return None
            raw = npz[_META_KEY]
        return json.loads(raw.tobytes().decode('utf-8')).get('kind')
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, UnicodeDecodeError) as err:
        msg = f'{path}: not a readable npz file ({err})'
        raise ModelFileError(msg) from err
