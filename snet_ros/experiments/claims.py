# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The paper's qualitative claims about the emergent fields (IV-B, IV-C), as numbers.

The paper shows its findings as pictures (Figs. 5-7) and words. Here each becomes a statistic
with a test, computed from the fitted fields of every run of the model comparison:

* **RZ: small central, large peripheral RFs** (IV-C, Fig. 6 bottom): the effective area of each
  used RF against the distance of its centroid from the retina centre, pooled over runs;
  Spearman's rank correlation (one-sided, positive) and the least-squares slope.
* **XY: uniform RF sizes** (IV-C, Fig. 6 top): the coefficient of variation of the RF areas per
  run, lower under ExpXY than under ExpRZ (one-sided Mann-Whitney U over the runs).
* **RZ: MFs group by angular range** (IV-C, Fig. 7 bottom): per movement field the circular
  spread of the rotation angles of the actions loading on it, weighted by the loadings; its
  mean over MFs and runs against the same statistic with the loadings assigned to random
  actions (a permutation test). The zooms' spread is reported beside it as the contrast.
* **Larger error at the border** (IV-B, Fig. 5): mean per-pixel test RMSE on the outer ring of
  the retina over the interior's; one-sided Mann-Whitney U of ring against interior pixels of the
  run-mean map.

Each claim says whether it *holds at the run's size*: the direction the paper states and the
test's ``p < ALPHA``. A claim that the size cannot show (too few runs for the test) does not
hold at that size, and its sentence says why. The functions are pure (arrays in, numbers out);
:func:`compare_claims` reads the results of :func:`snet_ros.experiments.compare.run_compare`.
``python -m snet_ros.experiments.claims results.json`` measures them on stored results.
"""

import math

import numpy as np

from snet_ros.core.metrics import rmse_per_pixel
from snet_ros.sim import get_protocol
from snet_ros.viz import maps

from ._common import to_list
from .tables import Table

__all__ = ['ALPHA', 'effective_area', 'mass_area', 'rf_eccentricity', 'rf_size_eccentricity',
           'rf_size_cv', 'rf_size_uniformity', 'weighted_spread', 'mf_spread', 'mf_grouping',
           'border_mask', 'border_error', 'run_fields', 'compare_claims', 'claims_table',
           'claim_sentences', 'main']

#: Level of every claim's test.
ALPHA = 0.05
_NAME = {'xy': 'ExpXY', 'rz': 'ExpRZ'}


# -- receptive fields ------------------------------------------------------------------------

def _fields(S, caller):
    S = np.asarray(S, dtype=np.float64)
    if S.ndim != 2 or S.shape[0] == 0 or S.shape[1] == 0:
        msg = f'{caller} (S): expected a non-empty 2-D array (n_sensors, Ns), got {S.shape}'
        raise ValueError(msg)
    if not np.all(np.isfinite(S)):
        msg = f'{caller} (S): has NaN or infinite entries'
        raise ValueError(msg)
    return np.clip(S, 0.0, None)


def effective_area(S):
    """Effective area of each receptive field, ``(sum_p w_p)^2 / sum_p w_p^2`` pixels.

    It is the number of pixels of an RF with equal weights on them (the participation ratio), so
    it needs no threshold and a faint tail counts little.

    Parameters
    ----------
    S : array-like of shape (n_sensors, Ns)
        Receptive fields as rows (negative entries count as 0).

    Returns
    -------
    area : ndarray of shape (n_sensors,)
        In pixels, in ``[1, Ns]``; NaN for an all-zero RF.
    """
    S = _fields(S, 'effective_area')
    total = S.sum(axis=1)
    sq = np.einsum('ij,ij->i', S, S)
    with np.errstate(invalid='ignore', divide='ignore'):
        area = total ** 2 / sq
    area[sq <= 0.0] = np.nan
    return area


def mass_area(S, fraction=0.9):
    """Count the pixels carrying ``fraction`` of each RF's weight (its largest weights first).

    Parameters
    ----------
    S : array-like of shape (n_sensors, Ns)
    fraction : float, default=0.9
        In ``(0, 1]``.

    Returns
    -------
    area : ndarray of shape (n_sensors,), float64
        Smallest ``k`` such that the ``k`` largest weights sum to ``fraction`` of the row's
        total; NaN for an all-zero RF.
    """
    if not 0.0 < float(fraction) <= 1.0:
        msg = f'mass_area (fraction): expected a value in (0, 1], got {fraction!r}'
        raise ValueError(msg)
    S = _fields(S, 'mass_area')
    w = -np.sort(-S, axis=1)
    cum = np.cumsum(w, axis=1)
    total = cum[:, -1]
    # A relative tolerance so that fraction=1 is met by the last positive weight despite rounding.
    need = float(fraction) * total * (1.0 - 1e-12)
    area = (cum < need[:, None]).sum(axis=1).astype(np.float64) + 1.0
    area[total <= 0.0] = np.nan
    return area


def rf_eccentricity(S, retina_shape):
    """Distance of each RF's weighted centroid from the retina centre, in pixels.

    The centre is ``((h - 1) / 2, (w - 1) / 2)`` in (row, column) pixel coordinates, the
    centroid that of :func:`snet_ros.viz.maps.rf_centroids`.

    Returns
    -------
    distance : ndarray of shape (n_sensors,)
        NaN for an all-zero RF.
    """
    h, w = maps._check_shape(retina_shape, 'rf_eccentricity')
    cent = maps.rf_centroids(_fields(S, 'rf_eccentricity'), (h, w))
    return np.hypot(cent[:, 0] - (h - 1) / 2.0, cent[:, 1] - (w - 1) / 2.0)


def _used_areas(S, retina_shape=None, rtol=1e-3, measure=effective_area):
    """Areas (and eccentricities with ``retina_shape``) of the non-empty RFs."""
    S = _fields(S, 'rf size')
    used = maps.used_rfs(S, rtol=rtol)
    area = measure(S)[used]
    if retina_shape is None:
        return area
    return area, rf_eccentricity(S, retina_shape)[used]


def rf_size_eccentricity(S_runs, retina_shape, rtol=1e-3):
    """RF area against eccentricity, pooled over runs (central small, peripheral large?).

    Parameters
    ----------
    S_runs : sequence of array-like of shape (n_sensors, Ns)
        The receptive fields of each run.
    retina_shape : tuple (h, w)
    rtol : float, default=1e-3
        RFs whose peak is below ``rtol`` times the run's largest weight are empty and left out
        (:func:`snet_ros.viz.maps.used_rfs`).

    Returns
    -------
    dict
        ``n_rfs`` (pooled), ``spearman_rho`` and ``p_value`` (one-sided, ``rho > 0``; None
        when fewer than 3 RFs or a constant variable), ``slope`` (area pixels per pixel of
        eccentricity, least squares) and ``intercept``, ``rho_runs`` (each run's rho, None where
        undefined), ``area`` and ``distance`` (pooled lists); ``mass_rho`` and ``mass_p``: the
        same test with the pixels carrying 90% of the weight (:func:`mass_area`) as the area,
        a check that the verdict does not hang on the definition.
    """
    areas, dists, rho_runs, mass = [], [], [], []
    for S in S_runs:
        a, d = _used_areas(S, retina_shape, rtol)
        areas.append(a)
        dists.append(d)
        rho_runs.append(_spearman(d, a)[0])
        mass.append(_used_areas(S, None, rtol, mass_area))
    a = np.concatenate(areas) if areas else np.zeros(0)
    d = np.concatenate(dists) if dists else np.zeros(0)
    rho, p = _spearman(d, a)
    mass_rho, mass_p = _spearman(d, np.concatenate(mass) if mass else np.zeros(0))
    slope = intercept = None
    if a.size >= 2 and np.ptp(d) > 0:
        slope, intercept = (float(v) for v in np.polyfit(d, a, 1))
    return {'n_rfs': int(a.size), 'spearman_rho': rho, 'p_value': p, 'slope': slope,
            'intercept': intercept, 'rho_runs': rho_runs, 'mass_rho': mass_rho,
            'mass_p': mass_p,
            'area': [round(float(v), 3) for v in a], 'distance': [round(float(v), 3) for v in d]}


def _spearman(x, y):
    """Spearman's rho and its one-sided (rho > 0) p-value; None, None when undefined."""
    from scipy.stats import spearmanr
    if x.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None, None
    rho, p = spearmanr(x, y, alternative='greater')
    return float(rho), float(p)


