# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Write the README's parameter tables from the nodes' ``PARAMS``, or check they are current.

Usage::

    python scripts/gen_params_doc.py           # rewrite the section between the markers
    python scripts/gen_params_doc.py --check   # exit 1 if README.md is out of date

The section lies between the ``BEGIN`` and ``END`` marker comments below; everything else in
README.md is left alone. ``test/test_readme_params.py`` runs the check in the suite.
"""

import argparse
import importlib
from pathlib import Path
import sys

REPO_ROOT = Path(__file__).resolve().parents[1]
README = REPO_ROOT / 'README.md'
BEGIN = '<!-- BEGIN GENERATED PARAMETERS: scripts/gen_params_doc.py writes this section -->'
END = '<!-- END GENERATED PARAMETERS -->'
# (node name, module): the order the README lists them in.
NODES = (('sim', 'snet_ros.nodes.sim_node'),
         ('collector', 'snet_ros.nodes.collector_node'),
         ('learner', 'snet_ros.nodes.learner_node'))


def render():
    """Return the generated section (markers included) from the nodes' ``PARAMS`` tables."""
    if str(REPO_ROOT) not in sys.path:
        sys.path.insert(0, str(REPO_ROOT))
    from snet_ros.nodes._params import describe

    parts = [BEGIN]
    for name, module in NODES:
        table = importlib.import_module(module).PARAMS
        parts += ['', f'### `{name}`', '', *describe(table)]
    parts += ['', END]
    return '\n'.join(parts)


def update(text):
    """Return ``text`` (a README) with its generated section replaced by :func:`render`."""
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        msg = f'README.md: expected one {BEGIN!r} line followed by one {END!r} line'
        raise ValueError(msg)
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + render() + tail


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', action='store_true',
                        help='exit 1 if README.md differs from the generated tables')
    parser.add_argument('--readme', type=Path, default=README, help='the file to write')
    args = parser.parse_args(argv)
    text = args.readme.read_text(encoding='utf-8')
    try:
        new = update(text)
    except ValueError as err:
        print(f'gen_params_doc: {err}', file=sys.stderr)
        return 2
    if args.check:
        if new != text:
            print(f"gen_params_doc: {args.readme} is out of date with the nodes' PARAMS; run "
                  'python scripts/gen_params_doc.py', file=sys.stderr)
            return 1
        return 0
    if new != text:
        args.readme.write_text(new, encoding='utf-8')
    return 0


if __name__ == '__main__':
    sys.exit(main())
