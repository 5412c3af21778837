# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The README's parameter tables are the nodes' ``PARAMS``, as scripts/gen_params_doc.py writes."""

import importlib.util
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def _load_generator():
    path = REPO_ROOT / 'scripts' / 'gen_params_doc.py'
    spec = importlib.util.spec_from_file_location('gen_params_doc', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


gen = _load_generator()


def test_readme_parameter_section_matches_the_nodes_params():
    text = (REPO_ROOT / 'README.md').read_text(encoding='utf-8')
    assert gen.update(text) == text, (
        "README.md parameters are out of date with the nodes' PARAMS; run "
        'python scripts/gen_params_doc.py')


def test_every_declared_parameter_has_a_row_with_its_default():
    section = gen.render()
    from snet_ros.nodes import collector_node, learner_node, sim_node
    for module in (sim_node, collector_node, learner_node):
        for param in module.PARAMS:
            assert f'| `{param.name}` |' in section, f'{module.__name__}: {param.name} missing'
    # One row per parameter: the tables hold nothing else.
    rows = [line for line in section.splitlines() if line.startswith('| `')]
    assert len(rows) == sum(len(m.PARAMS) for m in (sim_node, collector_node, learner_node))


def test_a_stale_table_is_detected_and_rewritten(tmp_path):
    text = (REPO_ROOT / 'README.md').read_text(encoding='utf-8')
    stale = text.replace('| `buffer_size` |', '| `buffer_size_old` |', 1)
    assert stale != text
    readme = tmp_path / 'README.md'
    readme.write_text(stale, encoding='utf-8')
    assert gen.main(['--check', '--readme', str(readme)]) == 1
    assert gen.main(['--readme', str(readme)]) == 0
    assert readme.read_text(encoding='utf-8') == text
    assert gen.main(['--check', '--readme', str(readme)]) == 0


def test_text_outside_the_markers_is_kept():
    text = f'intro\n{gen.BEGIN}\nold rows\n{gen.END}\noutro\n'
    new = gen.update(text)
    assert new.startswith(f'intro\n{gen.BEGIN}\n') and new.endswith(f'{gen.END}\noutro\n')
    assert 'old rows' not in new


def test_missing_or_doubled_markers_are_an_error():
    with pytest.raises(ValueError, match='expected one'):
        gen.update('no markers here')
    with pytest.raises(ValueError, match='expected one'):
        gen.update(f'{gen.BEGIN}\n{gen.END}\n{gen.BEGIN}\n{gen.END}\n')