def rf_size_cv(S, rtol=1e-3):
    """Coefficient of variation (sd / mean, ddof=0) of the effective areas of the used RFs.

    0 when all used RFs have the same area; NaN with no used RF.
    """
    a = _used_areas(S, None, rtol)
    if a.size == 0:
        return math.nan
    return float(a.std() / a.mean())


def rf_size_uniformity(S_runs_xy, S_runs_rz, rtol=1e-3):
    """Per-run CV of the RF areas under ExpXY against ExpRZ (XY more uniform?).

    Returns
    -------
    dict
        ``cv_runs`` and ``cv_mean`` per protocol (``'xy'``, ``'rz'``), ``p_value`` of the
        one-sided Mann-Whitney U test that the XY CVs are lower (None with fewer than 2 runs of
        either), ``min_p`` (the smallest p the run counts allow, ``1 / C(n_xy + n_rz, n_xy)``).
    """
    from scipy.stats import mannwhitneyu
    out = {}
    for key, runs in (('xy', S_runs_xy), ('rz', S_runs_rz)):
        cvs = [rf_size_cv(S, rtol) for S in runs]
        out[key] = {'cv_runs': cvs, 'cv_mean': float(np.mean(cvs)) if cvs else math.nan}
    x, z = out['xy']['cv_runs'], out['rz']['cv_runs']
    out['p_value'] = None
    out['min_p'] = 1.0 / math.comb(len(x) + len(z), len(x)) if x and z else None
    if len(x) >= 2 and len(z) >= 2:
        out['p_value'] = float(mannwhitneyu(x, z, alternative='less').pvalue)
    return out


