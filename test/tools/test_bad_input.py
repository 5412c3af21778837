# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Issue 15's bad-input findings 2-10: each exits 2 with one line and loses nothing."""

import json
import os
from pathlib import Path
import shutil
import stat
import subprocess
import sys
import zlib

import cv2
import numpy as np
import pytest

from snet_ros.tools import experiment, inspect_model, replay

REPO = Path(__file__).resolve().parents[2]
SAMPLE_BAG = REPO / 'bags' / 'ardrone_sim.bag'
SAMPLE_MCAP = REPO / 'bags' / 'sim_flight_mcap'
FAST = ['--sensors', '9', '--max-iter', '5', '--no-baselines', '--quiet']


def run_replay(argv, capsys):
    code = replay.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err, prog, *patterns):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f'{prog}: error: '), lines[0]
    for pattern in patterns:
        assert pattern in lines[0], lines[0]


def assert_nothing_left(folder, names):
    """Only ``names`` (what the test put there) remain in ``folder``."""
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)


@pytest.fixture
def csv_log(tmp_path):
    """Write 40 small PNGs (10 Hz); return a writer of their CSV log taking row overrides."""
    rng = np.random.default_rng(0)
    for k in range(40):
        cv2.imwrite(str(tmp_path / f'f{k:02d}.png'),
                    (rng.uniform(size=(24, 32)) * 255).astype(np.uint8))

    def write(rows=None, prefix=''):
        lines = ['t,image,x,y,z,yaw']
        for k in range(40):
            values = {'t': f'{0.1 * k:.3f}', 'image': f'f{k:02d}.png', 'x': f'{0.02 * k:.3f}',
                      'y': '0', 'z': '1', 'yaw': '0'}
            values.update((rows or {}).get(k, {}))
            lines.append(','.join(values[c] for c in ('t', 'image', 'x', 'y', 'z', 'yaw')))
        path = tmp_path / 'log.csv'
        path.write_text(prefix + '\n'.join(lines) + '\n', encoding='utf-8')
        return path
    return write


# -- 2. exit 0 and no model ---------------------------------------------------------------------

@pytest.mark.parametrize('argv, patterns', [
    (['--retina', '2'], ['--sensors', '4']),
    (['--retina', '1'], ['--sensors', '1']),
    (['--sensors', '1000'], ['--sensors', '225']),
])
def test_replay_refuses_sensor_counts_the_retina_cannot_hold(argv, patterns, tmp_path, capsys):
    code, _, err = run_replay([SAMPLE_BAG, '--out', tmp_path / 'o', '--quiet', *argv], capsys)
    assert_one_line_error(code, err, 'replay', *patterns)
    assert_nothing_left(tmp_path, [])


def test_replay_without_any_fitted_snet_is_an_error(tmp_path, capsys, monkeypatch):
    from snet_ros.core.model import SNet

    def failing_fit(self, *args, **kwargs):
        raise ValueError('SNet.fit: forced failure')
    monkeypatch.setattr(SNet, 'fit', failing_fit)
    code, _, err = run_replay([SAMPLE_BAG, '--out', tmp_path / 'o', '--forms', 'paper', *FAST],
                              capsys)
    assert_one_line_error(code, err, 'replay', 'no SNet could be fitted', 'forced failure')
    assert_nothing_left(tmp_path, [])


# -- 4. exit 1 instead of 2 ----------------------------------------------------------------------

@pytest.mark.parametrize('argv, pattern', [
    (['--dt', '1e300'], '--dt'),
    (['--val-fraction', '2'], '--val-fraction'),
    (['--val-fraction', '-1'], '--val-fraction'),
    (['--val-fraction', 'nan'], '--val-fraction'),
    (['--test-fraction', '1'], '--test-fraction'),
    (['--val-fraction', '0.5', '--test-fraction', '0.5'], '--test-fraction'),
    (['--rate-hz', '1e-300'], '--rate-hz'),
    (['--seed', '-1'], '--seed'),
    (['--retina', '1000'], '4096'),
    (['--retina', '10', '1000'], '4096'),
    (['--motors', '1000'], '--motors'),
    (['--bins', '1000'], '--bins'),
    (['--hidden', '100000'], '--hidden'),
    (['--blocks', '100000'], '--blocks'),
])
def test_replay_refuses_out_of_range_options_naming_the_limit(argv, pattern, tmp_path, capsys):
    code, _, err = run_replay([SAMPLE_BAG, '--out', tmp_path / 'o', '--quiet', *argv], capsys)
    assert_one_line_error(code, err, 'replay', pattern)
    assert_nothing_left(tmp_path, [])


