# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Fit forward-model variants on a replay output folder's split; print test / identity.

Usage::

    python bench/forward_model_variants.py REPLAY_OUT_DIR [--quick]

Reads ``triplets.npz``, ``split.npz`` and ``quantiser.npz`` that ``replay`` wrote, refits on
the same training set (early stopping / penalty on the same validation set) and prints each
variant's test RMSE over identity's: the residual SNet with movement fields per id
(``movement='free'``) or from the moves (``'motion'``), with 9 and 25 receptive fields, and
the local model with 1 or 3 bands and 3x3 or 5x5 filters. ``--quick`` fits two variants
only (for the smoke test).
"""

import argparse
from pathlib import Path
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from snet_ros.core.local import LocalResidual  # noqa: E402
from snet_ros.core.residual import ResidualSNet  # noqa: E402
from snet_ros.core.triplets import Triplets  # noqa: E402
from snet_ros.io.quantiser import MotionQuantiser  # noqa: E402

VARIANTS = (
    ('residual 9 RFs, free movement fields', ResidualSNet, {'movement': 'free'}),
    ('residual 9 RFs, movement fields from the moves', ResidualSNet, {}),
    ('residual 25 RFs, movement fields from the moves', ResidualSNet, {'n_sensors': 25}),
    ('local, 1 band, 5x5', LocalResidual, {'n_bands': 1}),
    ('local, 3 bands, 3x3', LocalResidual, {'radius': 1}),
    ('local, 3 bands, 5x5 (default)', LocalResidual, {}),
)


def main(argv=None):
    """Print one line per variant: name, test RMSE / identity's, fit seconds."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('folder', type=Path)
    parser.add_argument('--quick', action='store_true')
    opts = parser.parse_args(argv)
    triplets = Triplets.load(opts.folder / 'triplets.npz')
    split = np.load(opts.folder / 'split.npz')
    action_motion = MotionQuantiser.load(opts.folder / 'quantiser.npz').action_motions()
    train, val, test = (triplets.subset(split[k]) for k in ('train', 'val', 'test'))
    identity = float(np.sqrt(np.mean((test.I0 - test.I1) ** 2)))
    print(f'{opts.folder}: {len(train)} train / {len(val)} val / {len(test)} test triplets, '
          f'identity test RMSE {identity:.4f}')
    variants = (VARIANTS[1], VARIANTS[-1]) if opts.quick else VARIANTS
    for name, cls, params in variants:
        shared = {'n_actions': triplets.n_actions}
        if cls is LocalResidual:
            shared['retina_shape'] = triplets.retina_shape
        else:
            shared['max_iter'] = 5 if opts.quick else 100
        model = cls(**shared, **params)
        tic = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            model.fit(*train.as_fit_args(), validation=val.as_fit_args(),
                      action_motion=action_motion)
        ratio = model.rmse(*test.as_fit_args()) / identity
        print(f'  {name:50s} {ratio:.3f}x identity  ({time.perf_counter() - tic:.1f} s)',
              flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