# -- movement fields --------------------------------------------------------------------------

def weighted_spread(values, weights, circular=False):
    """Weighted spread of ``values`` for each column of ``weights``.

    Parameters
    ----------
    values : array-like of shape (n,)
        One value per row of ``weights``; degrees when ``circular``.
    weights : array-like of shape (n, m)
        Nonnegative; column ``j`` weights the values for field ``j``.
    circular : bool, default=False
        False: the weighted standard deviation. True: the circular standard deviation
        ``sqrt(-2 ln R)`` in degrees, ``R = |sum_i w_i exp(i theta_i)| / sum_i w_i`` (rotations
        are angles: the spread of {-100, 100} degrees is 160 degrees, not 200).

    Returns
    -------
    spread : ndarray of shape (m,)
        NaN for an all-zero column.
    """
    v = np.asarray(values, dtype=np.float64)
    w = np.clip(np.asarray(weights, dtype=np.float64), 0.0, None)
    if w.ndim != 2 or v.shape != (w.shape[0],):
        msg = (f'weighted_spread: expected values (n,) and weights (n, m), got {v.shape} and '
               f'{w.shape}')
        raise ValueError(msg)
    total = w.sum(axis=0)
    safe = np.where(total > 0, total, 1.0)
    if circular:
        z = np.exp(1j * np.deg2rad(v)) @ w / safe
        # R = 0 (opposite angles balancing) would be an infinite spread: cap it.
        r = np.clip(np.abs(z), 1e-12, 1.0)
        out = np.rad2deg(np.sqrt(-2.0 * np.log(r)))
    else:
        mean = v @ w / safe
        var = (v ** 2) @ w / safe - mean ** 2
        out = np.sqrt(np.clip(var, 0.0, None))
    out[total <= 0] = np.nan
    return out


