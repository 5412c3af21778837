#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
# Upgrade requirements/constraints.txt on purpose: copy this working tree to a scratch folder,
# build its .venv with the newest versions setup.py and setup.sh allow (SNET_CONSTRAINTS=none),
# add the dev tools and the cluster extra, run the tests there and, only when they pass, rewrite
# the constraints file with exactly what that .venv holds. Review and commit the diff.
#   bash scripts/upgrade_constraints.sh                 # the full suite (what CI runs)
#   bash scripts/upgrade_constraints.sh test/core -q    # extra args go to scripts/test.sh
#   SNET_UPGRADE_DIR=/tmp/x                             # scratch folder (default: mktemp -d)
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPO_ROOT=$(pwd)
OUT="$REPO_ROOT/requirements/constraints.txt"
# Installed on top of what setup.sh installs, so that their pins are tested together.
EXTRAS=(ruff hypothesis 'dask[distributed]')

SCRATCH=${SNET_UPGRADE_DIR:-$(mktemp -d "${TMPDIR:-/tmp}/snet_upgrade.XXXXXX")}
CLONE="$SCRATCH/snet_ros"
if [ -e "$CLONE" ]; then
    echo "error: $CLONE already exists; pick an empty SNET_UPGRADE_DIR" >&2
    exit 1
fi
mkdir -p "$CLONE"
echo "[upgrade] copying the working tree (tracked and untracked, not ignored) to $CLONE"
git ls-files -z --cached --others --exclude-standard \
    | tar --null -T - -cf - | tar -xf - -C "$CLONE"
# The tests read ../shared/data next to the repo; give the copy the same neighbour.
if [ -d "$REPO_ROOT/../shared" ]; then
    ln -sfn "$(cd "$REPO_ROOT/../shared" && pwd)" "$SCRATCH/shared"
fi

cd "$CLONE"
export SNET_CONSTRAINTS=none  # test.sh re-runs setup.sh; the stamp must match this mode
SNET_FORCE_SETUP=1 bash scripts/setup.sh
echo "[upgrade] installing the newest ${EXTRAS[*]}"
.venv/bin/python -m pip --disable-pip-version-check install -q "${EXTRAS[@]}"

echo "[upgrade] running the tests with the newest versions"
if ! bash scripts/test.sh "$@"; then
    echo "error: tests fail with the newest versions; $OUT is unchanged (scratch: $SCRATCH)" >&2
    exit 1
fi

# Only distributions pip installed: the ROS wheels also ship egg-info folders without an
# INSTALLER file that pip never resolves, and snet_ros itself is the editable checkout.
tmp="$OUT.tmp.$$"
{
    sed -n '/^#/!q; p' "$OUT"
    .venv/bin/python - <<'PY'
from importlib import metadata

pins = {}
for dist in metadata.distributions():
    name = dist.metadata['Name']
    if (dist.read_text('INSTALLER') or '').strip() != 'pip' or name in ('snet_ros', 'snet-ros'):
        continue
    pins[name.lower()] = f'{name}=={dist.version}'
print('\n'.join(pins[key] for key in sorted(pins)))
PY
} > "$tmp"
mv "$tmp" "$OUT"
echo "[upgrade] rewrote $OUT (scratch: $SCRATCH); review with: git diff -- requirements/"
