# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The paper's two simulated motor spaces, ActXY and ActRZ (section IV-A), and triplet sampling.

Action ids
----------
Both protocols have 81 actions laid out on a 9x9 grid. ``action_params[:, 0]`` is the grid's
horizontal axis (column) and ``action_params[:, 1]`` its vertical axis (row); ids are row-major
over that grid: ``id = 9 * row + col``, so ``action_params.reshape(9, 9, 2)[row, col]`` is the
action's parameters.

* ``ActXY`` (``'xy'``): ``(dx, dy)`` in {-4..4} x {-4..4} env pixels; ``id = 9 * (dy + 4) +
  (dx + 4)``. The retina centre moves from ``c`` to ``c + (dx, dy)`` (x right, y down).
* ``ActRZ`` (``'rz'``): ``(angle_deg, zoom)`` in {-100:25:100} x {0.80:0.05:1.20};
  ``id = 9 * zoom_index + angle_index``. The camera turns by ``angle`` (counter-clockwise on the
  image, so content appears to turn clockwise) and magnifies by ``zoom`` about its centre (see
  :mod:`snet_ros.sim.retina`).

In both, ``i0`` is sampled at an integer centre with angle 0 and zoom 1.
"""

from dataclasses import dataclass

import numpy as np

from ..core.triplets import Triplets
from ..core.validation import check_actions, check_random_state
from .retina import retina_offsets, sample_retina

__all__ = ['Protocol', 'ACT_XY', 'ACT_RZ', 'PROTOCOL_NAMES', 'get_protocol', 'make_triplets',
           'make_splits']


@dataclass(frozen=True, eq=False)
class Protocol:
    """A finite set of retina moves.

    Attributes
    ----------
    name : str
        ``'xy'`` or ``'rz'``.
    action_params : ndarray of shape (n_actions, 2)
        ``(dx, dy)`` in px for ``'xy'``; ``(angle_deg, zoom)`` for ``'rz'``.
    grid_shape : tuple of int
        ``(n_rows, n_cols)`` of the action grid; ``id = n_cols * row + col``.
    axis_labels : tuple of str
        Labels of ``action_params[:, 0]`` (grid columns) and ``action_params[:, 1]`` (rows).
    """

    name: str
    action_params: np.ndarray
    grid_shape: tuple
    axis_labels: tuple

    @property
    def n_actions(self):
        """The number of actions (81 for both paper protocols)."""
        return int(self.action_params.shape[0])

    def transforms(self, action_ids):
        """Return the geometry of each action: retina shift, camera angle and zoom.

        Parameters
        ----------
        action_ids : array-like of int of shape (n,)

        Returns
        -------
        shift : ndarray of shape (n, 2)
            Move of the retina centre ``(dx, dy)`` in env pixels.
        angle : ndarray of shape (n,)
            Camera rotation in radians (counter-clockwise on the image).
        zoom : ndarray of shape (n,)
        """
        caller = f'Protocol({self.name!r}).transforms'
        ids = np.asarray(action_ids)
        if ids.ndim != 1:
            msg = f'{caller} (action_ids): expected shape (n,), got {ids.shape}'
            raise ValueError(msg)
        ids = check_actions(ids, 'action_ids', caller, ids.shape[0], self.n_actions)
        params = self.action_params[ids]
        n = ids.shape[0]
        if self.name == 'xy':
            return params.copy(), np.zeros(n), np.ones(n)
        return np.zeros((n, 2)), np.deg2rad(params[:, 0]), params[:, 1].copy()

    def margin(self, retina_shape=(15, 15)):
        """Return the smallest border (px) keeping every action's retina inside the environment."""
        u, v = retina_offsets(retina_shape)
        corners = np.stack([u[[0, 0, -1, -1], [0, -1, 0, -1]],
                            v[[0, 0, -1, -1], [0, -1, 0, -1]]], axis=1)
        ids = np.arange(self.n_actions)
        shift, angle, zoom = self.transforms(ids)
        c = (np.cos(angle) / zoom)[:, None]
        s = (np.sin(angle) / zoom)[:, None]
        # The footprint is convex, so its corners reach farthest.
        dx = shift[:, :1] + corners[:, 0] * c + corners[:, 1] * s
        dy = shift[:, 1:] - corners[:, 0] * s + corners[:, 1] * c
        return int(np.ceil(max(np.abs(dx).max(), np.abs(dy).max()) - 1e-9))

    def apply(self, env, centres, action_ids, retina_shape=(15, 15)):
        """Post-action images ``i1`` for retinas at ``centres`` taking ``action_ids``.

        Parameters
        ----------
        env : ndarray of shape (H, W)
        centres : array-like of shape (n, 2)
            Pre-action retina centres ``(x, y)`` (where ``i0`` was sampled).
        action_ids : array-like of int of shape (n,)
        retina_shape : tuple of int, default=(15, 15)

        Returns
        -------
        I1 : ndarray of shape (n, Ns)
        """
        centres = np.asarray(centres, dtype=np.float64)
        shift, angle, zoom = self.transforms(action_ids)
        if centres.shape != shift.shape:
            msg = (f'Protocol({self.name!r}).apply (centres): expected shape '
                   f'({shift.shape[0]}, 2), got {centres.shape}')
            raise ValueError(msg)
        return sample_retina(env, centres + shift, retina_shape, angle, zoom)