def mf_spread(M, values, circular=False):
    """Loading-weighted mean over the movement fields of each field's spread of ``values``.

    ``sum_j m_j s_j / sum_j m_j`` with ``s_j`` from :func:`weighted_spread` of column ``j`` of
    ``M`` and ``m_j = sum_q M[q, j]`` its total loading, so an almost empty MF counts little.
    """
    M = np.clip(np.asarray(M, dtype=np.float64), 0.0, None)
    s = weighted_spread(values, M, circular=circular)
    mass = M.sum(axis=0)
    ok = mass > 0
    if not np.any(ok):
        return math.nan
    return float(np.sum(mass[ok] * s[ok]) / np.sum(mass[ok]))


def mf_grouping(M_runs, values, circular=False, n_shuffles=999, random_state=0):
    """Do the MFs group the actions by ``values``? A permutation test against random grouping.

    The statistic is the mean over runs of :func:`mf_spread`. Under the null the loadings have
    nothing to do with the values: each shuffle permutes the rows of every run's ``M`` (which
    action has which loading vector) and recomputes it.

    Parameters
    ----------
    M_runs : sequence of array-like of shape (n_actions, n_motors)
    values : array-like of shape (n_actions,)
        The parameter of each action, e.g. the rotation angle in degrees.
    circular : bool, default=False
    n_shuffles : int, default=999
    random_state : int or numpy.random.Generator, default=0

    Returns
    -------
    dict
        ``spread`` (observed), ``spread_runs``, ``baseline_mean`` and ``baseline_sd`` (over
        shuffles), ``ratio`` (``spread / baseline_mean``), ``p_value`` (one-sided,
        ``(1 + #{shuffled <= observed}) / (1 + n_shuffles)``), ``n_shuffles``.
    """
    from snet_ros.core.validation import check_random_state
    rng = check_random_state(random_state)
    Ms = [np.clip(np.asarray(M, dtype=np.float64), 0.0, None) for M in M_runs]
    if not Ms:
        msg = 'mf_grouping (M_runs): expected at least one run'
        raise ValueError(msg)
    observed_runs = [mf_spread(M, values, circular) for M in Ms]
    observed = float(np.mean(observed_runs))
    shuffled = np.empty(int(n_shuffles))
    for i in range(int(n_shuffles)):
        shuffled[i] = np.mean([mf_spread(M[rng.permutation(M.shape[0])], values, circular)
                               for M in Ms])
    base = float(shuffled.mean())
    return {'spread': observed, 'spread_runs': observed_runs, 'baseline_mean': base,
            'baseline_sd': float(shuffled.std(ddof=1)) if shuffled.size > 1 else 0.0,
            'ratio': observed / base if base > 0 else None,
            'p_value': float((1 + np.sum(shuffled <= observed)) / (1 + shuffled.size)),
            'n_shuffles': int(n_shuffles)}


# -- error at the border ----------------------------------------------------------------------

def border_mask(retina_shape, width=1):
    """Boolean (h, w) mask of the outer ring of ``width`` pixels."""
    h, w = maps._check_shape(retina_shape, 'border_mask')
    if not 1 <= int(width) or 2 * int(width) >= min(h, w):
        msg = f'border_mask (width): {width!r} leaves no interior in a {h}x{w} retina'
        raise ValueError(msg)
    mask = np.ones((h, w), dtype=bool)
    mask[width:h - width, width:w - width] = False
    return mask


