#!/usr/bin/env bash
# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
# Create or refresh the repo's own virtualenv (.venv) with ROS 2 Jazzy wheels and snet_ros.
#
# Idempotent: a stamp in .venv records a hash of the packaging files and of this script; when
# it matches, nothing is reinstalled (a second run takes about a second).
#   SNET_PYTHON=/path/to/python3   interpreter to build .venv from (default: python3, >= 3.11)
#   SNET_WITH_BROWSER=1            also apt-install Debian chromium (done anyway when CI=true)
#   SNET_FORCE_SETUP=1             reinstall even when the stamp matches
#   SNET_CONSTRAINTS=none          resolve the newest allowed versions instead of the pinned ones
#                                  (only scripts/upgrade_constraints.sh should need this)
#
# Every install is pinned by requirements/constraints.txt (`pip install -c`), so a new release
# of a dependency cannot break a first run; that file says how to upgrade it on purpose.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPO_ROOT=$(pwd)
VENV="$REPO_ROOT/.venv"
STAMP="$VENV/.snet_setup_stamp"
PYTHON=${SNET_PYTHON:-python3}
CONSTRAINTS=${SNET_CONSTRAINTS:-$REPO_ROOT/requirements/constraints.txt}
if [ "$CONSTRAINTS" = none ]; then
    PIN_ARGS=()
elif [ -f "$CONSTRAINTS" ]; then
    PIN_ARGS=(-c "$CONSTRAINTS")
else
    echo "error: constraints file $CONSTRAINTS not found (SNET_CONSTRAINTS=none to resolve" \
        "unpinned)" >&2
    exit 1
fi

# Set by the ROS wheels' bootstrapper in any venv python; inherited from another venv it would
# stop .venv's python from setting its own LD_LIBRARY_PATH.
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE

ROS_PACKAGES=(
    'ros-jazzy-rclpy[fastrtps]'
    ros-jazzy-sensor-msgs
    ros-jazzy-nav-msgs
    ros-jazzy-geometry-msgs
    ros-jazzy-std-msgs
    ros-jazzy-std-srvs
    ros-jazzy-diagnostic-msgs
    colcon-common-extensions
    pytest
    ruff
    hypothesis
)

log() { echo "[setup] $*"; }

install_browser() {
    if command -v chromium >/dev/null 2>&1; then
        return 0
    fi
    local sudo=()
    if [ "$(id -u)" != 0 ]; then
        if command -v sudo >/dev/null 2>&1; then sudo=(sudo -n); else
            log "WARNING: chromium missing and not root: browser tests will skip"; return 0
        fi
    fi
    log "installing Debian chromium (browser tests)"
    if ! { "${sudo[@]}" apt-get update -qq \
            && DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq \
                --no-install-recommends chromium; } >/tmp/snet_ros_apt.log 2>&1; then
        log "WARNING: apt-get install chromium failed (see /tmp/snet_ros_apt.log):" \
            "browser tests will skip"
    fi
}

if [ "${SNET_WITH_BROWSER:-0}" = 1 ] || [ "${CI:-}" = true ]; then
    install_browser
fi

if ! command -v "$PYTHON" >/dev/null 2>&1; then
    echo "error: $PYTHON not found; install Python >= 3.11 or set SNET_PYTHON" >&2
    exit 1
fi
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
    echo "error: snet_ros needs Python >= 3.11, but $PYTHON is $("$PYTHON" -V 2>&1);" \
        "set SNET_PYTHON to a newer interpreter" >&2
    exit 1
fi