def test_csv_time_of_1e300_is_bad_input(csv_log, tmp_path, capsys):
    path = csv_log({5: {'t': '1e300'}})
    code, _, err = run_replay([path, '--out', tmp_path / 'o', *FAST], capsys)
    assert_one_line_error(code, err, 'replay', 'log.csv', 'row 7', 't')
    assert not (tmp_path / 'o').exists()


@pytest.mark.parametrize('value', ['1e308', '-1e308'])
def test_csv_pose_of_1e308_is_bad_input(value, csv_log, tmp_path, capsys):
    path = csv_log({5: {'x': value}})
    code, _, err = run_replay([path, '--out', tmp_path / 'o', *FAST], capsys)
    assert_one_line_error(code, err, 'replay', 'log.csv', 'row 7', 'x')


def test_pose_folder_pose_of_1e308_is_bad_input(tmp_path, capsys):
    folder = tmp_path / 'seq'
    (folder / 'image_left').mkdir(parents=True)
    rng = np.random.default_rng(0)
    lines = []
    for k in range(20):
        cv2.imwrite(str(folder / 'image_left' / f'{k:06d}.png'),
                    (rng.uniform(size=(24, 32)) * 255).astype(np.uint8))
        lines.append(f'{1e308 if k == 3 else 0.1 * k} 0 0 0 0 0 1')
    (folder / 'pose_left.txt').write_text('\n'.join(lines) + '\n')
    code, _, err = run_replay([folder, '--out', tmp_path / 'o', '--rate-hz', '2', *FAST],
                              capsys)
    assert_one_line_error(code, err, 'replay', 'pose_left.txt', 'line 4')


def test_float_tiff_frame_holding_nan_is_bad_input(csv_log, tmp_path, capsys):
    frame = np.full((24, 32), 0.5, dtype=np.float32)
    frame[3, 4] = np.nan
    assert cv2.imwrite(str(tmp_path / 'nan.tiff'), frame)
    path = csv_log({6: {'image': 'nan.tiff'}})
    code, _, err = run_replay([path, '--out', tmp_path / 'o', *FAST], capsys)
    assert_one_line_error(code, err, 'replay', 'nan.tiff', 'NaN')