def border_error(per_pixel_rmse, retina_shape, width=1):
    """Mean per-pixel RMSE on the outer ring over the interior's, with a rank test.

    Parameters
    ----------
    per_pixel_rmse : array-like of shape (Ns,) or (h, w)
    retina_shape : tuple (h, w)
    width : int, default=1
        Width of the ring in pixels.

    Returns
    -------
    dict
        ``border`` and ``interior`` means, ``ratio`` (border / interior) and ``p_value`` of the
        one-sided Mann-Whitney U test that ring pixels have the larger RMSE.
    """
    from scipy.stats import mannwhitneyu
    mask = border_mask(retina_shape, width)
    e = np.asarray(per_pixel_rmse, dtype=np.float64)
    if e.size != mask.size:
        msg = (f'border_error (per_pixel_rmse): expected {mask.size} values for a '
               f'{mask.shape[0]}x{mask.shape[1]} retina, got {e.size}')
        raise ValueError(msg)
    e = e.reshape(mask.shape)
    b, i = e[mask], e[~mask]
    return {'border': float(b.mean()), 'interior': float(i.mean()),
            'ratio': float(b.mean() / i.mean()) if i.mean() > 0 else None,
            'p_value': float(mannwhitneyu(b, i, alternative='greater').pvalue),
            'width': int(width)}


# -- from the experiments ---------------------------------------------------------------------

def run_fields(snet, nnet, test, digits=4):
    """Return what the claims need of one compare run, JSON-friendly.

    Parameters
    ----------
    snet : fitted SNet
    nnet : fitted LinearNNet
    test : Triplets
        The run's test set.

    Returns
    -------
    dict
        ``S``, ``M`` (SNet's fields) and ``per_pixel_rmse`` (``'SNet'``, ``'NNet'``: test RMSE
        per pixel, shape (Ns,)), as nested lists rounded to ``digits`` significant places.
    """
    pp = {name: to_list(rmse_per_pixel(est.predict(test.I0, test.actions), test.I1), digits)
          for name, est in (('SNet', snet), ('NNet', nnet))}
    return {'S': to_list(snet.S_, digits), 'M': to_list(snet.M_, digits), 'per_pixel_rmse': pp}


def _run_data(res):
    """Per run ``(S, M)`` and the per-pixel maps of a compare result (run 0 only if old)."""
    fields = [rec['fields'] for rec in res['runs'] if 'fields' in rec]
    if not fields:
        ex = res['example']
        fields = [{'S': ex['S'], 'M': ex['M'], 'per_pixel_rmse': None}]
    return fields


def _fmt(v, spec='.3f'):
    return 'n/a' if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def _p(v):
    return 'n/a' if v is None else (f'{v:.2g}' if v >= 1e-3 else f'{v:.1e}')


def _size(res):
    s = res['settings']
    return (f"{s['runs']} run{'s' if s['runs'] != 1 else ''}, "
            f"{s['n_per_action']['train']} triplets per action, "
            f"max_iter {s['snet_max_iter']}")


