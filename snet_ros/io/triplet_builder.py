# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Camera and pose streams to sensorimotor triplets ``(i0, i1, q)``, one sample at a time.

Pipeline per kept frame (see :class:`~snet_ros.io.pairing.FramePairer` for which frames are
kept): message -> gray (:func:`~snet_ros.io.images.to_gray`) -> retina
(:func:`~snet_ros.io.images.to_retina`, once per kept frame) -> pair with the previous kept
frame -> poses interpolated at both frame times (:class:`~snet_ros.io.motion.PoseTrack`) ->
``motion_delta`` -> action id (:class:`~snet_ros.io.quantiser.MotionQuantiser`).
Frames that will not be kept are neither decoded nor resized.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
import logging
from typing import Any, NamedTuple

import numpy as np

from snet_ros.core.triplets import Triplets

from .errors import ImageFormatError, MotionError, StreamError
from .images import to_gray, to_retina
from .motion import Pose, PoseTrack, motion_delta, pose_from_odometry
from .pairing import FramePairer
from .quantiser import MotionQuantiser

__all__ = ['TripletRecord', 'BuilderStats', 'TripletBuilder', 'build_triplets']

_logger = logging.getLogger(__name__)


class TripletRecord(NamedTuple):
    """One triplet as it leaves a :class:`TripletBuilder`.

    Attributes
    ----------
    i0, i1 : ndarray of float64 of shape (Ns,)
        Retina images before and after the move (row-major, in [0, 1]). Read-only: the
        ``i1`` of one record is the ``i0`` of the next.
    action : int
        The action id ``q``.
    motion : ndarray of float64 of shape (4,)
        The continuous move ``(dx, dy, dz, dyaw)`` behind ``q``.
    t1_ns : int
        Time of ``i1``.
    t0_ns : int or None
        Time of ``i0``.
    on_chain : bool
        False for the extra pairs of ``overlap=True`` (see
        :class:`~snet_ros.io.pairing.FramePairer`); True otherwise.
    """

    i0: np.ndarray
    i1: np.ndarray
    action: int
    motion: np.ndarray
    t1_ns: int
    t0_ns: int = None
    on_chain: bool = True


@dataclass
class BuilderStats:
    """Counters of a :class:`TripletBuilder`.

    Attributes
    ----------
    n_images, n_poses : int
        Samples offered to ``add_image`` / ``add_pose``.
    n_bad_images : int
        Kept frames dropped because they did not convert (:class:`ImageFormatError`, bad
        array).
    n_bad_poses : int
        Poses dropped as NaN/inf (:class:`MotionError`).
    n_poses_out_of_order : int
        Poses dropped because their time was not after the previous pose's.
    n_gaps, n_backwards, n_repeats : int
        Pairing resets (see :class:`~snet_ros.io.pairing.PairerStats`).
    n_pairs : int
        Frame pairs formed.
    n_no_pose : int
        Pairs dropped because no pose could be interpolated at a frame time (outside the
        pose range, across a pose gap, or waited for longer than ``max_pending`` pairs).
    n_unknown_actions : int
        Pairs dropped because their bin combination was unseen and ``unknown='ignore'``.
    n_new_actions : int
        Actions added after warm-up (``unknown='new'``).
    n_triplets : int
        Triplets emitted.
    """

    n_images: int = 0
    n_poses: int = 0
    n_bad_images: int = 0
    n_bad_poses: int = 0
    n_poses_out_of_order: int = 0
    n_gaps: int = 0
    n_backwards: int = 0
    n_repeats: int = 0
    n_pairs: int = 0
    n_no_pose: int = 0
    n_unknown_actions: int = 0
    n_new_actions: int = 0
    n_triplets: int = 0

    def as_dict(self) -> dict[str, int]:
        """Return the counters as a plain dict."""
        return asdict(self)


