# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The sim node's world, without ROS: a down-looking camera flying over an environment image.

Frames and units
----------------
The environment image lies on the ground plane. Its pixel ``(x, y)`` (x right, y down, see
:mod:`snet_ros.sim.retina`) is at the world point ``(X, Y) = (x * mpp, -y * mpp)`` metres of
the ENU ``odom`` frame (REP 103: x east, y north, z up), with ``mpp = metres_per_pixel``; the top
of the image is north. The camera looks straight down from altitude ``Z`` metres with its image
x axis along the body's heading; at yaw 0 the camera image is upright (north up). Its
magnification is ``zoom = altitude_ref / Z``, so at ``Z = altitude_ref`` one camera pixel is one
environment pixel, and flying higher sees a wider area, smaller. Yaw (counter-clockwise from
east, radians) is the retina ``angle`` of :func:`~snet_ros.sim.retina.sample_retina`. The
environment wraps around (a torus), so a flight never leaves it.

Flights
-------
The camera moves piecewise linearly between *knots* ``move_period_s`` apart:

* ``'xy'``: each move shifts the camera by ``(dx, dy)`` drawn from ``n_levels`` evenly spaced
  values in ``[-max_step_px, max_step_px]`` per axis (env pixels), yaw 0, constant altitude:
  with 4 levels, 16 clean actions (cf. the paper's ActXY).
* ``'rz'``: each move turns by one of ``n_levels`` yaw steps in ``[-max_dyaw, max_dyaw]`` and
  changes altitude by one of ``n_levels`` steps in ``[-max_dz, max_dz]``, at a fixed position
  (rotation and zoom, cf. ActRZ); the altitude is reflected into ``[z_min, z_max]``.
* ``'random'``: a continuous random flight whose per-move velocity in ``(x, y, z, yaw)`` follows
  an AR(1) process (correlation ``0.7`` from one move to the next) with the same maxima as
  standard deviations, clipped to twice that.

External object
---------------
An optional square of ``object_size_px`` camera pixels and intensity ``object_value`` moves over
the camera image at ``object_speed_px_s``, bouncing off the image borders, independently of the
camera: a change the camera's own movement does not explain (exafference). It is visible from
``object_start_s`` (seconds of flight time) on, during the first ``object_on_s`` of every
``object_on_s + object_off_s`` seconds.
"""

import math

import numpy as np

from ..core.validation import check_random_state
from .environments import get_environment
from .retina import sample_retina

__all__ = ['FLIGHTS', 'CameraFlight', 'FlightState', 'bouncing_square', 'draw_square']

FLIGHTS = ('xy', 'rz', 'random')
_AR = 0.7


def bouncing_square(t_s, camera_shape, size_px, speed_px_s, start_xy, direction, start_s=0.0,
                    on_s=3.0, off_s=3.0):
    """Where the external object (module docstring) is at flight time ``t_s``.

    Parameters
    ----------
    t_s : float
    camera_shape : tuple of int
        ``(height, width)`` of the image it moves over.
    size_px, speed_px_s : float
        Side of the square and its speed, camera pixels (per second).
    start_xy : ndarray of shape (2,)
        Start point as fractions in [0, 1] of the free span along x and y.
    direction : ndarray of shape (2,)
        Unit direction of travel (x, y).
    start_s, on_s, off_s : float
        The visibility schedule.

    Returns
    -------
    visible : bool
    xy : tuple of float or None
        Top-left corner in camera pixels while visible.
    """
    if t_s < start_s:
        return False, None
    period = on_s + off_s
    if period > 0 and (t_s - start_s) % period >= on_s:
        return False, None
    ch, cw = camera_shape
    span = np.array([cw, ch], dtype=np.float64) - size_px
    # bounce: a triangle wave over [0, span] along each axis
    travel = np.asarray(start_xy) * span + np.asarray(direction) * speed_px_s * t_s
    pos = np.abs((travel + span) % (2 * span) - span) if np.all(span > 0) else np.zeros(2)
    return True, (float(pos[0]), float(pos[1]))


def draw_square(img, xy, size_px, value):
    """Paint the object's square (top-left ``xy``, rounded to pixels) into ``img`` in place."""
    x0, y0 = (int(round(v)) for v in xy)
    img[y0:y0 + size_px, x0:x0 + size_px] = value
    return img


class FlightState:
    """The camera at one time: pose in env pixels and radians, and the ENU pose in metres."""

    __slots__ = ('t_s', 'x_px', 'y_px', 'z', 'yaw', 'enu', 'object_visible', 'object_xy')

    def __init__(self, t_s, x_px, y_px, z, yaw, mpp, object_visible, object_xy):
        self.t_s = t_s
        self.x_px, self.y_px, self.z, self.yaw = x_px, y_px, z, yaw
        self.enu = (x_px * mpp, -y_px * mpp, z, yaw)
        self.object_visible = object_visible
        self.object_xy = object_xy


class CameraFlight:
    """A camera flight over an environment; :meth:`frame` renders the camera image at a time.

    Parameters
    ----------
    environment : str, os.PathLike or ndarray
        A built-in environment name, an image path or an array (see
        :func:`snet_ros.sim.get_environment`).
    env_size : int, default=512
        Side of a built-in environment, in pixels.
    camera_shape : tuple of int, default=(64, 64)
        ``(height, width)`` of the camera image.
    flight : {'xy', 'rz', 'random'}, default='random'
    move_period_s : float, default=0.5
    max_step_px, max_dyaw, max_dz : float, default=8.0, 0.3, 0.5
        Largest move per period along x/y (env px), yaw (rad) and altitude (m).
    n_levels : int, default=4
        Step values per axis for ``'xy'`` and ``'rz'``.
    metres_per_pixel : float, default=0.01
    altitude_ref : float, default=10.0
        Altitude (m) at which the zoom is 1; the flight starts there.
    z_min, z_max : float, default=7.0, 14.0
    object_* : see the module docstring.
    random_state : None, int or numpy.random.Generator, default=0
        Seeds the environment (built-in ones), the start point and the flight.
    """

    def __init__(self, environment='texture', env_size=512, camera_shape=(64, 64),
                 flight='random', move_period_s=0.5, max_step_px=8.0, max_dyaw=0.3,
                 max_dz=0.5, n_levels=4, metres_per_pixel=0.01, altitude_ref=10.0, z_min=7.0,
                 z_max=14.0, object_enabled=False, object_start_s=0.0, object_on_s=3.0,
                 object_off_s=3.0, object_size_px=16, object_speed_px_s=20.0,
                 object_value=1.0, random_state=0):
        if flight not in FLIGHTS:
            msg = f'CameraFlight (flight): expected one of {FLIGHTS}, got {flight!r}'
            raise ValueError(msg)
        if not 0 < z_min <= altitude_ref <= z_max:
            msg = (f'CameraFlight (altitude): need 0 < z_min <= altitude_ref <= z_max, got '
                   f'{z_min}, {altitude_ref}, {z_max}')
            raise ValueError(msg)
        rng = check_random_state(random_state)
        self.env = get_environment(environment, size=int(env_size), random_state=rng)
        self.camera_shape = tuple(int(v) for v in camera_shape)
        self.flight = flight
        self.move_period_s = float(move_period_s)
        self.max_step_px, self.max_dyaw, self.max_dz = (float(max_step_px), float(max_dyaw),
                                                        float(max_dz))
        self.n_levels = int(n_levels)
        self.mpp = float(metres_per_pixel)
        self.altitude_ref, self.z_min, self.z_max = (float(altitude_ref), float(z_min),
                                                     float(z_max))
        self.object_enabled = bool(object_enabled)
        self.object_start_s = float(object_start_s)
        self.object_on_s, self.object_off_s = float(object_on_s), float(object_off_s)
        self.object_size_px = int(object_size_px)
        self.object_speed_px_s = float(object_speed_px_s)
        self.object_value = float(object_value)
        self._rng = rng
        h, w = self.env.shape
        start = np.array([rng.uniform(0, w), rng.uniform(0, h), self.altitude_ref, 0.0])
        self._knots = [start]  # state at t = k * move_period_s: (x_px, y_px, z, yaw)
        self._velocity = np.zeros(4)
        angle = rng.uniform(0, 2 * math.pi)
        self._object_dir = np.array([math.cos(angle), math.sin(angle)])
        self._object_start_xy = rng.uniform(0, 1, 2)

    def _levels(self, maximum):
        return np.linspace(-maximum, maximum, self.n_levels) if self.n_levels > 1 \
            else np.zeros(1)

    def _next_knot(self, last):
        rng = self._rng
        move = np.zeros(4)
        if self.flight == 'xy':
            move[0], move[1] = rng.choice(self._levels(self.max_step_px), 2)
        elif self.flight == 'rz':
            move[3] = rng.choice(self._levels(self.max_dyaw))
            move[2] = rng.choice(self._levels(self.max_dz))
        else:
            scale = np.array([self.max_step_px, self.max_step_px, self.max_dz, self.max_dyaw])
            self._velocity = (_AR * self._velocity
                              + math.sqrt(1 - _AR ** 2) * scale * rng.standard_normal(4))
            move = np.clip(self._velocity, -2 * scale, 2 * scale)
        knot = last + move
        if not self.z_min <= knot[2] <= self.z_max:
            knot[2] = last[2] - move[2]  # reflect off the altitude limits
            self._velocity[2] = -self._velocity[2]
        return knot

    def state(self, t_s):
        """The camera's :class:`FlightState` at flight time ``t_s >= 0`` seconds."""
        t_s = max(float(t_s), 0.0)
        k = int(t_s // self.move_period_s)
        while len(self._knots) < k + 2:
            self._knots.append(self._next_knot(self._knots[-1]))
        a, b = self._knots[k], self._knots[k + 1]
        s = t_s / self.move_period_s - k
        x, y, z, yaw = a + s * (b - a)
        h, w = self.env.shape
        yaw = math.pi - (math.pi - yaw) % (2 * math.pi)
        visible, obj = self._object(t_s)
        return FlightState(t_s, x % w, y % h, z, yaw, self.mpp, visible, obj)

    def _object(self, t_s):
        if not self.object_enabled:
            return False, None
        return bouncing_square(t_s, self.camera_shape, self.object_size_px,
                               self.object_speed_px_s, self._object_start_xy, self._object_dir,
                               self.object_start_s, self.object_on_s, self.object_off_s)

    def frame(self, t_s):
        """Render the camera image at ``t_s``.

        Returns
        -------
        image : ndarray of float64 of shape camera_shape
            Intensities in [0, 1].
        state : FlightState
        """
        st = self.state(t_s)
        zoom = self.altitude_ref / st.z
        img = sample_retina(self.env, [[st.x_px, st.y_px]], self.camera_shape, st.yaw, zoom,
                            border='wrap').reshape(self.camera_shape)
        if st.object_visible:
            draw_square(img, st.object_xy, self.object_size_px, self.object_value)
        return img, st