def compare_claims(compare_xy, compare_rz, n_shuffles=999, random_state=0, alpha=ALPHA):
    """Measure the four claims on the compare results of both protocols.

    Parameters
    ----------
    compare_xy, compare_rz : dict
        Results of :func:`snet_ros.experiments.compare.run_compare` for ``'xy'`` and ``'rz'``
        (each run's ``fields`` from :func:`run_fields`; older results with only ``example``
        give run 0's fields and no border numbers).
    n_shuffles : int, default=999
        Shuffles of the MF permutation test.
    random_state : int, default=0
    alpha : float, default=0.05

    Returns
    -------
    dict
        Per claim (``rf_size_eccentricity``, ``rf_size_uniformity``, ``mf_angular_grouping``,
        ``border_error``): ``claim`` (the paper's statement and where), ``measure``, the numbers,
        ``holds`` (bool) and ``sentence``; and ``size`` per protocol.
    """
    res = {'xy': compare_xy, 'rz': compare_rz}
    for key, r in res.items():
        if r.get('settings', {}).get('protocol') != key:
            msg = (f'compare_claims (compare_{key}): expected the results of '
                   f"run_compare('{key}'), got protocol {r.get('settings', {}).get('protocol')!r}")
            raise ValueError(msg)
    data = {k: _run_data(r) for k, r in res.items()}
    shape = {k: tuple(r['example']['retina_shape']) for k, r in res.items()}
    S_runs = {k: [np.asarray(f['S']) for f in v] for k, v in data.items()}
    out = {'size': {k: _size(r) for k, r in res.items()}, 'alpha': alpha}

    # RZ: central RFs small, peripheral ones large; XY shown as the contrast.
    ecc = {k: rf_size_eccentricity(S_runs[k], shape[k]) for k in res}
    rz = ecc['rz']
    holds = rz['spearman_rho'] is not None and rz['spearman_rho'] > 0 and rz['p_value'] < alpha
    out['rf_size_eccentricity'] = {
        'claim': 'ExpRZ: smaller RFs in the middle of the retina, bigger near the boundaries '
                 '(IV-C, Fig. 6)',
        'measure': 'effective RF area (sum w)^2 / sum w^2 against the distance of the RF '
                   'centroid from the retina centre, pooled over runs; Spearman rho '
                   '(one-sided, > 0), least-squares slope',
        'xy': ecc['xy'], 'rz': rz, 'holds': bool(holds),
        'sentence': (f"{'Holds' if holds else 'Does not hold'} at this size "
                     f"({out['size']['rz']}): under ExpRZ the RF area rises with the distance "
                     f"from the centre with Spearman rho {_fmt(rz['spearman_rho'], '.2f')} "
                     f"(p {_p(rz['p_value'])}, {rz['n_rfs']} RFs), slope "
                     f"{_fmt(rz['slope'], '.2f')} px of area per px of distance (with the "
                     f"pixels carrying 90% of the weight as the area: rho "
                     f"{_fmt(rz['mass_rho'], '.2f')}, p {_p(rz['mass_p'])}); ExpXY for "
                     f"contrast: rho {_fmt(ecc['xy']['spearman_rho'], '.2f')} "
                     f"(p {_p(ecc['xy']['p_value'])}).")}

    # XY: uniform RF sizes, i.e. a lower spread of areas than RZ.
    uni = rf_size_uniformity(S_runs['xy'], S_runs['rz'])
    cx, cz = uni['xy']['cv_mean'], uni['rz']['cv_mean']
    holds = bool(cx < cz and uni['p_value'] is not None and uni['p_value'] < alpha)
    why = ''
    if not holds and cx < cz and (uni['min_p'] is None or uni['min_p'] >= alpha):
        why = (f" The runs cannot show it: with {len(uni['xy']['cv_runs'])} and "
               f"{len(uni['rz']['cv_runs'])} runs the rank test's smallest p is "
               f"{_p(uni['min_p'])}.")
    out['rf_size_uniformity'] = {
        'claim': 'sensor organisation more uniform for translations than for rotations and '
                 'zooms (IV-C, Fig. 6)',
        'measure': 'coefficient of variation (sd / mean) of the effective RF areas per run, '
                   'ExpXY against ExpRZ; one-sided Mann-Whitney U over runs',
        **uni, 'holds': holds,
        'sentence': (f"{'Holds' if holds else 'Does not hold'} at this size: the RF areas' "
                     f'coefficient of variation is {_fmt(cx, ".2f")} under ExpXY against '
                     f'{_fmt(cz, ".2f")} under ExpRZ (mean over runs; p {_p(uni["p_value"])}).'
                     + why)}

    # RZ: each MF an angular range (zoom spread as the contrast).
    params = get_protocol('rz').action_params
    M_rz = [np.asarray(f['M']) for f in data['rz']]
    ang = mf_grouping(M_rz, params[:, 0], circular=True, n_shuffles=n_shuffles,
                      random_state=random_state)
    zoom = mf_grouping(M_rz, params[:, 1], n_shuffles=n_shuffles, random_state=random_state)
    holds = bool(ang['ratio'] is not None and ang['ratio'] < 1 and ang['p_value'] < alpha)
    out['mf_angular_grouping'] = {
        'claim': 'ExpRZ: the MFs organise so that each represents an angular range (IV-C, '
                 'Fig. 7)',
        'measure': 'per MF the loading-weighted circular sd of the rotation angles of the '
                   'actions; loading-weighted mean over MFs and runs, against the loadings '
                   'shuffled among the actions (permutation test); zoom sd likewise',
        'angle': ang, 'zoom': zoom, 'holds': holds,
        'sentence': (f"{'Holds' if holds else 'Does not hold'} at this size: the actions of "
                     f"an MF span {ang['spread']:.0f} deg of rotation (circular sd) against "
                     f"{ang['baseline_mean']:.0f} deg for shuffled loadings (ratio "
                     f"{_fmt(ang['ratio'], '.2f')}, p {_p(ang['p_value'])}, "
                     f"{ang['n_shuffles']} shuffles); their zooms: ratio "
                     f"{_fmt(zoom['ratio'], '.2f')} (p {_p(zoom['p_value'])}).")}

    # Both: the error is larger near the retina's boundary (and worse for NNet).
    border = {}
    for k in res:
        pp = res[k].get('per_pixel_rmse', {})
        border[k] = {name: border_error(pp[name], shape[k]) for name in ('SNet', 'NNet')
                     if name in pp}
        runs = [f['per_pixel_rmse'] for f in data[k] if f.get('per_pixel_rmse')]
        for name in border[k]:
            border[k][name]['ratio_runs'] = [border_error(r[name], shape[k])['ratio']
                                             for r in runs]
    holds = all(name in border[k] and border[k][name]['ratio'] > 1
                and border[k][name]['p_value'] < alpha
                for k in res for name in ('SNet', 'NNet'))
    bits = []
    for k in res:
        b = border[k]
        bits.append(f"{_NAME[k]} SNet {_fmt(b['SNet']['ratio'], '.2f')} "
                    f"(p {_p(b['SNet']['p_value'])}), NNet {_fmt(b['NNet']['ratio'], '.2f')} "
                    f"(p {_p(b['NNet']['p_value'])}), the ring's RMSE {b['NNet']['border']:.4f} "
                    f"for NNet against {b['SNet']['border']:.4f} for SNet"
                    if 'SNet' in b and 'NNet' in b else f'{_NAME[k]}: no per-pixel maps')
    out['border_error'] = {
        'claim': 'the prediction error is higher near the retina boundary, for SNet and NNet '
                 "(IV-B, Fig. 5; the paper adds that it is 'exacerbated in the NNet', shown "
                 "here by the ring's RMSE of each)",
        'measure': 'mean per-pixel test RMSE (mean over runs) on the 1-pixel outer ring over '
                   'the interior; one-sided Mann-Whitney U of ring against interior pixels',
        'xy': border['xy'], 'rz': border['rz'], 'holds': bool(holds),
        'sentence': (f"{'Holds' if holds else 'Does not hold'} at this size: border / "
                     'interior RMSE ' + '; '.join(bits) + '.')}
    return out