def test_mcap_with_a_flipped_byte_at_offset_100_is_bad_input(tmp_path, capsys):
    bag = tmp_path / 'm'
    shutil.copytree(SAMPLE_MCAP, bag)
    mcap = next(bag.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    data[100] = 0xFF
    mcap.write_bytes(bytes(data))
    code, _, err = run_replay([bag, '--out', tmp_path / 'o', *FAST], capsys)
    assert_one_line_error(code, err, 'replay', 'm')
    assert not (tmp_path / 'o').exists()


def test_unwritable_out_is_refused_before_the_fit(tmp_path, capsys, monkeypatch):
    # /proc takes no new files, not even from root (for whom a chmod 0500 folder is writable).
    import snet_ros.tools.replay as mod
    monkeypatch.setattr(mod, 'load_triplets', lambda *a, **k: pytest.fail('work started'))
    code, _, err = run_replay([SAMPLE_BAG, '--out', '/proc/snet_ros_test/o', *FAST], capsys)
    assert_one_line_error(code, err, 'replay', 'not writable', '/proc')


def test_out_under_a_file_is_refused_before_the_fit(tmp_path, capsys, monkeypatch):
    import snet_ros.tools.replay as mod
    (tmp_path / 'afile').write_text('x')
    monkeypatch.setattr(mod, 'load_triplets', lambda *a, **k: pytest.fail('work started'))
    code, _, err = run_replay([SAMPLE_BAG, '--out', tmp_path / 'afile' / 'o', *FAST], capsys)
    assert_one_line_error(code, err, 'replay', 'afile', 'not a folder')
    assert (tmp_path / 'afile').read_text() == 'x'


def test_a_write_failure_after_the_fit_is_bad_output_not_an_internal_error(tmp_path, capsys,
                                                                         monkeypatch):
    import snet_ros.tools.replay as mod

    def no_space(*args, **kwargs):
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(mod, '_write_outputs', no_space)
    code, _, err = run_replay([SAMPLE_BAG, '--out', tmp_path / 'o', *FAST], capsys)
    assert_one_line_error(code, err, 'replay', 'No space left on device', str(tmp_path / 'o'))
    assert_nothing_left(tmp_path, [])


# -- 5. size limits (the pixel budget itself is tested in test/io/test_image_limits.py) --------

def big_png(width, height):
    """Return a valid 8-bit gray PNG of ``width x height`` zeros, built row by row."""
    def chunk(kind, payload):
        return (len(payload).to_bytes(4, 'big') + kind + payload
                + zlib.crc32(kind + payload).to_bytes(4, 'big'))
    comp = zlib.compressobj(9)
    row = bytes(width + 1)
    idat = b''.join(comp.compress(row) for _ in range(height)) + comp.flush()
    ihdr = width.to_bytes(4, 'big') + height.to_bytes(4, 'big') + bytes([8, 0, 0, 0, 0])
    return b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', ihdr) + chunk(b'IDAT', idat) + chunk(b'IEND',
                                                                                      b'')


def test_huge_png_frame_is_refused_from_its_header(csv_log, tmp_path, capsys):
    (tmp_path / 'huge.png').write_bytes(big_png(10000, 10000))
    path = csv_log({4: {'image': 'huge.png'}})
    code, _, err = run_replay([path, '--out', tmp_path / 'o', *FAST], capsys)
    assert_one_line_error(code, err, 'replay', 'huge.png', '10000x10000', 'pixel')


def test_huge_png_environment_is_refused_from_its_header(tmp_path, capsys):
    (tmp_path / 'huge.png').write_bytes(big_png(10000, 10000))
    rc = experiment.main(['compare', '--quick', '--environment', str(tmp_path / 'huge.png')])
    assert_one_line_error(rc, capsys.readouterr().err, 'snet-experiment compare', 'huge.png',
                          'pixel')


# -- 3. a finished experiment is never lost to a bad --json ------------------------------------

