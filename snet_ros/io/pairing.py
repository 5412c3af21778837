# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Subsample a frame stream to pairs of frames about ``dt`` apart, one frame at a time."""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
import logging
from typing import Any

import numpy as np

from .errors import TimeOrderError

__all__ = ['FramePairer', 'PairerStats']

_logger = logging.getLogger(__name__)


@dataclass
class PairerStats:
    """Counters of a :class:`FramePairer`.

    Attributes
    ----------
    n_frames : int
        Frames pushed.
    n_kept : int
        Frames kept (anchors of the subsampled 1/dt stream).
    n_pairs : int
        Pairs emitted.
    n_gaps : int
        Resets because the time since the last kept frame exceeded ``max_gap_factor * dt``.
    n_backwards : int
        Resets because a frame's time was before the previous frame's.
    n_repeats : int
        Resets because a frame's time equalled the previous frame's.
    """

    n_frames: int = 0
    n_kept: int = 0
    n_pairs: int = 0
    n_gaps: int = 0
    n_backwards: int = 0
    n_repeats: int = 0

    def as_dict(self) -> dict[str, int]:
        """Return the counters as a plain dict (for logging or a diagnostics message)."""
        return asdict(self)


class FramePairer:
    """Keep frames about ``dt_s`` apart and pair each kept frame with the next one.

    With ``t_k`` the time of the last kept frame and ``t`` the time of a new frame::

        t - t_k <  dt - tol              -> skipped
        dt - tol <= t - t_k <= g * dt    -> kept; emits the pair (t_k, t); t becomes t_k
        t - t_k >  g * dt                -> a gap: kept as a new start, no pair
        t <= time of the previous frame  -> time went backwards or repeated: reset, the
                                            frame is kept as a new start, no pair

    where ``tol = tolerance_s`` and ``g = max_gap_factor``. For a 30 fps stream and
    ``dt = 0.5`` every 15th frame is kept, giving one pair per 0.5 s (the paper's 2 Hz).
    The elapsed time is measured from the last *kept* frame, so the interval of a pair lies in
    ``[dt - tol, dt - tol + frame period)`` and errors do not accumulate along the stream.

    Parameters
    ----------
    dt_s : float, default=0.5
        The target time between the two frames of a pair, in seconds.
    tolerance_s : float or None, default=None
        Slack for stamp jitter; ``None`` means ``0.02 * dt_s`` (10 ms at 0.5 s). It must stay
        below one frame period, otherwise the frame before the ideal one gets kept.
    max_gap_factor : float, default=2.0
        Elapsed times beyond ``max_gap_factor * dt_s`` break the chain (no pair across a
        dropout).
    strict : bool, default=False
        Raise :class:`TimeOrderError` when time goes backwards or repeats (after resetting,
        so the pairer stays usable). Otherwise the event is only counted in :attr:`stats`
        and logged at debug level: a node must never crash on a bad stamp.
    overlap : bool or int, default=False
        True: pair *every* frame with the first frame at least ``dt - tol`` after it (dropped
        if that one is more than ``g * dt`` after it), instead of only the kept ones: a 10 fps
        stream at ``dt = 0.5`` gives 5x the pairs at the same ``dt``. An int ``k >= 1``: at
        most about ``k`` pairs start per ``dt`` (a frame starts a pair if it is at least
        ``dt / k - tol`` after the last frame that did, or is on the chain), so that a 30 fps
        stream gives 5x, not 15x, the pairs with ``k = 5``; frames that neither start nor end
        a pair are skipped (:meth:`keeps` is False for them). Pairs then overlap in
        time, and :meth:`push` returns 5-tuples whose last element says whether the pair is
        on the *chain*: the pairs the non-overlapping pairer would have emitted (from the
        first frame, each chain pair starts where the previous one ended; after a gap or a
        reset the chain restarts at the new frame), so a test set can keep exactly those.

    Attributes
    ----------
    stats : PairerStats
    """

    def __init__(self, dt_s: float = 0.5, tolerance_s: float | None = None,
                 max_gap_factor: float | None = 2.0, strict: bool = False,
                 overlap: bool | int = False) -> None:
        dt_s = float(dt_s)
        if not dt_s > 0.0:
            msg = f'FramePairer (dt_s): must be > 0, got {dt_s!r}'
            raise ValueError(msg)
        tol = 0.02 * dt_s if tolerance_s is None else float(tolerance_s)
        if not 0.0 <= tol < dt_s:
            msg = f'FramePairer (tolerance_s): must be in [0, dt_s={dt_s}), got {tol!r}'
            raise ValueError(msg)
        if not float(max_gap_factor) >= 1.0:
            msg = f'FramePairer (max_gap_factor): must be >= 1, got {max_gap_factor!r}'
            raise ValueError(msg)
        self.dt_s = dt_s
        self.tolerance_s = tol
        self.max_gap_factor = float(max_gap_factor)
        self.strict = strict
        if overlap is True or overlap is False or overlap is None:
            self.overlap, spacing = bool(overlap), 0
        elif isinstance(overlap, (int, np.integer)) and overlap >= 1:
            # the same slack as the pair interval's, so a stream at exactly k frames per dt
            # keeps every frame despite stamp jitter
            self.overlap = True
            spacing = max(0, int(round((dt_s / int(overlap) - tol) * 1e9)))
        else:
            msg = f'FramePairer (overlap): expected a bool or an int >= 1, got {overlap!r}'
            raise ValueError(msg)
        self._spacing_ns = spacing
        self._min_ns = int(round((dt_s - tol) * 1e9))
        self._max_ns = int(round(self.max_gap_factor * dt_s * 1e9))
        self.stats = PairerStats()
        self.reset()

    def reset(self) -> None:
        """Forget the kept frame and the last time (counters are kept)."""
        self._kept_t = None
        self._kept_frame = None
        self._last_t = None
        self._open = deque()    # overlap mode: frames waiting for their partner, in time order

    @property
    def last_kept_ns(self) -> int | None:
        """Time of the frame the next pair will start from, or None after a reset."""
        return self._kept_t

    @property
    def oldest_needed_ns(self) -> int | None:
        """Time of the oldest frame a future pair may start from (None after a reset)."""
        if self.overlap and self._open:
            return min(self._open[0][0], self._kept_t)
        return self._kept_t

    def keeps(self, t_ns: int) -> bool:
        """Whether :meth:`push` at ``t_ns`` would keep the frame (it has no side effects).

        Lets a caller do expensive work (e.g. resizing) only for frames that will be kept.
        """
        t = int(t_ns)
        if self._kept_t is None or self._last_t is None or t <= self._last_t:
            return True
        if self.overlap:
            return (not self._open or t - self._open[0][0] >= self._min_ns
                    or t - self._open[-1][0] >= self._spacing_ns)
        return t - self._kept_t >= self._min_ns

    def push(self, t_ns: int, frame: Any) -> list[tuple[int, Any, int, Any]]:
        """Offer one frame; return the pairs it completes (a list of 0 or 1 pairs).

        Parameters
        ----------
        t_ns : int
            The frame's time in nanoseconds.
        frame : object
            Anything (an image, a retina vector, a message); it is stored, not copied.

        Returns
        -------
        pairs : list of tuple ``(t0_ns, frame0, t1_ns, frame1)``
            With ``overlap``: any number of ``(t0_ns, frame0, t1_ns, frame1, on_chain)``.

        Raises
        ------
        TimeOrderError
            Only when ``strict`` and ``t_ns`` is not after the previous frame's time; the
            pairer has then already restarted from this frame.
        """
        t = int(t_ns)
        self.stats.n_frames += 1
        if self._last_t is not None and t <= self._last_t:
            repeat = t == self._last_t
            if repeat:
                self.stats.n_repeats += 1
            else:
                self.stats.n_backwards += 1
            last = self._last_t
            self._start(t, frame)
            word = 'repeats' if repeat else 'goes back from'
            msg = f'FramePairer.push: frame time {t} ns {word} the previous frame time {last} ns'
            if self.strict:
                raise TimeOrderError(msg)
            _logger.debug('%s; restarting the pairing', msg)
            return []
        self._last_t = t
        if self._kept_t is None:
            self._start(t, frame)
            return []
        if self.overlap:
            return self._push_overlap(t, frame)
        elapsed = t - self._kept_t
        if elapsed < self._min_ns:
            return []
        if elapsed > self._max_ns:
            self.stats.n_gaps += 1
            self._start(t, frame)
            return []
        pair = (self._kept_t, self._kept_frame, t, frame)
        self._kept_t, self._kept_frame = t, frame
        self.stats.n_kept += 1
        self.stats.n_pairs += 1
        return [pair]

    def _push_overlap(self, t, frame):
        """Pair the waiting frames that ``t`` completes; ``t`` then waits for its own partner.

        The chain frame (``_kept_t``) is among the waiting ones, so the chain pairs are found
        by the same rule as in the non-overlapping mode, at the same frames.
        """
        pairs = []
        while self._open and t - self._open[0][0] >= self._min_ns:
            t0, f0 = self._open.popleft()
            on_chain = t0 == self._kept_t
            if t - t0 > self._max_ns:
                if on_chain:      # the chain restarts at this frame, as after a gap
                    self.stats.n_gaps += 1
                    self._kept_t, self._kept_frame = t, frame
                    self.stats.n_kept += 1
                continue
            if on_chain:
                self._kept_t, self._kept_frame = t, frame
                self.stats.n_kept += 1
            self.stats.n_pairs += 1
            pairs.append((t0, f0, t, frame, on_chain))
        if (t == self._kept_t or not self._open
                or t - self._open[-1][0] >= self._spacing_ns):
            self._open.append((t, frame))
        return pairs

    def _start(self, t, frame):
        self._kept_t, self._kept_frame, self._last_t = t, frame, t
        self.stats.n_kept += 1
        self._open.clear()
        if self.overlap:
            self._open.append((t, frame))
