#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
# Set up .venv and run the main demo. Extra args are appended to the demo command.
set -euo pipefail

# The demo's main job: one console script of .venv/bin and its arguments. Change this line.
DEMO=(snet-demo --duration 60 --object)

cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh

source scripts/_env.sh

# The console script is installed as soon as setup.py names it; check its module exists too.
if ! .venv/bin/python - "${DEMO[0]}" <<'PY'
import sys
from importlib.metadata import entry_points

name = sys.argv[1]
found = entry_points(group='console_scripts', name=name)
if not found:
    sys.exit(f'demo: no console script {name!r} in .venv')
ep = next(iter(found))
try:
    ep.load()
except ImportError as err:
    sys.exit(f'demo: {name} ({ep.value}) is not available yet: {err}')
PY
then
    exit 1
fi

exec ".venv/bin/${DEMO[0]}" "${DEMO[@]:1}" "$@"