def _grid(values_col, values_row):
    row, col = np.meshgrid(values_row, values_col, indexing='ij')
    return np.stack([col.ravel(), row.ravel()], axis=1).astype(np.float64)


ACT_XY = Protocol('xy', _grid(np.arange(-4, 5), np.arange(-4, 5)), (9, 9),
                  ('dx (px)', 'dy (px)'))
ACT_RZ = Protocol('rz', _grid(np.arange(-100, 101, 25), np.round(np.linspace(0.8, 1.2, 9), 2)),
                  (9, 9), ('rotation (deg)', 'zoom'))
ACT_XY.action_params.setflags(write=False)
ACT_RZ.action_params.setflags(write=False)

_PROTOCOLS = {'xy': ACT_XY, 'rz': ACT_RZ}
PROTOCOL_NAMES = tuple(_PROTOCOLS)


def get_protocol(spec):
    """``'xy'`` / ``'rz'`` (case-insensitive, ``'ActXY'`` also accepted) or a Protocol."""
    if isinstance(spec, Protocol):
        return spec
    key = str(spec).lower()
    key = key[3:] if key.startswith('act') else key
    if key not in _PROTOCOLS:
        msg = f'get_protocol: unknown protocol {spec!r}; expected one of {PROTOCOL_NAMES}'
        raise ValueError(msg)
    return _PROTOCOLS[key]


def _check_env(env, caller):
    env = np.asarray(env, dtype=np.float64)
    if env.ndim != 2:
        msg = f'{caller} (env): expected a 2-D image, got shape {env.shape}'
        raise ValueError(msg)
    return env


def make_triplets(env, protocol, n_per_action=100, retina_shape=(15, 15), random_state=None):
    """Sample ``n_per_action`` triplets of every action at random retina positions.

    The ``n_per_action * n_actions`` triplets come in random order. Each ``i0`` is sampled at
    an integer centre drawn uniformly among those whose every action stays inside ``env``;
    ``i1`` by :meth:`Protocol.apply`. ``motion`` holds the action's parameters.

    Parameters
    ----------
    env : ndarray of shape (H, W)
        Environment image in [0, 1] (see :mod:`snet_ros.sim.environments`).
    protocol : {'xy', 'rz'} or Protocol
    n_per_action : int, default=100
    retina_shape : tuple of int, default=(15, 15)
    random_state : None, int or numpy.random.Generator

    Returns
    -------
    triplets : Triplets
        ``I0``, ``I1`` of shape (n_per_action * 81, Ns), ``motion`` of shape (n, 2).
    """
    caller = 'make_triplets'
    protocol = get_protocol(protocol)
    env = _check_env(env, caller)
    if not isinstance(n_per_action, (int, np.integer)) or n_per_action < 1:
        msg = f'{caller} (n_per_action): expected an int >= 1, got {n_per_action!r}'
        raise ValueError(msg)
    rng = check_random_state(random_state)
    margin = protocol.margin(retina_shape) + 1
    h, w = env.shape
    if w - 2 * margin < 1 or h - 2 * margin < 1:
        msg = (f'{caller} (env): a {w}x{h} environment is too small for protocol '
               f'{protocol.name!r} with retina {tuple(retina_shape)} (border {margin} px)')
        raise ValueError(msg)
    actions = rng.permutation(np.repeat(np.arange(protocol.n_actions), n_per_action))
    n = actions.shape[0]
    centres = np.stack([rng.integers(margin, w - margin, n),
                        rng.integers(margin, h - margin, n)], axis=1).astype(np.float64)
    I0 = sample_retina(env, centres, retina_shape)
    I1 = protocol.apply(env, centres, actions, retina_shape)
    return Triplets(I0, I1, actions, retina_shape, protocol.n_actions,
                    motion=protocol.action_params[actions])


def make_splits(env, protocol, n_per_action=100, retina_shape=(15, 15), random_state=0):
    """Train, validation and test sets as in the paper (IV-A): n, n // 2 and n per action.

    All three are drawn independently, in that order, from one Generator, so a seed
    reproduces them.

    Returns
    -------
    train, val, test : Triplets
    """
    rng = check_random_state(random_state)
    n_val = max(1, int(n_per_action) // 2)
    train = make_triplets(env, protocol, n_per_action, retina_shape, rng)
    val = make_triplets(env, protocol, n_val, retina_shape, rng)
    test = make_triplets(env, protocol, n_per_action, retina_shape, rng)
    return train, val, test
