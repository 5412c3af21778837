# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Lint in the suite, the ROS way: ament_flake8 and ament_pep257 rules, run by ruff.

``ruff.toml`` holds the rules (the ament linters' defaults); ruff is one wheel where flake8 needs
eight plugins, and ``scripts/setup.sh`` installs it.
"""

from pathlib import Path
import shutil
import subprocess
import sys

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG = REPO_ROOT / 'ruff.toml'
# Everything that ships or runs: the package, its tests, benchmarks, scripts and launch files.
TARGETS = ('snet_ros', 'test', 'bench', 'scripts', 'launch', 'setup.py')


def _ruff():
    """Return the command that runs ruff: the interpreter's own module, else one on PATH."""
    probe = subprocess.run([sys.executable, '-m', 'ruff', '--version'], capture_output=True)
    if probe.returncode == 0:
        return [sys.executable, '-m', 'ruff']
    found = shutil.which('ruff')
    if found:
        return [found]
    pytest.fail(f'ruff is not installed for {sys.executable} (scripts/setup.sh installs it; '
                'or: python -m pip install ruff)')


def _check(*paths, cwd=REPO_ROOT):
    cmd = [*_ruff(), 'check', '--config', str(CONFIG), '--no-cache', '--output-format',
           'concise', *map(str, paths)]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=120)


def test_lint_targets_exist():
    # A renamed folder must not silently drop out of the lint.
    missing = [name for name in TARGETS if not (REPO_ROOT / name).exists()]
    assert not missing, f'lint targets not found in {REPO_ROOT}: {missing}'


def test_ruff_finds_no_ament_flake8_or_pep257_violations():
    proc = _check(*TARGETS)
    assert proc.returncode == 0, (
        f'ruff (rules of {CONFIG.name}) reported findings; fix them or, where a rule does not '
        f'fit, add a per-line "# noqa: CODE" with the reason:\n{proc.stdout}{proc.stderr}')


def test_the_config_catches_double_quotes_and_a_descriptive_docstring(tmp_path):
    # The check above can only fail if the config is in force: a file breaking two of its
    # rules (flake8-quotes, pep257's D401) must be reported.
    bad = tmp_path / 'bad.py'
    bad.write_text('def f():\n    """The answer."""\n    return "x"\n')
    proc = _check(bad, cwd=tmp_path)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert 'Q000' in proc.stdout and 'D401' in proc.stdout, proc.stdout