_CLAIM_KEYS = ('rf_size_eccentricity', 'rf_size_uniformity', 'mf_angular_grouping',
               'border_error')


def claim_sentences(claims):
    """One line per claim: its statement and the sentence of its verdict."""
    return [f"{claims[k]['claim']}: {claims[k]['sentence']}" for k in _CLAIM_KEYS if k in claims]


def claims_table(claims):
    """Return a :class:`~snet_ros.experiments.tables.Table` of the claims' main numbers."""
    rows = []
    e = claims['rf_size_eccentricity']
    for k in ('rz', 'xy'):
        rows.append([f'RF area vs eccentricity, {_NAME[k]}', 'Spearman rho / slope',
                     f"{_fmt(e[k]['spearman_rho'], '.2f')} / {_fmt(e[k]['slope'], '.2f')}",
                     '> 0', _p(e[k]['p_value']),
                     ('yes' if e['holds'] else 'no') if k == 'rz' else 'contrast'])
    u = claims['rf_size_uniformity']
    rows.append(['RF area CV, ExpXY vs ExpRZ', 'mean CV over runs',
                 f"{_fmt(u['xy']['cv_mean'], '.2f')} vs {_fmt(u['rz']['cv_mean'], '.2f')}",
                 'XY < RZ', _p(u['p_value']), 'yes' if u['holds'] else 'no'])
    m = claims['mf_angular_grouping']
    for key, label in (('angle', 'rotation'), ('zoom', 'zoom')):
        g = m[key]
        unit = ' deg' if key == 'angle' else ''
        rows.append([f'MF {label} spread, ExpRZ', 'observed vs shuffled',
                     f"{g['spread']:.3g}{unit} vs {g['baseline_mean']:.3g}{unit}",
                     'observed < shuffled', _p(g['p_value']),
                     ('yes' if m['holds'] else 'no') if key == 'angle' else 'contrast'])
    b = claims['border_error']
    for k in ('xy', 'rz'):
        for name in ('SNet', 'NNet'):
            if name in b[k]:
                rows.append([f'border / interior RMSE, {_NAME[k]} {name}', 'ratio',
                             _fmt(b[k][name]['ratio'], '.2f'), '> 1',
                             _p(b[k][name]['p_value']), 'yes' if b['holds'] else 'no'])
    size = '; '.join(f'{_NAME[k]}: {v}' for k, v in claims['size'].items())
    return Table('claims', "The paper's qualitative claims, as numbers",
                 ['statistic', 'measure', 'value', 'paper', 'p', 'holds'], rows,
                 note=f'Tests at level {claims["alpha"]:g}; sizes: {size}. "holds" is the '
                      'verdict of the claim the row belongs to.')