hash_inputs() {
    # Everything that decides what gets installed: packaging, this script, the pins.
    local files=(setup.py setup.cfg package.xml scripts/setup.sh)
    shopt -s nullglob
    files+=(requirements*.txt requirements/*.txt)
    shopt -u nullglob
    cat "${files[@]}" | sha256sum | cut -d' ' -f1
}
WANT="$(hash_inputs) $("$PYTHON" -V 2>&1) constraints=${SNET_CONSTRAINTS:-pinned}"

if [ -x "$VENV/bin/python" ] && [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$WANT" ] \
        && [ "${SNET_FORCE_SETUP:-0}" != 1 ]; then
    log ".venv is up to date"
    exit 0
fi

if [ ! -x "$VENV/bin/python" ]; then
    log "creating .venv with $("$PYTHON" -V 2>&1)"
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV"
fi
rm -f "$STAMP"
PIP_LOG="$VENV/pip.log"
: > "$PIP_LOG"
REPORTS="$VENV/.snet_pip_reports"
rm -rf "$REPORTS"
mkdir -p "$REPORTS"
pip_install() {
    # Full pip output goes to the log (the mirror config makes it very chatty); shown on failure.
    # Each call leaves a JSON report of what it installed, for the pin check below.
    local report
    report="$REPORTS/$(ls "$REPORTS" | wc -l).json"
    if ! "$VENV/bin/python" -m pip --disable-pip-version-check install "${PIN_ARGS[@]}" \
            --report "$report" "$@" >>"$PIP_LOG" 2>&1
    then
        tail -n 40 "$PIP_LOG" >&2
        echo "error: pip install $* failed (full log: $PIP_LOG)" >&2
        exit 1
    fi
}
log "installing pip and setuptools (${CONSTRAINTS##*/})"
pip_install --upgrade pip setuptools
log "installing ROS 2 Jazzy wheels, colcon and pytest"
pip_install "${ROS_PACKAGES[@]}"
log "installing snet_ros (editable, with its cluster extra: the Dask tests run against it)"
# The build's own setuptools is pinned too (pip >= 25.3 reads --build-constraint).
if [ "${#PIN_ARGS[@]}" -gt 0 ]; then
    pip_install --build-constraint "$CONSTRAINTS" -e '.[cluster]'
else
    pip_install -e '.[cluster]'
fi

if [ "${#PIN_ARGS[@]}" -gt 0 ]; then
    # A package missing from the pins would float to its newest release: refuse instead.
    if ! "$VENV/bin/python" - "$CONSTRAINTS" "$REPORTS"/*.json <<'PY'
import json
import re
import sys


def canon(name):
    return re.sub(r'[-_.]+', '-', name).lower()


pinned = set()
for line in open(sys.argv[1], encoding='utf-8'):
    line = line.split('#', 1)[0].strip()
    if '==' in line:
        pinned.add(canon(line.split('==', 1)[0]))
unpinned = set()
for path in sys.argv[2:]:
    with open(path, encoding='utf-8') as f:
        for item in json.load(f)['install']:
            meta = item['metadata']
            if canon(meta['name']) not in pinned | {'snet-ros'}:
                unpinned.add(f"{meta['name']}=={meta['version']}")
if unpinned:
    print('error: pip installed packages that ' + sys.argv[1] + ' does not pin: '
          + ', '.join(sorted(unpinned))
          + '; pin them there (bash scripts/upgrade_constraints.sh regenerates the file)',
          file=sys.stderr)
    sys.exit(1)
PY
    then
        exit 1
    fi
fi

# An editable install has no share/ files (PEP 660 makes only the code editable). Register the
# package in .venv's ament index with links into the checkout, so that with
# AMENT_PREFIX_PATH=$VENV get_package_share_directory('snet_ros') finds package.xml, config/ and
# launch/ of this working tree, as after `colcon build --symlink-install`.
mkdir -p "$VENV/share/ament_index/resource_index/packages" "$VENV/share/snet_ros"
: > "$VENV/share/ament_index/resource_index/packages/snet_ros"
for name in package.xml config launch; do
    ln -sfn "$REPO_ROOT/$name" "$VENV/share/snet_ros/$name"
done

echo "$WANT" > "$STAMP"
log "done: $VENV"
