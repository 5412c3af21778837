#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
# Run the test suite in the repo's .venv (created by scripts/setup.sh). Extra args go to pytest,
# e.g. `bash scripts/test.sh test/core -k rmse`. Exits with pytest's own code (5 = no tests ran).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh

source scripts/_env.sh

# Default to the whole test/ tree unless a path or node id was given
# (`bash scripts/test.sh -k rmse` runs all of test/, `bash scripts/test.sh test/core` only that).
targets=(test)
for arg in "$@"; do
    case "$arg" in
        -*) ;;
        *) if [ -e "${arg%%::*}" ]; then targets=(); break; fi ;;
    esac
done

rc=0
.venv/bin/python -m pytest "${targets[@]}" -q "$@" || rc=$?
if [ "$rc" = 5 ]; then
    echo "error: pytest collected no tests (exit code 5)" >&2
fi
exit "$rc"
