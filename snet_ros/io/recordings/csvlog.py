# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Stream a recording kept as a CSV of poses with one image file per row.

Format
------
A header line naming the columns ``t,image,x,y,z,yaw`` (any order; extra columns are ignored),
then one row per frame::

    t,image,x,y,z,yaw
    0.000,frames/000000.png,0.0,0.0,1.2,0.0
    0.033,frames/000001.png,0.01,0.0,1.2,0.001

- ``t``: seconds (float) from any origin, strictly increasing; turned into integer ns with
  ``round(t * 1e9)``.
- ``image``: path of the frame relative to the CSV file's folder; read with OpenCV as grayscale
  (8-bit / 255, 16-bit / 65535).
- ``x, y, z``: metres and ``yaw``: radians, REP 103 ENU (x east, y north, z up; yaw
  counter-clockwise from x).

Blank lines are skipped. Row numbers in errors are line numbers of the file (header = 1). The
rows (text only) are read and checked at ``open``, including that every image file exists; the
images themselves are read one at a time by ``images()``.
"""

from __future__ import annotations

from collections.abc import Iterator
import csv
import math
import os

import numpy as np

from ..motion import Pose
from ._base import MAX_POSE_COORDINATE_M, Recording, read_gray_file
from .errors import RecordingError

__all__ = ['COLUMNS', 'CsvRecording']

COLUMNS = ('t', 'image', 'x', 'y', 'z', 'yaw')
_NUMERIC = ('t', 'x', 'y', 'z', 'yaw')
#: The largest ``|t|`` in seconds: times are int64 nanoseconds, which end near 9.2e9 s.
MAX_TIME_S = 9.2e9


class CsvRecording(Recording):
    """A CSV pose log with image files (format in the module doc).

    Parameters
    ----------
    path : str or Path
        The ``.csv`` file.

    Attributes (after ``open``)
    ---------------------------
    image_topic : str
        ``'image'`` (the column); ``motion_topic`` is ``'pose'``.
    topics : dict of str to str
        ``{'image': 'csv/image_file', 'pose': 'csv/enu_pose'}``.
    n_images : int
        Number of rows.
    duration_s : float
        Last ``t`` minus first ``t``.
    """

    kind = 'csv'

    def __init__(self, path: str | os.PathLike) -> None:
        super().__init__(path)
        self._rows = []

    def open(self) -> None:
        """Read and check every row (not the images) of the CSV."""
        if self._is_open:
            return
        try:
            with open(self.path, newline='', encoding='utf-8-sig') as fh:  # a BOM is dropped
                rows = self._parse(fh)
        except (OSError, UnicodeDecodeError, csv.Error) as err:
            msg = f'{self.path}: cannot read CSV: {err}'
            raise RecordingError(msg) from err
        self._rows = rows
        self.image_topic = 'image'
        self.motion_topic = 'pose'
        self.topics = {'image': 'csv/image_file', 'pose': 'csv/enu_pose'}
        self.n_images = len(rows)
        self.duration_s = (rows[-1][0] - rows[0][0]) / 1e9
        self.picked = {'image': 'image (CSV column)', 'motion': 'pose (CSV columns x,y,z,yaw)'}
        self._is_open = True

    def _parse(self, fh):
        reader = csv.reader(fh)
        header = None
        for header in reader:
            if any(cell.strip() for cell in header):
                break
        else:
            header = None
        if header is None:
            msg = f'{self.path}: empty CSV (expected a header {",".join(COLUMNS)})'
            raise RecordingError(msg)
        names = [cell.strip() for cell in header]
        missing = [c for c in COLUMNS if c not in names]
        if missing:
            msg = (f'{self.path}: CSV header lacks column(s) {", ".join(missing)} '
                   f'(header: {",".join(names)}; expected {",".join(COLUMNS)})')
            raise RecordingError(msg)
        col = {name: names.index(name) for name in COLUMNS}
        base = self.path.parent
        rows = []
        last_t = None
        for cells in reader:
            line = reader.line_num
            if not any(cell.strip() for cell in cells):
                continue
            if len(cells) < len(names):
                msg = (f'{self.path}: row {line} has {len(cells)} fields, header has '
                       f'{len(names)}')
                raise RecordingError(msg)
            values = {}
            for name in _NUMERIC:
                text = cells[col[name]].strip()
                try:
                    values[name] = float(text)
                except ValueError as err:
                    msg = f'{self.path}: row {line} column {name}: not a number: {text!r}'
                    raise RecordingError(msg) from err
                if not math.isfinite(values[name]):
                    msg = f'{self.path}: row {line} column {name}: not finite: {text!r}'
                    raise RecordingError(msg)
            for name, limit in (('t', MAX_TIME_S), ('x', MAX_POSE_COORDINATE_M),
                                ('y', MAX_POSE_COORDINATE_M), ('z', MAX_POSE_COORDINATE_M)):
                if abs(values[name]) > limit:
                    msg = (f'{self.path}: row {line} column {name}: {values[name]!r} is beyond '
                           f'+-{limit:g} ({"seconds" if name == "t" else "metres"})')
                    raise RecordingError(msg)
            t_ns = round(values['t'] * 1e9)
            if last_t is not None and t_ns <= last_t:
                what = 'repeats' if t_ns == last_t else 'goes backwards'
                msg = (f'{self.path}: row {line}: time {what} ({values["t"]!r} s after '
                       f'{last_t / 1e9!r} s)')
                raise RecordingError(msg)
            last_t = t_ns
            image = cells[col['image']].strip()
            if not image:
                msg = f'{self.path}: row {line} column image is empty'
                raise RecordingError(msg)
            image_path = base / image
            if not image_path.is_file():
                msg = f'{self.path}: row {line}: image file {image!r} not found ({image_path})'
                raise RecordingError(msg)
            rows.append((t_ns, image_path, values['x'], values['y'], values['z'],
                         values['yaw'], line))
        if not rows:
            msg = f'{self.path}: CSV has a header but no rows'
            raise RecordingError(msg)
        return rows

    def close(self) -> None:
        """Forget the rows."""
        self._rows = []
        super().close()

    def images(self) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(t_ns, gray)`` per row; gray float32 (H, W) in [0, 1], read when reached."""
        self._check_open()
        for t_ns, image_path, *_, line in self._rows:
            yield t_ns, read_gray_file(image_path, f' (row {line} of {self.path})')

    def poses(self) -> Iterator[Pose]:
        """Yield one :class:`~snet_ros.io.motion.Pose` per row (ENU, metres, radians)."""
        self._check_open()
        for t_ns, _, x, y, z, yaw, _ in self._rows:
            yield Pose(t_ns, x, y, z, yaw)