def main(argv=None):
    """``python -m snet_ros.experiments.claims``: the claims of stored results, printed.

    Either one ``results.json`` of ``snet-experiment report`` or the two ``--json`` files of
    ``snet-experiment compare --protocol xy`` and ``--protocol rz``.
    """
    import argparse
    import json
    parser = argparse.ArgumentParser(
        prog='python -m snet_ros.experiments.claims',
        description="The paper's qualitative claims measured on stored compare results.")
    parser.add_argument('results', nargs='+', metavar='JSON',
                        help="a report's results.json, or the xy and the rz compare JSON")
    parser.add_argument('--shuffles', type=int, default=999,
                        help='shuffles of the MF permutation test (default 999)')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--json', metavar='OUT', help='also write the claims as JSON')
    args = parser.parse_args(argv)
    from pathlib import Path
    loaded = [json.loads(Path(path).read_text(encoding='utf-8')) for path in args.results]
    if len(loaded) == 1 and 'compare_xy' in loaded[0]:
        res = {'xy': loaded[0]['compare_xy'], 'rz': loaded[0]['compare_rz']}
    else:
        res = {r.get('settings', {}).get('protocol'): r for r in loaded}
    if set(res) != {'xy', 'rz'} or len(loaded) > 2:
        parser.error('expected a report results.json or one xy and one rz compare JSON')
    out = compare_claims(res['xy'], res['rz'], n_shuffles=args.shuffles,
                         random_state=args.seed)
    print(claims_table(out).to_text())
    print()
    for line in claim_sentences(out):
        print(line)
    if args.json:
        path = Path(args.json)
        tmp = path.with_name(path.name + '.tmp')
        tmp.write_text(json.dumps(out, indent=1))
        tmp.replace(path)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
