# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner's ``snet/mf_map`` layout: over the collector's motion axes when it can.

The learner sees action ids, not what they mean; the collector's
:class:`~snet_ros.io.quantiser.MotionQuantiser` (saved at its ``quantiser_path``) knows each
id's bin on every motion axis. When that file is readable and covers every action of the model,
the map is :func:`~snet_ros.viz.maps.mf_axes_map` (dx/dy grids, one panel per dz/dyaw bin);
otherwise it is :func:`~snet_ros.viz.maps.mf_map` in id order. The file is read again only when
it changed (modification time, inode or size: the collector's atomic rewrite, when it adds an
action id, makes a new inode).
"""

import logging
import os

from ..core.errors import ModelFileError
from ..io.quantiser import MotionQuantiser
from ..viz.maps import mf_map_of_moves

__all__ = ['QuantiserLayout']

_LOG = logging.getLogger(__name__)


class QuantiserLayout:
    """Draw movement-field maps with the bins of the quantiser at ``path`` ('' : id order)."""

    def __init__(self, path):
        self.path = path
        self._key = None
        self._bins = None   # (table, n_bins) of the last good read

    def bins(self):
        """``(table, n_bins)`` of the quantiser file, or None when there is none."""
        if not self.path:
            return None
        try:
            st = os.stat(self.path)
        except OSError:
            return self._bins
        key = (st.st_mtime_ns, st.st_ino, st.st_size)
        if key != self._key:
            self._key = key
            try:
                q = MotionQuantiser.load(self.path)
                self._bins = (q.coder_.table_, q.n_bins_)
            except (ModelFileError, OSError, ValueError, KeyError) as err:
                _LOG.warning('cannot read the quantiser %s for the MF layout: %s', self.path, err)
        return self._bins

    def mf_map(self, M):
        """Draw the MF map of ``M`` (n_actions, n_motors): motion axes when known, else ids."""
        return mf_map_of_moves(M, *(self.bins() or (None, None)))