class TripletBuilder:
    """Turn interleaved image and pose streams into triplets, with a quantiser warm-up.

    The first ``warmup`` pairs are buffered; when the last of them has its motion, the
    :class:`MotionQuantiser` is fitted on their motions and all of them are emitted at once.
    From then on the quantiser's bins are fixed and each new pair is emitted as soon as the
    poses around both of its frame times have arrived; a bin combination not seen during
    warm-up is handled by ``unknown``.

    Parameters
    ----------
    retina_shape : tuple of int, default=(15, 15)
    dt_s : float, default=0.5
        Time between the frames of a pair (the paper: 0.5 s, i.e. 2 Hz from 30 fps).
    n_bins : int or sequence of int, default=4
        Bins per motion axis.
    warmup : int or None, default=100
        Pairs buffered before the quantiser is fitted. ``None``: never fit automatically,
        only in :meth:`flush` (what :func:`build_triplets` does to fit on all pairs).
    frame : {'body', 'world'}, default='body'
        Frame of ``(dx, dy)``; see :func:`~snet_ros.io.motion.motion_delta`. The body
        (heading) frame is the default because a camera fixed to the body sees a move in that
        frame: a world-frame move does not say which way the camera faced
        (docs/FORWARD_MODEL.md measures both).
    tolerance_s : float or None, default=None
    max_gap_factor : float, default=2.0
        Passed to :class:`~snet_ros.io.pairing.FramePairer`.
    interpolation : {'area', 'bilinear'}, default='area'
        Passed to :func:`~snet_ros.io.images.to_retina`.
    max_pose_gap_s : float or None, default=0.5
        Poses further apart than this are not interpolated between.
    pose_buffer : int or None, default=2000
        Poses kept (``None``: unbounded).
    max_pending : int, default=64
        Pairs that may wait for their poses; beyond that the oldest is dropped.
    unknown : {'error', 'new', 'ignore'}, default='new'
        For unseen bin combinations after warm-up; see
        :class:`~snet_ros.io.quantiser.ActionCoder`. With ``'error'`` the
        :class:`UnknownActionError` propagates.
    quantiser : MotionQuantiser or None, default=None
        An already fitted quantiser (e.g. loaded from a file): no warm-up, its own
        ``unknown`` setting applies.
    random_state : None, int or numpy.random.Generator, default=0
        Seeds the quantiser's k-means.
    strict : bool, default=False
        Raise :class:`StreamError` subclasses (bad image, bad pose, time order) instead of
        counting and dropping the sample. A node should keep the default.
    overlap : bool, default=False
        Pair every frame with the frame ``dt`` later (overlapping pairs, about
        ``dt x frame rate`` times as many), see :class:`~snet_ros.io.pairing.FramePairer`;
        each record says whether it is on the non-overlapping chain.

    Attributes
    ----------
    quantiser_ : MotionQuantiser or None
        Fitted once warm-up is over.
    """

    def __init__(self, retina_shape: tuple[int, int] = (15, 15), dt_s: float = 0.5,
                 n_bins: int | Sequence[int] = 4, warmup: int = 100, frame: str = 'body',
                 tolerance_s: float | None = None, max_gap_factor: float | None = 2.0,
                 interpolation: str = 'area', max_pose_gap_s: float = 0.5,
                 pose_buffer: int = 2000, max_pending: int = 64, unknown: str = 'new',
                 quantiser: MotionQuantiser | None = None,
                 random_state: int | np.random.Generator | None = 0,
                 strict: bool = False, overlap: bool | int = False) -> None:
        if frame not in ('world', 'body'):
            msg = f"TripletBuilder (frame): expected 'world' or 'body', got {frame!r}"
            raise ValueError(msg)
        if interpolation not in ('area', 'bilinear'):
            msg = (f"TripletBuilder (interpolation): expected 'area' or 'bilinear', "
                   f'got {interpolation!r}')
            raise ValueError(msg)
        if quantiser is None and warmup is not None and int(warmup) < 1:
            msg = f'TripletBuilder (warmup): must be >= 1 or None, got {warmup!r}'
            raise ValueError(msg)
        if quantiser is not None and getattr(quantiser, 'centres_', None) is None:
            msg = 'TripletBuilder (quantiser): expected a fitted MotionQuantiser'
            raise ValueError(msg)
        self.retina_shape = tuple(int(v) for v in retina_shape)
        self.frame = frame
        self.interpolation = interpolation
        self.warmup = None if warmup is None else int(warmup)
        self.max_pending = int(max_pending)
        self.unknown = unknown
        self.n_bins = n_bins
        self.random_state = random_state
        self.strict = strict
        self.quantiser_ = quantiser
        self.pairer = FramePairer(dt_s, tolerance_s, max_gap_factor, strict=strict,
                                  overlap=overlap)
        gap = None if max_pose_gap_s is None else int(round(float(max_pose_gap_s) * 1e9))
        self.poses = PoseTrack(pose_buffer, gap, strict=strict)
        self._trim_poses = pose_buffer is not None
        self._stats = BuilderStats()
        self._pending = deque()  # pairs waiting for poses: (t0, r0, t1, r1[, on_chain])
        self._warm = []  # warm-up records without action ids: (r0, r1, motion, t1)

    @property
    def stats(self) -> BuilderStats:
        """A :class:`BuilderStats` snapshot."""
        p = self.pairer.stats
        s = self._stats
        s.n_gaps, s.n_backwards, s.n_repeats, s.n_pairs = (p.n_gaps, p.n_backwards,
                                                            p.n_repeats, p.n_pairs)
        s.n_poses_out_of_order = self.poses.n_dropped
        return BuilderStats(**asdict(s))

    @property
    def n_actions(self) -> int:
        """Current number of action ids (0 during warm-up)."""
        return 0 if self.quantiser_ is None else self.quantiser_.n_actions_

    @property
    def n_warmup_buffered(self) -> int:
        """Pairs buffered for the warm-up fit."""
        return len(self._warm)

    def add_image(self, t_ns: int, image: Any) -> list[TripletRecord]:
        """Offer one camera frame; return the :class:`TripletRecord` s it completes.

        Parameters
        ----------
        t_ns : int
            The frame's stamp in nanoseconds.
        image : ndarray of shape (H, W) or an Image / CompressedImage-like message
            A gray image (float in [0, 1], or uint8 / uint16 scaled by 1/255 / 1/65535), or a
        message converted with
            :func:`~snet_ros.io.images.to_gray` (only if the frame is kept).

        Returns
        -------
        records : list of TripletRecord
        """
        self._stats.n_images += 1
        t = int(t_ns)
        if not self.pairer.keeps(t):
            self.pairer.push(t, None)  # counted and skipped: never decoded or resized
            return []
        try:
            gray = image if isinstance(image, np.ndarray) else to_gray(image)
            retina = to_retina(gray, self.retina_shape, self.interpolation)
        except (ImageFormatError, ValueError) as err:
            self._stats.n_bad_images += 1
            if self.strict:
                msg = f'TripletBuilder.add_image: frame at {t} ns is unusable: {err}'
                raise ImageFormatError(msg) from err
            _logger.debug('dropping frame at %d ns: %s', t, err)
            return []
        retina.flags.writeable = False  # shared by two consecutive records
        self._pending.extend(self.pairer.push(t, retina))
        return self._drain()

    def add_pose(self, pose: Any) -> list[TripletRecord]:
        """Offer one pose (a :class:`Pose` or an Odometry-like message); return new records."""
        self._stats.n_poses += 1
        if not isinstance(pose, Pose):
            try:
                pose = pose_from_odometry(pose)
            except MotionError as err:
                self._stats.n_bad_poses += 1
                if self.strict:
                    raise
                _logger.debug('dropping pose: %s', err)
                return []
        self.poses.add(pose)
        return self._drain()

    def flush(self) -> list[TripletRecord]:
        """End the warm-up now (fit on the buffered pairs) and return their records.

        Pairs still waiting for poses are left waiting. Returns ``[]`` if nothing is buffered
        or the quantiser is already fitted.
        """
        if self.quantiser_ is not None or not self._warm:
            return []
        return self._fit_warmup()

    def _drain(self):
        records = []
        span = self.poses.span_ns
        while self._pending:
            t0, r0, t1, r1 = self._pending[0][:4]
            chain = self._pending[0][4] if len(self._pending[0]) > 4 else True
            if span is None or t1 > span[1]:
                if len(self._pending) <= self.max_pending:
                    break  # the poses after t1 have not arrived yet
                self._pending.popleft()
                self._stats.n_no_pose += 1
                continue
            self._pending.popleft()
            p0, p1 = self.poses.at(t0), self.poses.at(t1)
            if p0 is None or p1 is None:
                self._stats.n_no_pose += 1
                continue
            records.extend(self._emit(r0, r1, motion_delta(p0, p1, self.frame), t1, t0, chain))
        if self._trim_poses:
            keep = [t for t in (self.pairer.oldest_needed_ns,) if t is not None]
            keep += [self._pending[0][0]] if self._pending else []
            if keep:
                self.poses.discard_before(min(keep))
        return records

    def _emit(self, r0, r1, motion, t1, t0=None, chain=True):
        if self.quantiser_ is None:
            self._warm.append((r0, r1, motion, t1, t0, chain))
            if self.warmup is not None and len(self._warm) >= self.warmup:
                return self._fit_warmup()
            return []
        before = self.quantiser_.n_actions_
        q = int(self.quantiser_.encode(motion)[0])
        self._stats.n_new_actions += self.quantiser_.n_actions_ - before
        if q < 0:
            self._stats.n_unknown_actions += 1
            return []
        self._stats.n_triplets += 1
        return [TripletRecord(r0, r1, q, motion, t1, t0, chain)]

    def _fit_warmup(self):
        motions = np.stack([w[2] for w in self._warm])
        self.quantiser_ = MotionQuantiser(self.n_bins, self.random_state,
                                          unknown=self.unknown).fit(motions)
        ids = self.quantiser_.encode(motions)
        records = [TripletRecord(r0, r1, int(q), m, t1, t0, chain)
                   for (r0, r1, m, t1, t0, chain), q in zip(self._warm, ids)]
        self._warm = []
        self._stats.n_triplets += len(records)
        _logger.info('quantiser fitted on %d pairs: bins per axis %s, %d actions',
                     len(records), self.quantiser_.n_bins_.tolist(), self.quantiser_.n_actions_)
        return records


