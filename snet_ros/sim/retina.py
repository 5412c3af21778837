# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""A square (or rectangular) pixel retina that samples an environment image.

Coordinate convention
---------------------
* Images are indexed ``image[y, x]``: ``x`` grows to the right (columns), ``y`` grows down
  (rows). Centres are given as ``(x, y)`` in environment pixel coordinates; pixel ``(x, y)``
  is the sample point at the *centre* of that pixel, so integer coordinates hit pixels exactly.
* The retina centre is retina pixel ``(row, col) = (H // 2, W // 2)``; for odd sizes (15x15)
  this is the middle pixel. Retina pixel ``(row, col)`` has offset
  ``(u, v) = (col - W // 2, row - H // 2)`` from the centre.
* ``angle`` (radians) rotates the *camera* counter-clockwise as seen on the image (screen,
  y down); the image content therefore appears rotated clockwise in the patch. With
  ``angle = pi / 2`` the patch equals ``np.rot90(patch_at_angle_0, k=-1)``.
* ``zoom`` ``z`` magnifies: the retina's footprint on the environment has its side length
  scaled by ``1 / z`` (its area by ``1 / z**2``), so ``z > 1`` sees a smaller region, larger.

The retina pixel at offset ``(u, v)`` samples the environment at::

    x = cx + ( u * cos(angle) + v * sin(angle)) / zoom
    y = cy + (-u * sin(angle) + v * cos(angle)) / zoom

with bilinear interpolation. Coordinates within ``1e-9`` of an integer are snapped to it, so
integer centres with quarter-turn rotations and unit zoom copy pixels exactly.
"""

import numpy as np

__all__ = ['retina_offsets', 'retina_coords', 'bilinear', 'sample_retina']

_SNAP = 1e-9
_BORDERS = ('raise', 'clip', 'wrap')


def _check_shape(retina_shape, caller):
    try:
        shape = tuple(int(v) for v in retina_shape)
    except (TypeError, ValueError):
        shape = ()
    if len(shape) != 2 or min(shape) < 1:
        msg = f'{caller} (retina_shape): expected (height, width) >= 1, got {retina_shape!r}'
        raise ValueError(msg)
    return shape


def retina_offsets(retina_shape):
    """Offsets ``(u, v)`` of each retina pixel from the retina centre.

    Parameters
    ----------
    retina_shape : tuple of int
        ``(height, width)``.

    Returns
    -------
    u, v : ndarray of shape (height, width)
        Horizontal (right) and vertical (down) offsets in retina pixels.
    """
    h, w = _check_shape(retina_shape, 'retina_offsets')
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    return u - w // 2, v - h // 2


def _per_sample(value, n, name, caller):
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        msg = f'{caller} ({name}): expected a scalar or shape ({n},), got {arr.shape}'
        raise ValueError(msg)
    if not np.all(np.isfinite(arr)):
        msg = f'{caller} ({name}): values must be finite'
        raise ValueError(msg)
    return arr


def retina_coords(centres, retina_shape=(15, 15), angle=0.0, zoom=1.0, caller='retina_coords'):
    """Environment coordinates sampled by each retina pixel (see the module docstring).

    Parameters
    ----------
    centres : array-like of shape (n, 2)
        Retina centres ``(x, y)`` in environment pixels.
    retina_shape : tuple of int, default=(15, 15)
    angle : float or array-like of shape (n,), default=0.0
        Camera rotation in radians (counter-clockwise on the image).
    zoom : float or array-like of shape (n,), default=1.0
        Magnification ``z > 0``; the footprint side is ``1 / z`` of the retina size.

    Returns
    -------
    xs, ys : ndarray of shape (n, height, width)
    """
    centres = np.asarray(centres, dtype=np.float64)
    if centres.ndim != 2 or centres.shape[1] != 2:
        msg = f'{caller} (centres): expected shape (n, 2) as (x, y), got {centres.shape}'
        raise ValueError(msg)
    if not np.all(np.isfinite(centres)):
        msg = f'{caller} (centres): values must be finite'
        raise ValueError(msg)
    n = centres.shape[0]
    angle = _per_sample(angle, n, 'angle', caller)
    zoom = _per_sample(zoom, n, 'zoom', caller)
    if np.any(zoom <= 0):
        msg = f'{caller} (zoom): must be > 0, got min {zoom.min()}'
        raise ValueError(msg)
    u, v = retina_offsets(_check_shape(retina_shape, caller))
    if np.all(angle == 0) and np.all(zoom == 1):
        return centres[:, 0, None, None] + u, centres[:, 1, None, None] + v
    c = (np.cos(angle) / zoom)[:, None, None]
    s = (np.sin(angle) / zoom)[:, None, None]
    xs = centres[:, 0, None, None] + u * c + v * s
    ys = centres[:, 1, None, None] - u * s + v * c
    return _snap(xs), _snap(ys)


def _snap(coords):
    rounded = np.round(coords)
    return np.where(np.abs(coords - rounded) < _SNAP, rounded, coords)


def bilinear(images, xs, ys, fill=None):
    """Bilinear samples of one image, or of one image per sample, at ``(xs, ys)``.

    Parameters
    ----------
    images : ndarray of shape (h, w) or (n, h, w)
        One image shared by all samples, or one image per sample.
    xs, ys : ndarray of shape (n, ...)
        Sample coordinates (``x`` right, ``y`` down); must lie in ``[0, w-1] x [0, h-1]``
        unless ``fill`` is given.
    fill : ndarray of shape (n,), optional
        Value per sample for coordinates outside the image; if None they are clipped.

    Returns
    -------
    values : ndarray of the shape of ``xs``
    """
    images = np.asarray(images, dtype=np.float64)
    h, w = images.shape[-2:]
    if images.ndim == 2:
        base = 0
    else:
        base = (np.arange(images.shape[0]) * (h * w)).reshape((-1,) + (1,) * (xs.ndim - 1))
    flat = images.reshape(-1)
    xc = np.clip(xs, 0, w - 1)
    yc = np.clip(ys, 0, h - 1)
    # The top-left neighbour is clamped to w-2 / h-2 so that +1 stays inside; a point on the
    # last column then gets weight exactly 1 on the right neighbour.
    x0 = np.minimum(np.floor(xc), max(w - 2, 0))
    y0 = np.minimum(np.floor(yc), max(h - 2, 0))
    fx = xc - x0
    fy = yc - y0
    idx = (y0 * w + x0).astype(np.intp) + base
    dx1 = 1 if w > 1 else 0
    dy1 = w if h > 1 else 0
    gx = 1.0 - fx
    # Weighted sums (not p0 + f * (p1 - p0)) so that weights 0 and 1 copy pixels exactly.
    out = (np.take(flat, idx) * gx + np.take(flat, idx + dx1) * fx) * (1.0 - fy)
    idx += dy1
    out += (np.take(flat, idx) * gx + np.take(flat, idx + dx1) * fx) * fy
    if fill is not None:
        outside = (xs < 0) | (xs > w - 1) | (ys < 0) | (ys > h - 1)
        fill = np.asarray(fill, dtype=np.float64).reshape((-1,) + (1,) * (xs.ndim - 1))
        out = np.where(outside, fill, out)
    return out


def _gather(image, xs, ys):
    """Exact pixel lookup for integer coordinates inside ``image``."""
    return np.take(image.reshape(-1),
                   ys.astype(np.intp) * image.shape[1] + xs.astype(np.intp))


def sample_retina(env, centres, retina_shape=(15, 15), angle=0.0, zoom=1.0, border='raise'):
    """Sample ``n`` retina images from ``env`` (vectorised over all samples).

    Parameters
    ----------
    env : ndarray of shape (H, W)
        Environment image, intensities in [0, 1].
    centres : array-like of shape (n, 2)
        Retina centres ``(x, y)`` in environment pixels (x right, y down).
    retina_shape : tuple of int, default=(15, 15)
        ``(height, width)`` of the retina; Ns = height * width.
    angle : float or array-like of shape (n,), default=0.0
        Camera rotation in radians, counter-clockwise on the image (content turns clockwise).
    zoom : float or array-like of shape (n,), default=1.0
        Magnification; the sampled footprint side shrinks by ``1 / zoom``.
    border : {'raise', 'clip', 'wrap'}, default='raise'
        What to do when a sample point falls outside ``env``: raise ValueError, clamp it to
        the nearest edge, or wrap around (torus).

    Returns
    -------
    patches : ndarray of shape (n, Ns)
        Row-major flattened retina images.
    """
    caller = 'sample_retina'
    env = np.asarray(env, dtype=np.float64)
    if env.ndim != 2 or min(env.shape) < 2:
        msg = f'{caller} (env): expected a 2-D image of at least 2x2, got shape {env.shape}'
        raise ValueError(msg)
    if border not in _BORDERS:
        msg = f'{caller} (border): expected one of {_BORDERS}, got {border!r}'
        raise ValueError(msg)
    xs, ys = retina_coords(centres, retina_shape, angle, zoom, caller=caller)
    n = xs.shape[0]
    h, w = env.shape
    if border == 'raise' and n:
        bad = ((xs < 0) | (xs > w - 1) | (ys < 0) | (ys > h - 1)).reshape(n, -1).any(axis=1)
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            msg = (f'{caller} (centres): {int(bad.sum())} of {n} retinas reach outside the '
                   f'{w}x{h} environment, first at index {first} centre '
                   f'{tuple(np.asarray(centres, dtype=float)[first])}')
            raise ValueError(msg)
    elif border == 'wrap':
        # Pad by one pixel so the +1 neighbour of the last column/row wraps to the first.
        env = np.pad(env, ((0, 1), (0, 1)), mode='wrap')
        xs = np.mod(xs, w)
        ys = np.mod(ys, h)
    if border != 'wrap' and np.all(np.floor(xs[:, 0, 0]) == xs[:, 0, 0]) \
            and np.all(np.floor(ys[:, 0, 0]) == ys[:, 0, 0]) and _is_translation(angle, zoom):
        # Integer centres, no rotation or zoom: every sample is a pixel, copy it.
        if border == 'clip':
            xs, ys = np.clip(xs, 0, w - 1), np.clip(ys, 0, h - 1)
        return _gather(env, xs, ys).reshape(n, -1)
    return bilinear(env, xs, ys).reshape(n, -1)


def _is_translation(angle, zoom):
    return bool(np.all(np.asarray(angle) == 0) and np.all(np.asarray(zoom) == 1))
