# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Environment images for the simulated protocols (paper section IV-A and IV-F).

Built-in images are square float64 arrays in [0, 1], generated from a
``numpy.random.Generator`` so that one seed always gives the same image:

* ``'texture'``: a natural-looking soil/gravel texture: shaded Voronoi "stones" of ~11 px
  with dark gaps, plus 1/f^2 spectral noise (~128 to 6 px) and fine grain, contrast
  normalised.
* ``'vstripes'``: smooth (sinusoidal) vertical stripes, period 7 px, random phase.
* ``'dstripes'``: the same stripes at 45 degrees (period 7 px across the stripes).
* ``'dots'``: bright antialiased dots of radius 2-4 px on a dark background.

Three photographs ship with the package (``snet_ros/sim/textures/``, CC0, see the
``SOURCE.md`` there), 512x512 grayscale, returned at their own size:

* ``'gravel'``: the closest to the paper's natural environment, "a textured picture of dry
  soil" (the paper's own 2448x2448 image is not available);
* ``'grass'`` and ``'brick'``.

Any other image file can be used through :func:`load_environment`.
"""

from pathlib import Path

import numpy as np

from ..core.validation import check_random_state

__all__ = ['ENVIRONMENT_NAMES', 'GENERATED_NAMES', 'PHOTO_NAMES', 'make_environment',
           'load_environment', 'get_environment', 'photo_path']

#: Environments generated from a seed at any size (:func:`make_environment`).
GENERATED_NAMES = ('texture', 'vstripes', 'dstripes', 'dots')
#: Photographs shipped with the package (:func:`photo_path`).
PHOTO_NAMES = ('gravel', 'grass', 'brick')
#: Every built-in name :func:`get_environment` accepts.
ENVIRONMENT_NAMES = GENERATED_NAMES + PHOTO_NAMES

_MIN_SIZE = 32
_STRIPE_PERIOD = 7.0


def _normalise(img, clip_sigma=2.5):
    """Z-score, clip at ``clip_sigma`` standard deviations and map to [0, 1]."""
    img = (img - img.mean()) / (img.std() + 1e-12)
    img = np.clip(img, -clip_sigma, clip_sigma)
    return (img + clip_sigma) / (2 * clip_sigma)


def _spectral_noise(size, rng, beta, f_min, f_max):
    """Gaussian noise whose power spectrum goes as 1/f^beta within [f_min, f_max] cycles/px."""
    fy = np.fft.fftfreq(size)[:, None]
    fx = np.fft.rfftfreq(size)[None, :]
    f = np.hypot(fx, fy)
    amp = np.zeros_like(f)
    band = (f >= f_min) & (f <= f_max)
    amp[band] = f[band] ** (-beta / 2)
    # Soft roll-off at the band's ends avoids ringing.
    amp *= np.exp(-(f / f_max) ** 4)
    spec = (rng.standard_normal(f.shape) + 1j * rng.standard_normal(f.shape)) * amp
    img = np.fft.irfft2(spec, s=(size, size))
    return (img - img.mean()) / (img.std() + 1e-12)


def _stamp_disks(img, centres, radii, values, mode):
    """Draw antialiased disks (vectorised over disks, looping over the small stamp window)."""
    size = img.shape[0]
    r_max = int(np.ceil(radii.max())) + 1
    base = np.floor(centres).astype(np.intp)
    for dy in range(-r_max, r_max + 1):
        for dx in range(-r_max, r_max + 1):
            px = base[:, 0] + dx
            py = base[:, 1] + dy
            d = np.hypot(px - centres[:, 0], py - centres[:, 1])
            cover = np.clip(radii + 0.5 - d, 0.0, 1.0)
            keep = (cover > 0) & (px >= 0) & (px < size) & (py >= 0) & (py < size)
            if mode == 'max':
                np.maximum.at(img, (py[keep], px[keep]), cover[keep] * values[keep])
            else:
                np.add.at(img, (py[keep], px[keep]), cover[keep] * values[keep])
    return img


def _worley(size, rng, cell, warp=2.0):
    """Jittered-grid Voronoi: nearest-seed index, F1, F2 and the offset to the nearest seed.

    The pixel grid is displaced by smooth noise of ``warp`` px so that cell edges wobble.
    """
    n_cells = int(np.ceil((size + 8 * warp) / cell)) + 2
    seeds = (np.mgrid[0:n_cells, 0:n_cells].transpose(1, 2, 0)[..., ::-1] - 1
             + rng.uniform(0.1, 0.9, (n_cells, n_cells, 2))) * cell
    y, x = np.mgrid[0:size, 0:size].astype(np.float64)
    x = x + 4 * warp + warp * _spectral_noise(size, rng, 2.0, 1 / 32, 1 / 6)
    y = y + 4 * warp + warp * _spectral_noise(size, rng, 2.0, 1 / 32, 1 / 6)
    x = np.clip(x, 0, (n_cells - 2) * cell - 1e-6)
    y = np.clip(y, 0, (n_cells - 2) * cell - 1e-6)
    gid = (y // cell).astype(np.intp) * n_cells + (x // cell).astype(np.intp) + n_cells + 1
    seeds_x = seeds[..., 0].ravel()
    seeds_y = seeds[..., 1].ravel()
    # Squared distances; F1 <= F2 are kept in place with masked copies (no temporaries).
    f1 = np.full((size, size), np.inf)
    f2 = np.full((size, size), np.inf)
    best_id = np.zeros((size, size), dtype=np.intp)
    off_x = np.zeros((size, size))
    off_y = np.zeros((size, size))
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            cid = gid + (oy * n_cells + ox)
            dx = x - np.take(seeds_x, cid)
            dy = y - np.take(seeds_y, cid)
            d = dx * dx + dy * dy
            closer = d < f1
            np.minimum(f2, np.where(closer, f1, d), out=f2)
            np.copyto(f1, d, where=closer)
            np.copyto(best_id, cid, where=closer)
            np.copyto(off_x, dx, where=closer)
            np.copyto(off_y, dy, where=closer)
    return best_id, np.sqrt(f1), np.sqrt(f2), (off_x, off_y), n_cells * n_cells


def _texture(size, rng):
    # Stones: Voronoi cells of ~11 px with their own brightness, a light from the top left,
    # and dark gaps at the cell borders (F2 - F1 small), like dry gravelly soil.
    cell = 11.0
    ids, f1, f2, off, n_ids = _worley(size, rng, cell)
    tone = rng.normal(0.0, 0.6, n_ids)[ids]
    light = -(off[0] + off[1]) / (np.sqrt(2) * cell)
    gap = np.clip((f2 - f1) / 3.0, 0.0, 1.0)
    gap = gap * gap * (3 - 2 * gap)
    stones = (tone + 0.9 * light) * gap - 1.6 * (1 - gap)
    # Soil shading (1/f^2 over ~128 to ~6 px) and fine sand grain (2-4 px).
    soil = _spectral_noise(size, rng, beta=2.0, f_min=1 / 128, f_max=1 / 6)
    grain = _spectral_noise(size, rng, beta=0.0, f_min=1 / 4, f_max=1 / 2)
    return _normalise(stones + 0.5 * soil + 0.25 * grain)


def _vstripes(size, rng):
    x = np.arange(size, dtype=np.float64)
    phase = rng.uniform(0, 2 * np.pi)
    row = 0.5 + 0.5 * np.sin(2 * np.pi * x / _STRIPE_PERIOD + phase)
    return np.broadcast_to(row, (size, size)).copy()


def _dstripes(size, rng):
    y, x = np.mgrid[0:size, 0:size].astype(np.float64)
    phase = rng.uniform(0, 2 * np.pi)
    # (x + y) / sqrt(2) is the distance across 45-degree stripes.
    return 0.5 + 0.5 * np.sin(2 * np.pi * (x + y) / (np.sqrt(2) * _STRIPE_PERIOD) + phase)


def _dots(size, rng):
    n_dots = int(size * size / 120)
    centres = rng.uniform(0, size, (n_dots, 2))
    radii = rng.uniform(2.0, 4.0, n_dots)
    values = rng.uniform(0.7, 1.0, n_dots)
    img = np.full((size, size), 0.1)
    return _stamp_disks(img, centres, radii, values, 'max')


_MAKERS = {'texture': _texture, 'vstripes': _vstripes, 'dstripes': _dstripes, 'dots': _dots}


def make_environment(name, size=1024, random_state=0):
    """Generate a built-in environment image.

    Parameters
    ----------
    name : {'texture', 'vstripes', 'dstripes', 'dots'}
    size : int, default=1024
        Side length in pixels (the paper uses a 2448x2448 image).
    random_state : None, int or numpy.random.Generator, default=0

    Returns
    -------
    env : ndarray of float64 of shape (size, size)
        Intensities in [0, 1].
    """
    if name not in _MAKERS:
        hint = (' (a photograph: use get_environment, which returns it at its own size)'
                if name in PHOTO_NAMES else '')
        msg = (f'make_environment (name): unknown environment {name!r}; expected one of '
               f'{GENERATED_NAMES}{hint}')
        raise ValueError(msg)
    if not isinstance(size, (int, np.integer)) or size < _MIN_SIZE:
        msg = f'make_environment (size): expected an int >= {_MIN_SIZE}, got {size!r}'
        raise ValueError(msg)
    rng = check_random_state(random_state)
    env = _MAKERS[name](int(size), rng)
    return np.clip(env, 0.0, 1.0)


def photo_path(name):
    """Path of the packaged photograph ``name`` (one of :data:`PHOTO_NAMES`).

    Raises
    ------
    ValueError
        If ``name`` is not a packaged photograph, or its file is missing from the installation.
    """
    if name not in PHOTO_NAMES:
        msg = f'photo_path (name): {name!r} is not one of the packaged photographs {PHOTO_NAMES}'
        raise ValueError(msg)
    path = Path(__file__).resolve().parent / 'textures' / f'{name}.png'
    if not path.is_file():
        msg = (f'photo_path: the packaged photograph {str(path)!r} is missing; reinstall '
               'snet_ros (setup.py package_data ships snet_ros/sim/textures/*.png)')
        raise ValueError(msg)
    return path


def load_environment(path, min_size=_MIN_SIZE):
    """Read any image file (via OpenCV) as a grayscale environment in [0, 1].

    Parameters
    ----------
    path : str or os.PathLike
    min_size : int, default=32
        The smallest accepted height and width.

    Returns
    -------
    env : ndarray of float64 of shape (H, W)

    Raises
    ------
    ValueError
        If the file is missing, does not decode (or the decoder reports corrupt data),
        declares more than :data:`snet_ros.io.image_decode.MAX_IMAGE_PIXELS` pixels, is smaller
        than ``min_size``, or a float image holds NaN or inf.
    """
    path = Path(path)
    if not path.is_file():
        msg = f'load_environment: no such image file: {str(path)!r}'
        raise ValueError(msg)
    from ..io.image_decode import decode_image_bytes
    # an ImageDecodeError is a ValueError naming the file
    img = decode_image_bytes(path.read_bytes(), f'load_environment: {str(path)!r}')
    if img.dtype.kind == 'f' and not np.all(np.isfinite(img)):
        bad = int(np.count_nonzero(~np.isfinite(img)))
        msg = (f'load_environment: image {str(path)!r} holds {bad} NaN or inf pixel values; '
               'an environment needs finite intensities')
        raise ValueError(msg)
    if min(img.shape[:2]) < min_size:
        msg = (f'load_environment: image {str(path)!r} is {img.shape[1]}x{img.shape[0]}, '
               f'smaller than {min_size}x{min_size}')
        raise ValueError(msg)
    if img.dtype.kind in 'ui':
        env = img.astype(np.float64) / np.iinfo(img.dtype).max
    else:
        env = img.astype(np.float64)
        lo, hi = np.nanmin(env), np.nanmax(env)
        env = (env - lo) / (hi - lo) if hi > lo else np.zeros_like(env)
    return np.clip(env, 0.0, 1.0)


def get_environment(spec, size=1024, random_state=0):
    """Return an environment from a built-in name, an image path, or a 2-D array.

    Parameters
    ----------
    spec : str, os.PathLike or ndarray of shape (H, W)
        One of :data:`ENVIRONMENT_NAMES`, a path to an image file, or an image in [0, 1].
    size, random_state
        Passed to :func:`make_environment` for generated names; a photograph
        (:data:`PHOTO_NAMES`) comes at its own size and needs no seed.

    Returns
    -------
    env : ndarray of float64 of shape (H, W)
    """
    if isinstance(spec, np.ndarray):
        env = np.asarray(spec, dtype=np.float64)
        if env.ndim != 2 or min(env.shape) < _MIN_SIZE or not np.all(np.isfinite(env)):
            msg = (f'get_environment (spec): expected a finite 2-D image of at least '
                   f'{_MIN_SIZE}x{_MIN_SIZE}, got shape {env.shape}')
            raise ValueError(msg)
        if env.min() < 0 or env.max() > 1:
            msg = (f'get_environment (spec): intensities must be in [0, 1], got '
                   f'[{env.min():.3g}, {env.max():.3g}]')
            raise ValueError(msg)
        return env
    if isinstance(spec, str) and spec in _MAKERS:
        return make_environment(spec, size=size, random_state=random_state)
    if isinstance(spec, str) and spec in PHOTO_NAMES:
        return load_environment(photo_path(spec))
    if isinstance(spec, str) and not Path(spec).suffix and not Path(spec).exists():
        msg = (f'get_environment (spec): {spec!r} is neither a built-in environment '
               f'{ENVIRONMENT_NAMES} nor an image file')
        raise ValueError(msg)
    return load_environment(spec)