def build_triplets(images: Iterable[tuple[int, Any]], poses: Iterable[Any],
                   retina_shape: tuple[int, int] = (15, 15), dt_s: float = 0.5,
                   n_bins: int | Sequence[int] = 4, frame: str = 'body',
                   quantiser: MotionQuantiser | None = None,
                   random_state: int | np.random.Generator | None = 0,
                   return_stats: bool = False, **kwargs: Any
                   ) -> (tuple[Triplets, MotionQuantiser]
                         | tuple[Triplets, MotionQuantiser, BuilderStats]):
    """Build a :class:`~snet_ros.core.triplets.Triplets` set from a recording, streaming.

    Unlike :class:`TripletBuilder`'s online warm-up, the quantiser is fitted on *all* pairs
    (unless a fitted ``quantiser`` is given), so action ids follow the first appearance over
    the whole recording.

    Parameters
    ----------
    images : iterable of (t_ns, image)
        Consumed one at a time; ``image`` is a gray ndarray or an Image/CompressedImage-like
        message, decoded only if its frame is kept.
    poses : PoseTrack or iterable of Pose or of Odometry-like messages
        A track is used as is; anything else is read into an unbounded :class:`PoseTrack`
        first (poses are small).
    retina_shape, dt_s, n_bins, frame, random_state
        See :class:`TripletBuilder`.
    quantiser : MotionQuantiser or None, default=None
        Use this fitted quantiser instead of fitting one.
    return_stats : bool, default=False
        Also return the :class:`BuilderStats`.
    **kwargs
        Other :class:`TripletBuilder` parameters (``tolerance_s``, ``max_gap_factor``,
        ``interpolation``, ``max_pose_gap_s``, ``unknown``, ``strict``).

    Returns
    -------
    triplets : Triplets
        With ``motion`` (n, 4), ``stamps_ns`` (times of ``i1``), ``start_ns`` (times of
        ``i0``) and ``on_chain`` (all True unless ``overlap=True`` is passed).
    quantiser : MotionQuantiser
    stats : BuilderStats
        Only if ``return_stats``.

    Raises
    ------
    StreamError
        If no triplet could be built; the message gives the counters.
    """
    kwargs.setdefault('unknown', 'error' if quantiser is None else quantiser.unknown)
    builder = TripletBuilder(retina_shape, dt_s, n_bins, warmup=None, frame=frame,
                             pose_buffer=None, quantiser=quantiser, random_state=random_state,
                             **kwargs)
    if isinstance(poses, PoseTrack):
        builder.poses = poses  # used as is, never trimmed
    else:
        for pose in poses:
            builder.add_pose(pose)
    records = []
    for t_ns, image in images:
        records.extend(builder.add_image(t_ns, image))
    records.extend(builder.flush())
    stats = builder.stats
    if not records:
        msg = f'build_triplets: no triplets could be built ({stats.as_dict()})'
        raise StreamError(msg)
    q = builder.quantiser_
    triplets = Triplets(np.stack([r.i0 for r in records]), np.stack([r.i1 for r in records]),
                        np.array([r.action for r in records], dtype=np.int64),
                        builder.retina_shape, q.n_actions_,
                        np.stack([r.motion for r in records]),
                        np.array([r.t1_ns for r in records], dtype=np.int64),
                        np.array([r.t0_ns for r in records], dtype=np.int64),
                        np.array([r.on_chain for r in records], dtype=bool))
    _logger.info('build_triplets: %d triplets, %d actions; %s', len(triplets), q.n_actions_,
                 stats.as_dict())
    return (triplets, q, stats) if return_stats else (triplets, q)
