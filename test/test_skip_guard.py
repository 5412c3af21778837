# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""test/conftest.py's skip guard: skips are listed; with CI=true an unlisted skip fails the run."""

import os
from pathlib import Path
import subprocess
import sys

import pytest

CONFTEST = Path(__file__).resolve().parent / 'conftest.py'
TESTS = """
import pytest


def test_runs():
    pass


def test_needs_a_tool():
    pytest.skip('the tool is not installed')
"""


def _pytest(tmp_path, ci, allowed=None, tests=TESTS):
    conftest = CONFTEST.read_text()
    if allowed is not None:
        conftest = conftest.replace('CI_ALLOWED_SKIPS: dict[str, str] = {}',
                                    f'CI_ALLOWED_SKIPS: dict[str, str] = {allowed!r}')
        assert repr(allowed) in conftest
    (tmp_path / 'conftest.py').write_text(conftest)
    (tmp_path / 'test_some.py').write_text(tests)
    env = {k: v for k, v in os.environ.items() if k != 'CI'}
    if ci:
        env['CI'] = 'true'
    proc = subprocess.run(
        [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider', '--rootdir',
         str(tmp_path), '-c', os.devnull, str(tmp_path)], capture_output=True, text=True,
        env=env, cwd=tmp_path, timeout=120)
    return proc.returncode, proc.stdout + proc.stderr


def test_skips_are_listed_with_their_reasons_outside_ci(tmp_path):
    code, out = _pytest(tmp_path, ci=False)
    assert code == 0, out
    assert 'SKIPPED test_some.py::test_needs_a_tool: the tool is not installed' in out
    assert 'error: CI=true' not in out


def test_an_unlisted_skip_fails_the_run_in_ci(tmp_path):
    code, out = _pytest(tmp_path, ci=True)
    assert code == pytest.ExitCode.TESTS_FAILED, out
    assert 'SKIPPED test_some.py::test_needs_a_tool: the tool is not installed' in out
    assert 'error: CI=true and 1 skip(s) are not on CI_ALLOWED_SKIPS' in out


def test_a_listed_skip_passes_in_ci_with_its_explanation(tmp_path):
    allowed = {'test_some.py::test_needs_*': 'the tool has no Linux build'}
    code, out = _pytest(tmp_path, ci=True, allowed=allowed)
    assert code == 0, out
    assert '[allowed in CI: the tool has no Linux build]' in out


def test_a_module_skipped_at_collection_counts_too(tmp_path):
    tests = 'import pytest\n\npytest.importorskip("no_such_module_anywhere")\n'
    code, out = _pytest(tmp_path, ci=True, tests=tests)
    assert code != 0, out
    assert "SKIPPED test_some.py: could not import 'no_such_module_anywhere'" in out
