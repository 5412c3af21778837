# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Print the forward-model table of docs/FORWARD_MODEL.md from replay output folders.

Usage::

    python bench/forward_model_table.py NAME=REPLAY_OUT_DIR [NAME=DIR ...]

Each folder is one ``replay`` run; its ``report.json`` gives every model's test RMSE (the
held-out time blocks, non-overlapping pairs only), the model replay wrote to ``model.npz``
(chosen by validation RMSE) and that model's ratio to identity ("nothing moves").
"""

import json
from pathlib import Path
import sys

COLUMNS = ('local', 'residual_9', 'residual_16', 'snet_9', 'snet_16', 'tanh_nnet',
           'linear_nnet', 'patch_mean', 'identity')


def row(name, folder):
    """One markdown table row for the replay output ``folder``."""
    report = json.loads((Path(folder) / 'report.json').read_text())
    models = report['models']
    chosen = report['model_file']['model']
    identity = models['identity']['test_rmse']
    cells = []
    for col in COLUMNS:
        value = models.get(col, {}).get('test_rmse')
        text = '-' if value is None else f'{value:.4f}'
        cells.append(f'**{text}**' if col == chosen else text)
    counts = (f"{report['n_triplets']} ({report['n_non_overlapping']}) / "
              f"{report['n_actions']}")
    ratio = models[chosen]['test_rmse'] / identity
    return f'| {name} | {counts} | {chosen} | {ratio:.3f} | ' + ' | '.join(cells) + ' |'


def main(argv=None):
    """Print the header and one row per ``NAME=DIR`` argument."""
    args = sys.argv[1:] if argv is None else argv
    print('| flight | triplets (non-overlapping) / actions | model.npz | ratio to identity | '
          + ' | '.join(COLUMNS) + ' |')
    print('|' + '---|' * (4 + len(COLUMNS)))
    for arg in args:
        name, _, folder = arg.partition('=')
        print(row(name, folder))
    return 0


if __name__ == '__main__':
    sys.exit(main())
