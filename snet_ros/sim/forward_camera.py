# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""A forward-looking drone camera: a pitched pinhole over a textured ground, a treeline and sky.

The down-looking world (:mod:`snet_ros.sim.world`) cannot show the paper's AR.Drone setting
(IV-G: a fixed camera pointing forward, ground in the bottom of the view, vegetation and sky
above it). This module renders that view, without ROS.

Scene
-----
* **Ground**: the plane ``z = 0`` of the ENU world (REP 103, metres), textured with an
  environment image (:func:`snet_ros.sim.get_environment`) of ``metres_per_pixel`` metres per
  pixel, tiled (the image wraps). Its pixel ``(px, py)`` lies at
  ``X = (px - W / 2) * mpp, Y = -(py - H / 2) * mpp``, so the world origin is the image
  centre and north is up, as in :mod:`snet_ros.tools.make_sample_bags`. Distant ground fades
  into haze: ``I = T exp(-d / haze_m) + haze_value (1 - exp(-d / haze_m))`` with ``d`` the
  distance along the ray.
* **Far field** (a cylindrical panorama at infinity, :func:`make_panorama`): a treeline band
  of textured foliage from elevation :data:`FAR_FIELD_EL_DEG` (just below the horizon, hiding
  the infinitely minified ground) up to a silhouette 3-14 degrees high, and a sky with soft
  clouds above it. A pixel's panorama column is its world azimuth (the drone's yaw plus the
  pixel's azimuth in the camera), its row the ray's elevation; so yaw shifts the far field
  sideways and nothing else moves it.

Camera
------
A pinhole of ``shape = (height, width)`` pixels with horizontal field of view ``hfov_deg``,
square pixels (``fx = fy = (width / 2) / tan(hfov / 2)``), principal point at the image centre
``(cx, cy) = ((width - 1) / 2, (height - 1) / 2)``, mounted at the body origin and pitched
``pitch_deg`` down from the horizontal. Body axes are x forward, y left, z up (REP 103); the
optical frame is x right, y down, z along the view (REP 103 ``_optical``). The drone's pose is
its 4 DoF ``(x, y, z, yaw)``: position in metres and yaw counter-clockwise from east; roll and
pitch of the airframe are not modelled (the camera holds its pitch).

So, as seen from the front: flying forward expands the ground away from the focus of
expansion on the horizon; flying sideways shifts the ground sideways (more in the near,
bottom rows); yaw shifts the whole image sideways; climbing moves the ground down, away from
the fixed horizon.

Rendering
---------
Each pixel is rendered at ``oversample x oversample`` sub-pixels and area-averaged. Each
sub-pixel ray is intersected with the ground or looked up in the panorama; both are read
from mip pyramids (successive 2x area reductions) at the level matching the sub-pixel's
footprint (``log2`` of its size in texels, from the finite differences of the texture
coordinates), blending the two nearest levels, so the ground near the horizon does not alias.