@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if the experiment itself starts."""
    from snet_ros.experiments import compare
    monkeypatch.setattr(compare, 'run_compare', lambda *a, **k: pytest.fail('work started'))


def test_json_that_is_a_folder_is_refused_before_the_work(tmp_path, capsys, no_work):
    (tmp_path / 'J').mkdir()
    rc = experiment.main(['compare', '--quick', '--json', str(tmp_path / 'J')])
    assert_one_line_error(rc, capsys.readouterr().err, 'snet-experiment compare', 'J',
                          'folder')
    assert_nothing_left(tmp_path, ['J'])


def test_json_below_a_file_is_refused_before_the_work(tmp_path, capsys, no_work):
    (tmp_path / 'f').write_text('keep')
    rc = experiment.main(['compare', '--quick', '--json', str(tmp_path / 'f' / 'r.json')])
    assert_one_line_error(rc, capsys.readouterr().err, 'snet-experiment compare', 'f')
    assert_nothing_left(tmp_path, ['f'])


def test_a_json_write_failing_after_the_run_keeps_the_results(tmp_path, capsys, monkeypatch):
    from snet_ros.experiments import compare
    target = tmp_path / 'sub' / 'r.json'

    def fake_run(*args, **kwargs):
        shutil.rmtree(tmp_path / 'sub')  # the folder vanishes while the experiment runs
        (tmp_path / 'sub').write_text('now a file')
        return {'summary': {'snet_beat_both': 1, 'runs': 1, 'rfs_contiguous': 1},
                'models': {}, 'settings': {}}
    monkeypatch.setattr(compare, 'run_compare', fake_run)
    monkeypatch.setattr(experiment, '_print_tables', lambda result: None)
    (tmp_path / 'sub').mkdir()
    rc = experiment.main(['compare', '--quick', '--json', str(target)])
    err = capsys.readouterr().err
    assert_one_line_error(rc, err, 'snet-experiment compare', 'r.json', 'results kept in')
    kept = Path(err.split('results kept in ')[1].split()[0])
    try:
        assert json.loads(kept.read_text())['summary']['runs'] == 1
    finally:
        kept.unlink()
    assert not list(tmp_path.glob('sub*.tmp')) and not list(tmp_path.glob('**/*.tmp'))


# -- 8. options that fell back to the defaults silently -----------------------------------------

@pytest.mark.parametrize('argv, pattern', [
    (['compare', '--runs', '0'], '--runs'),
    (['compare', '--n-per-action', '0'], '--n-per-action'),
    (['compare', '--runs', '-3'], '--runs'),
    (['compare', '--runs', '100000'], '--runs'),
    (['size', '--sizes', '0'], '--sizes'),
    (['drone', '--sizes', '100000'], '--sizes'),
    (['compare', '--seed', '-1'], '--seed'),
])
def test_experiment_refuses_zero_and_out_of_range_counts(argv, pattern, capsys, no_work):
    rc = experiment.main(argv + ['--quick'])
    assert_one_line_error(rc, capsys.readouterr().err, f'snet-experiment {argv[0]}', pattern)


def test_inf_pixel_in_an_environment_image_is_bad_input(tmp_path, capsys):
    env = np.random.default_rng(0).uniform(size=(64, 64)).astype(np.float32)
    env[10, 10] = np.inf
    assert cv2.imwrite(str(tmp_path / 'env.tiff'), env)
    rc = experiment.main(['compare', '--quick', '--environment', str(tmp_path / 'env.tiff')])
    assert_one_line_error(rc, capsys.readouterr().err, 'snet-experiment compare', 'env.tiff',
                          'inf')


# -- 9. one line on error ------------------------------------------------------------------------

@pytest.mark.parametrize('module, argv, prog', [
    ('snet_ros.tools.replay', ['x.bag', '--bogus'], 'replay'),
    ('snet_ros.tools.replay', ['x.bag', '--dt', 'abc'], 'replay'),
    ('snet_ros.tools.experiment', ['compare', '--runs', 'x'], 'snet-experiment compare'),
    ('snet_ros.tools.experiment', ['nope'], 'snet-experiment'),
    ('snet_ros.tools.inspect_model', ['m.npz'], 'snet-inspect'),
])
def test_argparse_errors_are_one_line_with_exit_2(module, argv, prog, tmp_path):
    proc = subprocess.run([sys.executable, '-m', module, *argv], capture_output=True,
                          text=True, cwd=tmp_path, timeout=120,
                          env={**os.environ, 'PYTHONPATH': str(REPO)})
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f'{prog}: error: '), proc.stderr
    assert '--help' in lines[0]


def test_progress_lines_do_not_come_before_an_error(csv_log, tmp_path):
    """Without --quiet, a run failing at frame 30 still prints one line (stderr is a pipe)."""
    (tmp_path / 'garbage.png').write_bytes(b'not a png at all')
    path = csv_log({30: {'image': 'garbage.png'}})
    proc = subprocess.run([sys.executable, '-m', 'snet_ros.tools.replay', str(path), '--out',
                           str(tmp_path / 'o'), '--max-iter', '3'],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300,
                          env={**os.environ, 'PYTHONPATH': str(REPO)})
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert 'garbage.png' in proc.stderr


def test_progress_lines_follow_a_successful_run_on_a_pipe(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'snet_ros.tools.replay', str(SAMPLE_BAG),
                           '--out', str(tmp_path / 'o'), '--sensors', '9', '--max-iter', '3',
                           '--no-baselines'], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300, env={**os.environ, 'PYTHONPATH': str(REPO)})
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) > 3 and all(line.startswith('[replay ') for line in lines)
    assert 'wrote' in lines[-1]


def test_corrupt_png_frame_is_one_line_without_a_libpng_line(csv_log, tmp_path, capfd):
    ok, buf = cv2.imencode('.png', (np.random.default_rng(1).uniform(size=(24, 32)) * 255)
                           .astype(np.uint8))
    data = bytearray(buf.tobytes())
    data[60] ^= 0xFF
    (tmp_path / 'bad.png').write_bytes(bytes(data))
    path = csv_log({7: {'image': 'bad.png'}})
    code = replay.main([str(path), '--out', str(tmp_path / 'o'), *FAST])
    err = capfd.readouterr().err
    assert_one_line_error(code, err, 'replay', 'bad.png')
    assert 'libpng' not in err.split('replay: error:')[0]


def test_corrupt_jpeg_frame_is_refused_not_used(csv_log, tmp_path, capfd):
    ok, buf = cv2.imencode('.jpg', (np.random.default_rng(1).uniform(size=(24, 32)) * 255)
                           .astype(np.uint8))
    data = bytearray(buf.tobytes())
    mid = len(data) // 2
    data[mid:mid + 20] = bytes(20)
    (tmp_path / 'bad.jpg').write_bytes(bytes(data))
    path = csv_log({7: {'image': 'bad.jpg'}})
    code = replay.main([str(path), '--out', str(tmp_path / 'o'), *FAST])
    err = capfd.readouterr().err
    assert_one_line_error(code, err, 'replay', 'bad.jpg', 'Corrupt JPEG data')


# -- 6, 7. snet-inspect on malformed model files, atomic output ---------------------------------

@pytest.fixture(scope='module')
def model_file(tmp_path_factory):
    from snet_ros.core.model import SNet
    rng = np.random.default_rng(0)
    I0 = rng.uniform(size=(40, 25))
    I1 = np.roll(I0, 1, axis=1)
    with pytest.warns(Warning):
        model = SNet(4, 3, n_actions=4, max_iter=3).fit(I0, I1, np.arange(40) % 4)
    path = tmp_path_factory.mktemp('model') / 'model.npz'
    model.save(path)
    return path


def rewrite(src, dst, meta_fn=None, arrays_fn=None):
    arrays = dict(np.load(src))
    meta = json.loads(arrays.pop('__meta__').tobytes())
    meta = meta_fn(meta) if meta_fn else meta
    arrays = arrays_fn(arrays) if arrays_fn else arrays
    arrays['__meta__'] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(dst, **arrays)
    return dst


def _set(d, path, value):
    d = json.loads(json.dumps(d))
    node = d
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


MALFORMED = {
    'meta_list': dict(meta_fn=lambda m: [1, 2]),
    'meta_string': dict(meta_fn=lambda m: 'model'),
    'no_config': dict(meta_fn=lambda m: _set(m, ['config'], KeyError)),
    'config_list': dict(meta_fn=lambda m: _set(m, ['config'], [4, 3])),
    'config_bad_value': dict(meta_fn=lambda m: _set(m, ['config', 'n_sensors'], 'x')),
    'config_unknown_key': dict(meta_fn=lambda m: _set(m, ['config', 'colour'], 'red')),
    'extra_int': dict(meta_fn=lambda m: _set(m, ['extra'], 5)),
    'n_pixels_string': dict(meta_fn=lambda m: _set(m, ['extra', 'n_pixels'], 'many')),
    'history_non_dicts': dict(meta_fn=lambda m: _set(m, ['extra', 'history'], [1, 'a'])),
    'history_dict': dict(meta_fn=lambda m: _set(m, ['extra', 'history'], {'a': 1})),
    'user_list': dict(meta_fn=lambda m: _set(m, ['extra', 'user'], [1])),
    'n_iter_string': dict(meta_fn=lambda m: _set(m, ['extra', 'n_iter'], 'ten')),
    'S_strings': dict(arrays_fn=lambda a: {**a, 'S': a['S'].astype(str)}),
    'S_complex': dict(arrays_fn=lambda a: {**a, 'S': a['S'].astype(complex)}),
    'S_structured': dict(arrays_fn=lambda a: {**a, 'S': np.zeros(a['S'].shape,
                                                                  dtype=[('a', 'f8')])}),
    'no_S': dict(arrays_fn=lambda a: {k: v for k, v in a.items() if k != 'S'}),
}


@pytest.mark.parametrize('name', sorted(MALFORMED))
def test_every_malformed_model_file_is_a_model_file_error_naming_it(name, model_file,
                                                                    tmp_path):
    from snet_ros.core.errors import ModelFileError
    from snet_ros.core.model import SNet
    from snet_ros.core.online import OnlineSNet
    path = rewrite(model_file, tmp_path / f'{name}.npz', **MALFORMED[name])
    for load in (SNet.load, OnlineSNet.load, inspect_model.load_any_model):
        with pytest.raises(ModelFileError, match=f'{name}.npz'):
            load(path)


@pytest.mark.parametrize('name', sorted(MALFORMED))
def test_inspect_of_a_malformed_model_is_one_line_and_leaves_nothing(name, model_file,
                                                                     tmp_path, capsys):
    path = rewrite(model_file, tmp_path / f'{name}.npz', **MALFORMED[name])
    rc = inspect_model.main([str(path), '--out', str(tmp_path / 'out')])
    assert_one_line_error(rc, capsys.readouterr().err, 'snet-inspect', f'{name}.npz')
    assert_nothing_left(tmp_path, [f'{name}.npz'])


def test_inspect_with_out_of_range_actions_leaves_no_folder(model_file, tmp_path, capsys):
    rc = inspect_model.main([str(model_file), '--out', str(tmp_path / 'out'), '--actions',
                             '5000'])
    assert_one_line_error(rc, capsys.readouterr().err, 'snet-inspect', '5000')
    assert_nothing_left(tmp_path, [])


def test_inspect_drawing_errors_name_the_file(model_file, tmp_path, capsys, monkeypatch):
    from snet_ros.viz import figures

    def bad_map(*args, **kwargs):
        raise ValueError('rf_map (S): forced')
    monkeypatch.setattr(figures, 'rf_map_figure', bad_map)
    rc = inspect_model.main([str(model_file), '--out', str(tmp_path / 'out')])
    assert_one_line_error(rc, capsys.readouterr().err, 'snet-inspect', str(model_file),
                          'rf_map (S): forced')
    assert_nothing_left(tmp_path, [])


def test_inspect_refuses_a_non_empty_folder_it_did_not_write(model_file, tmp_path, capsys):
    (tmp_path / 'out').mkdir()
    (tmp_path / 'out' / 'index.html').write_text('mine')
    rc = inspect_model.main([str(model_file), '--out', str(tmp_path / 'out')])
    assert_one_line_error(rc, capsys.readouterr().err, 'snet-inspect', 'out')
    assert (tmp_path / 'out' / 'index.html').read_text() == 'mine'


def test_inspect_replaces_its_own_earlier_output(model_file, tmp_path, capsys):
    out = tmp_path / 'out'
    assert inspect_model.main([str(model_file), '--out', str(out), '--actions', '1']) == 0
    assert (out / 'flow_action1.png').is_file()
    assert inspect_model.main([str(model_file), '--out', str(out), '--actions', '2']) == 0
    assert (out / 'flow_action2.png').is_file() and not (out / 'flow_action1.png').exists()
    assert_nothing_left(tmp_path, ['out'])


# -- 10. minor -----------------------------------------------------------------------------------

def test_csv_starting_with_a_utf8_bom_is_read(csv_log, tmp_path, capsys):
    path = csv_log(prefix='\ufeff')
    code, _, err = run_replay([path, '--out', tmp_path / 'o', *FAST], capsys)
    assert code == 0, err


def test_truncated_model_is_reported_as_truncated_not_as_its_embedded_quantiser(tmp_path,
                                                                                capsys):
    out = tmp_path / 'o'
    assert replay.main([str(SAMPLE_BAG), '--out', str(out), *FAST]) == 0
    data = (out / 'model.npz').read_bytes()
    from snet_ros.core.errors import ModelFileError
    seen = set()
    for cut in range(1, len(data), max(1, len(data) // 97)):
        (tmp_path / 'cut.npz').write_bytes(data[:cut])
        with pytest.raises(ModelFileError, match='cut.npz') as info:
            replay.load_replay_model(tmp_path / 'cut.npz')
        assert 'MotionQuantiser' not in str(info.value)
        seen.add(str(info.value).split('(')[0])
    assert any('truncated' in s or 'not a readable' in s for s in seen)


def test_replay_output_follows_the_umask(tmp_path, capsys):
    old = os.umask(0o022)
    try:
        assert replay.main([str(SAMPLE_BAG), '--out', str(tmp_path / 'o'), *FAST]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / 'o').stat().st_mode) == 0o755
    for p in (tmp_path / 'o').iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p


def test_atomic_writes_follow_the_umask(tmp_path):
    from snet_ros.core.persistence import write_bytes_atomic
    old = os.umask(0o027)
    try:
        write_bytes_atomic(tmp_path / 'f.bin', b'x')
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / 'f.bin').stat().st_mode) == 0o640


class _Terminal:
    def __init__(self):
        self.text = ''

    def isatty(self):
        return True

    def write(self, text):
        self.text += text

    def flush(self):
        pass


def test_progress_on_a_terminal_is_one_status_line_cleared_by_an_error():
    from snet_ros.tools._cli import ProgressLog
    term = _Terminal()
    log = ProgressLog(stream=term)
    log('reading')
    log('fitting')
    log.fail()
    term.write('replay: error: x\n')
    # what a terminal shows: each \r\x1b[K erases the line it returns to
    shown = term.text.split('\r\x1b[K')[-1]
    assert shown == 'replay: error: x\n' and '\n' not in term.text[:-1]


def test_progress_on_a_terminal_keeps_the_last_status_line_on_success():
    from snet_ros.tools._cli import ProgressLog
    term = _Terminal()
    log = ProgressLog(stream=term)
    log('reading')
    log('wrote o')
    log.done()
    assert term.text.split('\r\x1b[K')[-1] == 'wrote o\n'


class _Pipe(_Terminal):
    def isatty(self):
        return False


class _Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_progress_on_a_pipe_is_dropped_by_a_quick_error():
    from snet_ros.tools._cli import ProgressLog
    pipe, clock = _Pipe(), _Clock()
    log = ProgressLog(stream=pipe, hold_s=10.0, clock=clock)
    log('reading')
    clock.now += 9.0
    log('checking')
    log.fail()
    pipe.write('replay: error: x\n')
    assert pipe.text == 'replay: error: x\n'


def test_progress_on_a_pipe_streams_once_the_run_outlasts_the_hold():
    # a report of hours in CI or under nohup must show its progress while it runs
    from snet_ros.tools._cli import ProgressLog
    pipe, clock = _Pipe(), _Clock()
    log = ProgressLog(stream=pipe, hold_s=10.0, clock=clock)
    log('reading')
    assert pipe.text == ''
    clock.now += 10.0
    log('run 1/10')
    assert pipe.text == 'reading\nrun 1/10\n'
    log('run 2/10')
    assert pipe.text.endswith('run 2/10\n')
    log.done()
    assert pipe.text == 'reading\nrun 1/10\nrun 2/10\n'


def test_a_failure_after_the_hold_keeps_the_progress_above_the_error():
    from snet_ros.tools._cli import ProgressLog
    pipe, clock = _Pipe(), _Clock()
    log = ProgressLog(stream=pipe, hold_s=10.0, clock=clock)
    log('reading')
    clock.now += 30.0          # quiet for a while, then the run fails
    log.fail()
    pipe.write('replay: error: x\n')
    assert pipe.text == 'reading\nreplay: error: x\n'
