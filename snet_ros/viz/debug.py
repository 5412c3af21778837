# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The learner's ``snet/debug_image``: retina, prediction and residual side by side, as RGB.

A 15x15 retina is a speck in any image viewer, so :func:`debug_image` upscales each panel by an
integer ``scale`` (at least 4; by default so that the longer retina side is about
:data:`TARGET_PX` pixels) and writes the panel names above and the exafference score below.

Layout (all sizes in pixels, ``ph, pw = h * scale, w * scale``)::

    +-----+------------+-----+------------+-----+------------+-----+   BAR rows: labels
    | GAP |     i1     | GAP | prediction | GAP |  residual  | GAP |   ph rows: panels
    +-----+------------+-----+------------+-----+------------+-----+   BAR rows: score text

- ``i1`` and ``prediction``: gray, ``round(255 * clip(v, 0, 1))`` in all three channels.
- ``residual``: white at 0, red for ``r > 0`` (``i1`` brighter than predicted), blue for
  ``r < 0``, full colour at ``|r| >= residual_range``; a fixed range (not per frame) keeps
  frames comparable, so a quiet frame looks quiet.

:func:`debug_layout` gives the panel boxes, so a reader can crop them back out.
"""

import math
from typing import NamedTuple, Optional

import cv2
import numpy as np

__all__ = ['PANELS', 'TARGET_PX', 'BAR', 'GAP', 'DebugLayout', 'debug_layout', 'debug_image']

#: Panel names, left to right.
PANELS = ('i1', 'prediction', 'residual')
#: Default size of the longer retina side in each panel.
TARGET_PX = 240
#: Height of the label bar above and of the score bar below the panels.
BAR = 24
#: Width of the gaps around and between the panels.
GAP = 6
_BG = (32, 32, 32)
_TEXT = (255, 255, 255)


class DebugLayout(NamedTuple):
    """Where :func:`debug_image` puts things.

    Attributes
    ----------
    scale : int
        Pixels per retina pixel.
    shape : tuple of int
        ``(height, width)`` of the image.
    panels : dict of str -> tuple of int
        ``(row0, col0, height, width)`` of each of :data:`PANELS`.
    score_box : tuple of int
        ``(row0, col0, height, width)`` of the score text bar.
    """

    scale: int
    shape: tuple
    panels: dict
    score_box: tuple


def debug_layout(retina_shape, scale: Optional[int] = None) -> DebugLayout:
    """Return the :class:`DebugLayout` for a retina of shape ``(h, w)``.

    ``scale`` defaults to ``max(4, ceil(TARGET_PX / max(h, w)))``; a given one must be >= 4.
    """
    try:
        h, w = (int(v) for v in retina_shape)
    except (TypeError, ValueError):
        msg = f'debug_layout (retina_shape): expected (h, w), got {retina_shape!r}'
        raise ValueError(msg) from None
    if h < 1 or w < 1:
        msg = f'debug_layout (retina_shape): expected positive sizes, got {(h, w)}'
        raise ValueError(msg)
    if scale is None:
        scale = max(4, math.ceil(TARGET_PX / max(h, w)))
    scale = int(scale)
    if scale < 4:
        msg = f'debug_layout (scale): expected an int >= 4, got {scale}'
        raise ValueError(msg)
    ph, pw = h * scale, w * scale
    panels = {name: (BAR, GAP + k * (pw + GAP), ph, pw) for k, name in enumerate(PANELS)}
    width = GAP + len(PANELS) * (pw + GAP)
    return DebugLayout(scale, (BAR + ph + BAR, width), panels, (BAR + ph, 0, BAR, width))


def _gray(values, h, w):
    u8 = np.round(np.clip(values, 0.0, 1.0) * 255.0).astype(np.uint8).reshape(h, w)
    return np.repeat(u8[:, :, None], 3, axis=2)


def _diverging(values, h, w, span):
    k = np.round(np.clip(np.abs(values) / span, 0.0, 1.0) * 255.0).astype(np.uint8)
    k = k.reshape(h, w)
    fade = 255 - k
    full = np.full_like(k, 255)
    pos = np.stack([full, fade, fade], axis=2)      # red
    neg = np.stack([fade, fade, full], axis=2)      # blue
    return np.where((values.reshape(h, w) > 0)[:, :, None], pos, neg)


def _text(img, text, x, baseline, size=0.5):
    cv2.putText(img, text, (int(x), int(baseline)), cv2.FONT_HERSHEY_SIMPLEX, size, _TEXT, 1,
                cv2.LINE_AA)


def debug_image(i1, prediction, residual, retina_shape, score: Optional[float] = None,
                rmse: Optional[float] = None, level: Optional[float] = None,
                scale: Optional[int] = None, residual_range: float = 0.5) -> np.ndarray:
    """Compose the debug image of one triplet.

    Parameters
    ----------
    i1, prediction, residual : array-like of shape (Ns,) or (h, w)
        The retina after the move, the model's prediction of it and ``i1 - prediction``.
    retina_shape : tuple (h, w)
    score, rmse, level : float, optional
        The frame's exafference score, residual RMSE and self-caused level; ``score=None``
        writes "not scored" (no model yet, or an action the model does not know).
    scale : int, optional
        See :func:`debug_layout`.
    residual_range : float > 0, default=0.5
        ``|r|`` drawn at full colour.

    Returns
    -------
    rgb : ndarray of shape ``debug_layout(retina_shape, scale).shape + (3,)``, uint8
    """
    layout = debug_layout(retina_shape, scale)
    h, w = (int(v) for v in retina_shape)
    span = float(residual_range)
    if not (math.isfinite(span) and span > 0):
        msg = f'debug_image (residual_range): expected a finite value > 0, got {residual_range!r}'
        raise ValueError(msg)
    arrays = {}
    for name, values in zip(PANELS, (i1, prediction, residual)):
        arr = np.asarray(values, dtype=np.float64)
        if arr.size != h * w:
            msg = (f'debug_image ({name}): expected {h * w} values for retina_shape {(h, w)}, '
                   f'got shape {arr.shape}')
            raise ValueError(msg)
        arrays[name] = np.nan_to_num(arr.reshape(-1), nan=0.0, posinf=1.0, neginf=-1.0)
    small = {'i1': _gray(arrays['i1'], h, w), 'prediction': _gray(arrays['prediction'], h, w),
             'residual': _diverging(arrays['residual'], h, w, span)}
    img = np.empty(layout.shape + (3,), dtype=np.uint8)
    img[:] = _BG
    s = layout.scale
    for name in PANELS:
        r0, c0, ph, pw = layout.panels[name]
        img[r0:r0 + ph, c0:c0 + pw] = np.repeat(np.repeat(small[name], s, axis=0), s, axis=1)
        _text(img, name, c0 + 2, BAR - 7)
    if score is None:
        text = 'exafference: not scored'
    else:
        text = f'exafference {score:.2f}'
        if rmse is not None and level is not None:
            text += f'  (rmse {rmse:.4f} / level {level:.4f})'
    _text(img, text, GAP + 2, layout.score_box[0] + BAR - 7)
    return img