Reference predictor
-------------------
:meth:`ForwardCamera.oracle_warp` warps a frame by a known pose change: pixels of the new view
that see the ground are mapped through the ground plane (a homography), pixels that see the
far field through the rotation only (a point at infinity moves only with yaw).
"""

import math

import numpy as np

from ..core.validation import check_random_state
from .environments import get_environment

__all__ = ['FAR_FIELD_EL_DEG', 'ForwardCamera', 'ForwardGeometry', 'make_panorama']

#: Elevation (degrees) below which a ray sees the ground; at and above, the far field.
FAR_FIELD_EL_DEG = -1.0
_PAN_WIDTH = 2048           # 360 degrees, a power of 2 so that every mip level wraps exactly
_PAN_EL = (-10.0, 90.0)     # elevation range of the panorama rows, degrees
_PAN_HEIGHT = 512


def _noise(shape, rng, beta, f_min, f_max):
    """Standardised Gaussian noise with a ``1/f^beta`` power spectrum, periodic on ``shape``."""
    fy = np.fft.fftfreq(shape[0])[:, None]
    fx = np.fft.rfftfreq(shape[1])[None, :]
    f = np.hypot(fx, fy)
    amp = np.where((f >= f_min) & (f <= f_max), np.maximum(f, 1e-9) ** (-beta / 2), 0.0)
    amp *= np.exp(-(f / f_max) ** 4)  # soft upper edge: no ringing
    spec = (rng.standard_normal(f.shape) + 1j * rng.standard_normal(f.shape)) * amp
    img = np.fft.irfft2(spec, s=shape)
    return (img - img.mean()) / (img.std() + 1e-12)


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def make_panorama(random_state=0, width=_PAN_WIDTH, height=_PAN_HEIGHT):
    """Make the far field: a treeline band and a cloudy sky, a cylindrical panorama at infinity.

    Column ``c`` is the azimuth ``-2 pi c / width`` (counter-clockwise from east, so the
    panorama reads left to right as a camera turning clockwise sees it); row ``r`` is the
    elevation ``_PAN_EL[1] - (r + 0.5) * (_PAN_EL[1] - _PAN_EL[0]) / height`` degrees.

    * Treeline: from :data:`FAR_FIELD_EL_DEG` up to a silhouette ``h(az)`` of 3-14 degrees
      (smooth hills of crowns plus single crowns of 0.5-3 degrees), dark foliage (0.12-0.45)
      with fine leafy texture and darker gaps, slightly lighter towards the top.
    * Sky: 0.78 at the horizon to 0.62 at the zenith, with soft clouds (1/f^2 noise over
      ~20-1 cycles per 100 degrees, thresholded smoothly) up to 0.95.

    Parameters
    ----------
    random_state : None, int or numpy.random.Generator, default=0
    width, height : int
        Panorama size in pixels (360 degrees by ``_PAN_EL``).

    Returns
    -------
    panorama : ndarray of float64 of shape (height, width)
        Intensities in [0, 1].
    """
    rng = check_random_state(random_state)
    deg_per_row = (_PAN_EL[1] - _PAN_EL[0]) / height
    el = _PAN_EL[1] - (np.arange(height) + 0.5) * deg_per_row
    # Sky: gradient and clouds, flattened towards the horizon (clouds far away look thin).
    clouds = _noise((height, width), rng, beta=2.0, f_min=1 / 400, f_max=1 / 12)
    cover = _smoothstep((clouds - 0.3) / 1.2)
    gradient = 0.78 - 0.16 * np.clip(el / 90.0, 0, 1)
    sky = gradient[:, None] + (0.95 - gradient[:, None]) * 0.9 * cover
    # Treeline silhouette along the azimuth: periodic hills plus single crowns.
    hills = _noise((1, width), rng, beta=2.0, f_min=1 / 1024, f_max=1 / 40)[0]
    top = 7.0 + 2.5 * hills
    n_crowns = 260
    centres = rng.uniform(0, width, n_crowns)
    radii = rng.uniform(0.5, 3.0, n_crowns) / 360 * width
    heights = rng.uniform(1.0, 4.0, n_crowns)
    col = np.arange(width, dtype=np.float64)
    for c, r, hgt in zip(centres, radii, heights):
        d = np.abs((col - c + width / 2) % width - width / 2) / r
        top = np.maximum(top, 6.0 + 2.5 * hills + hgt * np.sqrt(np.clip(1 - d * d, 0, 1)))
    top = np.clip(top, 3.0, 14.0)
    foliage = (0.6 * _noise((height, width), rng, beta=1.0, f_min=1 / 24, f_max=1 / 2)
               + 0.4 * _noise((height, width), rng, beta=0.0, f_min=1 / 6, f_max=1 / 2))
    gaps = _smoothstep((_noise((height, width), rng, 1.5, 1 / 64, 1 / 3) + 1.2) / 1.0)
    shade = np.clip((el[:, None] - FAR_FIELD_EL_DEG) / (top[None, :] - FAR_FIELD_EL_DEG), 0, 1)
    trees = np.clip(0.27 + 0.09 * foliage + 0.06 * shade, 0.12, 0.45) * (0.55 + 0.45 * gaps)
    # Anti-aliased silhouette: coverage over one row.
    inside = np.clip((top[None, :] - el[:, None]) / deg_per_row + 0.5, 0.0, 1.0)
    pan = inside * trees + (1 - inside) * sky
    return np.clip(pan, 0.0, 1.0)


def _mip_pyramid(img):
    """Successive 2x area reductions of ``img`` down to a few pixels (float32 levels)."""
    import cv2
    levels = [np.ascontiguousarray(img, dtype=np.float32)]
    while min(levels[-1].shape) >= 4:
        h, w = levels[-1].shape
        levels.append(cv2.resize(levels[-1], ((w + 1) // 2, (h + 1) // 2),
                                 interpolation=cv2.INTER_AREA))
    return levels


def _sample_mip(levels, mx, my, wrap_y=True):
    """Trilinear lookup of ``levels`` at full-resolution coordinates ``(mx, my)`` (wrapping).

    The level is ``log2`` of the sample spacing in level-0 texels (from the coordinates' finite
    differences along both image axes, the larger of the two), blended between the two nearest
    levels.
    """
    import cv2
    gx = np.hypot(*np.gradient(mx))
    gy = np.hypot(*np.gradient(my))
    lod = np.log2(np.maximum(np.maximum(gx, gy), 1.0))
    lod = np.clip(lod, 0.0, len(levels) - 1.0)
    lo = np.floor(lod).astype(np.intp)
    frac = (lod - lo).astype(np.float32)
    h0, w0 = levels[0].shape
    out = np.zeros(mx.shape, dtype=np.float32)
    for k in range(int(lo.min()), int(min(lo.max() + 1, len(levels) - 1)) + 1):
        weight = np.where(lo == k, 1.0 - frac, 0.0) + np.where(lo == k - 1, frac, 0.0)
        if not np.any(weight > 0):
            continue
        h, w = levels[k].shape
        # Texel centres: level-k coordinate = (x + 0.5) * w / w0 - 0.5.
        kx = ((mx + 0.5) * (w / w0) - 0.5).astype(np.float32)
        ky = ((my + 0.5) * (h / h0) - 0.5).astype(np.float32)
        if not wrap_y:
            ky = np.clip(ky, 0, h - 1).astype(np.float32)  # wrap x only
        val = cv2.remap(levels[k], kx, ky, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
        out += weight.astype(np.float32) * val
    return out


def _rot_z(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class ForwardGeometry:
    """The pinhole geometry of the forward camera: rays, horizon and the oracle warp.

    Parameters
    ----------
    shape : tuple of int, default=(36, 64)
        ``(height, width)`` of the camera image.
    hfov_deg : float, default=80.0
        Horizontal field of view (the AR.Drone 2.0 front camera: about 80 degrees across its
        16:9 frame); gives ``fx = fy = (width / 2) / tan(hfov / 2)``.
    pitch_deg : float, default=10.0
        Downward pitch of the optical axis from the horizontal.
    intrinsics : tuple of 4 float, optional
        ``(fx, fy, cx, cy)`` in pixels (e.g. from a ``CameraInfo``'s ``K``), instead of
        ``hfov_deg`` and the image centre.

    Attributes
    ----------
    fx, fy, cx, cy : float
        Pinhole intrinsics in pixels.
    K : ndarray of shape (3, 3)
    """

    def __init__(self, shape=(36, 64), hfov_deg=80.0, pitch_deg=10.0, intrinsics=None):
        shape = tuple(int(v) for v in shape)
        if len(shape) != 2 or min(shape) < 2:
            msg = f'{type(self).__name__} (shape): expected (height, width) >= 2, got {shape}'
            raise ValueError(msg)
        if not 1.0 <= float(hfov_deg) <= 170.0:
            msg = f'{type(self).__name__} (hfov_deg): expected 1..170 degrees, got {hfov_deg!r}'
            raise ValueError(msg)
        if not -80.0 <= float(pitch_deg) <= 80.0:
            msg = (f'{type(self).__name__} (pitch_deg): expected -80..80 degrees, '
                   f'got {pitch_deg!r}')
            raise ValueError(msg)
        self.shape = shape
        self.pitch_deg = float(pitch_deg)
        h, w = shape
        if intrinsics is None:
            self.fx = self.fy = (w / 2) / math.tan(math.radians(float(hfov_deg)) / 2)
            self.cx, self.cy = (w - 1) / 2, (h - 1) / 2
        else:
            self.fx, self.fy, self.cx, self.cy = (float(v) for v in intrinsics)
            if not (self.fx > 0 and self.fy > 0):
                msg = f'{type(self).__name__} (intrinsics): fx, fy must be > 0, got {intrinsics}'
                raise ValueError(msg)
        self.hfov_deg = math.degrees(2 * math.atan((w / 2) / self.fx))
        self.K = np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def body_from_optical(self):
        """Rotation (3, 3) from the optical frame (x right, y down, z view) to the body frame."""
        p = math.radians(self.pitch_deg)
        return np.array([[0.0, -math.sin(p), math.cos(p)],
                         [-1.0, 0.0, 0.0],
                         [0.0, -math.cos(p), -math.sin(p)]])

    def _rays(self, oversample):
        """Body-frame ray directions (h * o, w * o, 3) of the sub-pixel centres (unnormalised)."""
        h, w = self.shape
        o = int(oversample)
        u = (np.arange(w * o) + 0.5) / o - 0.5
        v = (np.arange(h * o) + 0.5) / o - 0.5
        uu, vv = np.meshgrid((u - self.cx) / self.fx, (v - self.cy) / self.fy)
        d = np.stack([uu, vv, np.ones_like(uu)], axis=-1)
        return d @ self.body_from_optical.T

    def pixel_rays(self):
        """Body-frame unit ray directions (h, w, 3) of the pixel centres."""
        d = self._rays(1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def far_field_mask(self):
        """Boolean (h, w): pixels whose centre sees the far field (sky or treeline)."""
        d = self.pixel_rays()
        return np.degrees(np.arcsin(d[..., 2])) >= FAR_FIELD_EL_DEG

    def horizon_row(self):
        """Image row (float) of the horizon (elevation 0) on the image's vertical axis."""
        return self.cy - self.fy * math.tan(math.radians(self.pitch_deg))

    def oracle_warp(self, frame0, pose0, pose1, fill='border'):
        """Predict the frame at ``pose1`` from ``frame0`` taken at ``pose0``, by the geometry.

        For each pixel of the new view, the ray through its centre is followed to the ground
        (if it points below :data:`FAR_FIELD_EL_DEG`) and the ground point is projected into
        the old camera, or, for the far field, its direction alone is (a rotation). ``frame0``
        is read there by bilinear interpolation.

        Parameters
        ----------
        frame0 : ndarray of shape ``shape``
        pose0, pose1 : sequence of 4 float
            ``(x, y, z, yaw)`` of the two views.
        fill : {'border', 'mean'}, default='border'
            Value where the source falls outside ``frame0``: the nearest border pixel, or the
            frame's mean.

        Returns
        -------
        pred : ndarray of float64 of shape ``shape``
        valid : ndarray of bool of shape ``shape``
            Pixels whose source lies inside ``frame0``.
        """
        import cv2
        frame0 = np.asarray(frame0, dtype=np.float64)
        if frame0.shape != self.shape:
            msg = f'ForwardCamera.oracle_warp (frame0): expected shape {self.shape}, ' \
                  f'got {frame0.shape}'
            raise ValueError(msg)
        u0, v0 = self.source_coords(pose0, pose1)
        h, w = self.shape
        valid = (u0 >= -0.5) & (u0 <= w - 0.5) & (v0 >= -0.5) & (v0 <= h - 0.5)
        border = cv2.BORDER_REPLICATE
        pred = cv2.remap(frame0.astype(np.float32), u0.astype(np.float32),
                         v0.astype(np.float32), cv2.INTER_LINEAR, borderMode=border)
        pred = pred.astype(np.float64)
        if fill == 'mean':
            pred = np.where(valid, pred, frame0.mean())
        elif fill != 'border':
            msg = f"ForwardCamera.oracle_warp (fill): expected 'border' or 'mean', got {fill!r}"
            raise ValueError(msg)
        return pred, valid

    def source_coords(self, pose0, pose1):
        """Pixel coordinates ``(u0, v0)`` (each (h, w)) in view 0 of each pixel of view 1."""
        x0, y0, z0, yaw0 = (float(v) for v in pose0)
        x1, y1, z1, yaw1 = (float(v) for v in pose1)
        d_body = self.pixel_rays()
        d1 = d_body @ _rot_z(yaw1).T
        el = np.degrees(np.arcsin(np.clip(d1[..., 2], -1, 1)))
        ground = el < FAR_FIELD_EL_DEG
        t = np.where(ground, z1 / np.maximum(-d1[..., 2], 1e-9), 0.0)
        point = np.array([x1, y1, z1]) + t[..., None] * d1
        # Ground: the vector from camera 0 to the point; far field: the direction itself.
        vec = np.where(ground[..., None], point - np.array([x0, y0, z0]), d1)
        opt_from_world0 = self.body_from_optical.T @ _rot_z(yaw0).T
        q = vec @ opt_from_world0.T
        zq = np.where(q[..., 2] > 1e-9, q[..., 2], np.nan)
        u0 = self.fx * q[..., 0] / zq + self.cx
        v0 = self.fy * q[..., 1] / zq + self.cy
        # Behind camera 0: far outside, so it counts as invalid.
        u0 = np.where(np.isfinite(u0), u0, -1e6)
        v0 = np.where(np.isfinite(v0), v0, -1e6)
        return u0, v0



class ForwardCamera(ForwardGeometry):
    """Render the forward view of a drone at a 4-DoF pose (see the module docstring).

    Parameters
    ----------
    ground : str, os.PathLike or ndarray, default='texture'
        The ground texture: a built-in environment name, an image path or an array in [0, 1]
        (:func:`snet_ros.sim.get_environment`).
    shape : tuple of int, default=(36, 64)
        ``(height, width)`` of the camera image.
    hfov_deg : float, default=80.0
        Horizontal field of view (the AR.Drone 2.0 front camera: about 80 degrees across its
        16:9 frame).
    pitch_deg : float, default=10.0
        Downward pitch of the optical axis from the horizontal.
    metres_per_pixel : float, default=0.1
        Ground size of one texture pixel.
    env_size : int, default=1024
        Side of a built-in ground texture, pixels.
    oversample : int, default=3
        Sub-pixels per pixel along each axis.
    haze_m : float, default=80.0
        Distance over which the ground fades by 1/e into the haze.
    haze_value : float, default=0.62
    random_state : None, int or numpy.random.Generator, default=0
        Seeds a built-in ground (first) and the panorama.
    panorama : ndarray of shape (H, W), optional
        A far field to use instead of :func:`make_panorama` (columns: azimuth over 360
        degrees, rows: elevation over ``_PAN_EL``).

    Attributes
    ----------
    fx, fy, cx, cy : float
        Pinhole intrinsics in pixels.
    K : ndarray of shape (3, 3)
    """

    def __init__(self, ground='texture', shape=(36, 64), hfov_deg=80.0, pitch_deg=10.0,
                 metres_per_pixel=0.1, env_size=1024, oversample=3, haze_m=80.0,
                 haze_value=0.62, random_state=0, panorama=None):
        super().__init__(shape, hfov_deg, pitch_deg)
        for name, value in (('metres_per_pixel', metres_per_pixel), ('haze_m', haze_m)):
            if not float(value) > 0:
                msg = f'ForwardCamera ({name}): must be > 0, got {value!r}'
                raise ValueError(msg)
        if int(oversample) < 1:
            msg = f'ForwardCamera (oversample): must be >= 1, got {oversample!r}'
            raise ValueError(msg)
        rng = check_random_state(random_state)
        self.mpp = float(metres_per_pixel)
        self.oversample = int(oversample)
        self.haze_m = float(haze_m)
        self.haze_value = float(haze_value)
        self.set_ground(get_environment(ground, size=int(env_size), random_state=rng))
        pan = make_panorama(rng) if panorama is None else get_environment(panorama)
        self.panorama = pan
        self._pan_mips = _mip_pyramid(pan)
        self._rays_fine = self._rays(self.oversample)

    def set_ground(self, env):
        """Use ``env`` (ndarray (H, W) in [0, 1]) as the ground texture from now on."""
        env = get_environment(np.asarray(env, dtype=np.float64))
        self.ground = env
        self._ground_mips = _mip_pyramid(env)

    def render(self, pose):
        """Render the camera image at ``pose = (x, y, z, yaw)`` (metres, radians; ``z > 0``).

        Returns
        -------
        image : ndarray of float64 of shape ``shape``
            Intensities in [0, 1].
        """
        x, y, z, yaw = (float(v) for v in pose)
        if not z > 0:
            msg = f'ForwardCamera.render (pose): altitude must be > 0 m, got {z!r}'
            raise ValueError(msg)
        d = self._rays_fine @ _rot_z(yaw).T
        horiz = np.hypot(d[..., 0], d[..., 1])
        el = np.degrees(np.arctan2(d[..., 2], horiz))
        ground = el < FAR_FIELD_EL_DEG
        # Ground: ray parameter to z = 0; far-field rays get a harmless stand-in.
        t = np.where(ground, z / np.maximum(-d[..., 2], 1e-9), 0.0)
        gh, gw = self.ground.shape
        mx = gw / 2 + (x + t * d[..., 0]) / self.mpp
        my = gh / 2 - (y + t * d[..., 1]) / self.mpp
        # Far-field pixels next to the horizon would see huge texture gradients; give them
        # the nearest ground coordinates' level by copying the row above the horizon.
        mx = np.where(ground, mx, np.nan)
        my = np.where(ground, my, np.nan)
        mx, my = _fill_up(mx), _fill_up(my)
        tex = _sample_mip(self._ground_mips, mx, my).astype(np.float64)
        dist = t * np.linalg.norm(d, axis=-1)
        fog = np.exp(-dist / self.haze_m)
        ground_val = tex * fog + self.haze_value * (1 - fog)
        ph, pw = self.panorama.shape
        az = np.arctan2(d[..., 1], d[..., 0])
        px = np.mod(-az / (2 * math.pi) * pw, pw)
        # Unwrap columns along rows so that finite differences do not see the 2 pi jump.
        px = np.unwrap(px, period=pw, axis=1)
        py = (_PAN_EL[1] - el) / (_PAN_EL[1] - _PAN_EL[0]) * ph - 0.5
        far = _sample_mip(self._pan_mips, px, py, wrap_y=False).astype(np.float64)
        fine = np.where(ground, ground_val, far)
        return np.clip(_area_down(fine, self.oversample), 0.0, 1.0)

def _fill_up(a):
    """Replace NaNs in each column by the nearest finite value below them (the ground below)."""
    a = a.copy()
    h = a.shape[0]
    for r in range(h - 2, -1, -1):
        row = a[r]
        bad = ~np.isfinite(row)
        if np.any(bad):
            row[bad] = a[r + 1][bad]
    # Columns with no ground at all (camera pitched up): any finite stand-in.
    a[~np.isfinite(a)] = 0.0
    return a


def _area_down(img, o):
    """Mean over ``o x o`` blocks."""
    if o == 1:
        return img
    h, w = img.shape
    return img.reshape(h // o, o, w // o, o).mean(axis=(1, 3))
