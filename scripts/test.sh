#!/usr/bin/env bash
# Run the test suite in the repo's .venv (created by scripts/setup.sh). Extra args go to pytest,
# e.g. `bash scripts/test.sh test/core -k rmse`. Exits with pytest's own code (5 = no tests ran).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh

# 2 cores shared by everything: one BLAS/OpenMP thread per process unless told otherwise.
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
export OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-1}
export MPLBACKEND=${MPLBACKEND:-Agg}
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE

rc=0
.venv/bin/python -m pytest test -q "$@" || rc=$?
if [ "$rc" = 5 ]; then
    echo "error: pytest collected no tests (exit code 5)" >&2
fi
exit "$rc"
