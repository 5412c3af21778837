# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""replay: recordings -> triplets, models, maps and a report; one-line errors with exit code 2."""

import json
import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.typesys import Stores, get_typestore

from snet_ros.core.splits import split_blocks
from snet_ros.sim import make_environment
from snet_ros.tools import make_sample_bags as samples
from snet_ros.tools.replay import load_replay_model, main

REPO = Path(__file__).resolve().parents[2]
FAST = ['--sensors', '9', '--max-iter', '15', '--no-baselines', '--quiet']
T0 = 1_700_000_000_000_000_000


@pytest.fixture(scope='module')
def env():
    return make_environment('texture', 256, random_state=0)


@pytest.fixture(scope='module')
def ardrone_bag(tmp_path_factory, env):
    """Return a 20 s AR.Drone-layout bag (images + Navdata only): 40 triplets at dt 0.5."""
    return samples.write_ardrone_bag(tmp_path_factory.mktemp('a') / 'ardrone.bag', 20.0,
                                     env=env)


@pytest.fixture(scope='module')
def mcap_bag(tmp_path_factory, env):
    return samples.write_mcap_bag(tmp_path_factory.mktemp('m') / 'flight', 20.0, env=env)


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# -- a small ROS 1 bag writer for bad inputs ---------------------------------------------------

def _header(ts, t_ns):
    stamp = ts.types['builtin_interfaces/msg/Time'](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    return ts.types['std_msgs/msg/Header'](seq=0, stamp=stamp, frame_id='f')


def _image(ts, t_ns, encoding='mono8', shape=(12, 16)):
    channels = 2 if encoding == 'yuv422' else 1
    data = (np.arange(shape[0] * shape[1] * channels) * 7 % 251).astype(np.uint8)
    return ts.types['sensor_msgs/msg/Image'](
        header=_header(ts, t_ns), height=shape[0], width=shape[1], encoding=encoding,
        is_bigendian=0, step=shape[1] * channels, data=data)


def _odom(ts, t_ns, x, y=0.0, z=1.0, yaw=0.0):
    t = ts.types
    cov = np.zeros(36)
    vec = t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
    return t['nav_msgs/msg/Odometry'](
        header=_header(ts, t_ns), child_frame_id='b',
        pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=t['geometry_msgs/msg/Pose'](
            position=t['geometry_msgs/msg/Point'](x=x, y=y, z=z),
            orientation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                          w=math.cos(yaw / 2))),
            covariance=cov),
        twist=t['geometry_msgs/msg/TwistWithCovariance'](
            twist=t['geometry_msgs/msg/Twist'](linear=vec, angular=vec), covariance=cov))


def write_bag(path, n_frames=30, fps=10, encoding='mono8', image_times=None, odom_x=None):
    """Images at ``fps`` and odometry at 2x that rate over the same span (stamp = bag time)."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    bag_times = [T0 + k * 10**9 // fps for k in range(n_frames)]
    stamps = image_times or bag_times  # header stamps; the bag times always go forward
    n_odom = 2 * n_frames + 4
    odom_times = [T0 - 10**8 + k * 10**9 // (2 * fps) for k in range(n_odom)]
    xs = odom_x if odom_x is not None else [0.05 * k for k in range(n_odom)]
    items = [(t, 0, ('/cam', 'sensor_msgs/msg/Image', _image(ts, stamp, encoding)))
             for t, stamp in zip(bag_times, stamps)]
    items += [(t, 1, ('/odom', 'nav_msgs/msg/Odometry', _odom(ts, t, x)))
              for t, x in zip(odom_times, xs)]
    with Writer1(path) as writer:
        conns = {}
        for t_bag, _, (topic, msgtype, msg) in sorted(items, key=lambda i: (i[0], i[1])):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            writer.write(conns[topic], t_bag, ts.serialize_ros1(msg, msgtype))
    return path


def assert_bad_input(code, out, err, name, *patterns, out_dir=None):
    assert code == 2
    lines = [line for line in err.strip().splitlines() if not line.startswith('[replay ')]
    assert len(lines) == 1, err  # progress lines aside, exactly one line: the error
    assert lines[0].startswith('replay: error: ') and name in lines[0], lines[0]
    assert 'Traceback' not in err
    for pattern in patterns:
        assert pattern in lines[0], lines[0]
    if out_dir is not None:
        assert not out_dir.exists()
        assert not [p for p in out_dir.parent.iterdir() if p.name.startswith(f'.{out_dir.name}')]


# -- happy paths -------------------------------------------------------------------------------

def test_replay_of_ardrone_bag_writes_model_triplets_report_and_maps(ardrone_bag, tmp_path,
                                                                     capsys):
    out = tmp_path / 'out'
    code, stdout, err = run([ardrone_bag, '--out', out, '--json', '--sensors', '9', '16',
                             '--max-iter', '15'], capsys)
    assert code == 0, err
    report = json.loads(stdout)
    assert report == json.loads((out / 'report.json').read_text())
    assert report['recording']['image_topic'] == '/ardrone/front/image_raw'
    assert report['recording']['motion_topic'] == '/ardrone/navdata'
    assert 'auto' in report['recording']['picked']['motion']
    # overlapping pairs (the default): every frame of the 4 fps stream starts a pair
    assert report['n_non_overlapping'] == 40 and 70 <= report['n_triplets'] <= 80
    assert report['settings']['pairs'] == 'overlap' and report['settings']['frame'] == 'body'
    assert 1 < report['n_actions'] <= 4 ** 4
    assert set(report['models']) == {'snet_9', 'snet_16', 'residual_9', 'residual_16', 'local',
                                     'linear_nnet', 'tanh_nnet', 'identity', 'patch_mean'}
    for res in report['models'].values():
        assert res['train_rmse'] > 0 and res['test_rmse'] > 0
    for name in ('model.npz', 'model_9.npz', 'model_16.npz', 'model_residual_9.npz',
                 'model_local.npz', 'quantiser.npz', 'triplets.npz', 'rf_map_9.png',
                 'rf_map_16.png', 'mf_map_9.png', 'mf_map_16.png',
                 'rmse_map_snet_9.png', 'rmse_map_identity.png'):
        assert (out / name).is_file(), name
        if name.endswith('.png'):
            assert (out / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    model, quantiser, extra = load_replay_model(out / 'model.npz')
    assert model.n_actions_ == report['n_actions'] == quantiser.n_actions_
    assert extra['model'] == report['model_file']['model']
    assert 'no triplet' not in err and '[replay' in err  # progress goes to stderr


def test_replay_of_mcap_bag_with_compressed_images_and_odometry(mcap_bag, tmp_path, capsys):
    out = tmp_path / 'out'
    code, stdout, err = run([mcap_bag, '--out', out, *FAST, '--json'], capsys)
    assert code == 0, err
    report = json.loads(stdout)
    assert report['recording']['motion_type'] == 'nav_msgs/msg/Odometry'
    assert report['n_non_overlapping'] == 40
    assert err == ''  # --quiet


def test_replay_is_deterministic_with_the_seed(ardrone_bag, tmp_path, capsys):
    reports = []
    for name in ('a', 'b'):
        code, _, _ = run([ardrone_bag, '--out', tmp_path / name, *FAST], capsys)
        assert code == 0
        reports.append(json.loads((tmp_path / name / 'report.json').read_text()))
    assert reports[0]['models'] == reports[1]['models'] or all(
        reports[0]['models'][m]['test_rmse'] == reports[1]['models'][m]['test_rmse']
        for m in reports[0]['models'])
    assert reports[0]['split'] == reports[1]['split']


def test_replay_replaces_its_own_earlier_output_folder_whole(ardrone_bag, tmp_path, capsys):
    out = tmp_path / 'out'
    assert run([ardrone_bag, '--out', out, *FAST], capsys)[0] == 0
    (out / 'stale.txt').write_text('left by the first run')
    assert run([ardrone_bag, '--out', out, *FAST], capsys)[0] == 0
    assert not (out / 'stale.txt').exists() and (out / 'report.json').is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ['out']


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob('*'))
            if p.is_file()}


def test_replay_refuses_out_dot_in_the_folder_holding_the_recording(ardrone_bag, tmp_path,
                                                                     capsys, monkeypatch):
    # The data-loss finding: `replay ardrone_sim.bag --out .` used to delete the bag and notes.
    work = tmp_path / 'work'
    work.mkdir()
    (work / 'ardrone_sim.bag').write_bytes(ardrone_bag.read_bytes())
    (work / 'notes').write_text('mine')
    before = _snapshot(work)
    monkeypatch.chdir(work)
    code, out, err = run(['ardrone_sim.bag', '--out', '.', *FAST], capsys)
    assert code == 2 and 'replay: error:' in err and 'holds the input' in err, err
    assert _snapshot(work) == before


def test_replay_refuses_out_equal_to_the_input_folder(mcap_bag, tmp_path, capsys):
    copy = tmp_path / 'm'
    copy.mkdir()
    for path in Path(mcap_bag).iterdir():
        (copy / path.name).write_bytes(path.read_bytes())
    before = _snapshot(copy)
    code, _, err = run([copy, '--out', copy, *FAST], capsys)
    assert code == 2 and 'holds the input' in err, err
    assert _snapshot(copy) == before


def test_replay_refuses_out_at_or_above_the_working_directory(ardrone_bag, tmp_path, capsys,
                                                              monkeypatch):
    work = tmp_path / 'a' / 'b'
    work.mkdir(parents=True)
    (work / 'notes').write_text('mine')
    monkeypatch.chdir(work)
    for out in ('.', '..', str(tmp_path / 'a')):
        code, _, err = run([ardrone_bag, '--out', out, *FAST], capsys)
        assert code == 2 and 'working directory' in err, (out, err)
    assert (work / 'notes').read_text() == 'mine'


def test_replay_refuses_a_non_empty_folder_it_did_not_write(ardrone_bag, tmp_path, capsys):
    out = tmp_path / 'results'
    out.mkdir()
    (out / 'thesis.tex').write_text('mine')
    code, _, err = run([ardrone_bag, '--out', out, *FAST], capsys)
    assert code == 2 and 'did not write' in err and 'results' in err, err
    assert sorted(p.name for p in out.iterdir()) == ['thesis.tex']
    assert sorted(p.name for p in tmp_path.iterdir()) == ['results']


def test_replay_writes_into_an_existing_empty_folder(ardrone_bag, tmp_path, capsys):
    out = tmp_path / 'empty'
    out.mkdir()
    assert run([ardrone_bag, '--out', out, *FAST], capsys)[0] == 0
    assert (out / 'report.json').is_file() and (out / '.snet_replay_output').is_file()


def test_replay_strips_ros_arguments(ardrone_bag, tmp_path, capsys):
    code, _, err = run([ardrone_bag, '--ros-args', '-r', '__node:=replay', '--', '--out',
                        tmp_path / 'o', *FAST], capsys)
    assert code == 0, err


def _npz_arrays(path):
    with np.load(path, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def test_replay_of_a_ros2_sqlite3_bag_gives_the_triplets_of_the_same_mcap_bag(mcap_bag,
                                                                              tmp_path, capsys):
    # The same messages, byte for byte, in the other ROS 2 storage (.db3).
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer

    db3 = tmp_path / 'flight_db3'
    with Reader(mcap_bag) as reader, Writer(db3, version=9,
                                            storage_plugin=StoragePlugin.SQLITE3) as writer:
        ts = get_typestore(Stores.ROS2_JAZZY)
        conns = {c.topic: writer.add_connection(c.topic, c.msgtype, typestore=ts)
                 for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            writer.write(conns[conn.topic], t_ns, raw)
    assert list(db3.glob('*.db3'))
    reports = {}
    for name, path in (('mcap', mcap_bag), ('db3', db3)):
        code, stdout, err = run([path, '--out', tmp_path / name, '--json', *FAST], capsys)
        assert code == 0, err
        reports[name] = json.loads(stdout)
    # overlapping pairs by default; the non-overlapping ones are the chain of dt steps
    assert reports['db3']['n_triplets'] == reports['mcap']['n_triplets'] > 40
    assert reports['db3']['n_non_overlapping'] == reports['mcap']['n_non_overlapping'] == 40
    assert reports['db3']['recording']['kind'] == 'rosbag'
    assert reports['db3']['recording']['motion_type'] == 'nav_msgs/msg/Odometry'
    mcap, sqlite = (_npz_arrays(tmp_path / name / 'triplets.npz') for name in ('mcap', 'db3'))
    assert mcap.keys() == sqlite.keys()
    for key in mcap:
        np.testing.assert_array_equal(sqlite[key], mcap[key], err_msg=key)


def test_replay_of_a_csv_log_with_image_files(env, tmp_path, capsys):
    # 20 s of the sample flight at 4 frames/s: PNG frames and ENU poses in a CSV.
    import cv2

    flight = samples.simulate_flight(20.0)
    times = np.arange(81) * 0.25
    folder = tmp_path / 'log'
    (folder / 'frames').mkdir(parents=True)
    rows = ['t,image,x,y,z,yaw']
    for k, img in enumerate(samples.render_frames(flight, times, env)):
        name = f'frames/{k:06d}.png'
        assert cv2.imwrite(str(folder / name), img)
        x, y, z, yaw = (float(v) for v in flight.pose(times[k]))
        rows.append(f'{times[k]:.3f},{name},{x!r},{y!r},{z!r},{yaw!r}')
    (folder / 'log.csv').write_text('\n'.join(rows) + '\n')
    out = tmp_path / 'out'
    code, stdout, err = run([folder / 'log.csv', '--out', out, '--json', *FAST], capsys)
    assert code == 0, err
    report = json.loads(stdout)
    assert report['recording']['kind'] == 'csv'
    assert report['recording']['n_images'] == 81
    assert report['n_non_overlapping'] == 40          # 20 s at dt 0.5 s
    assert 1 < report['n_actions'] <= 4 ** 4
    model, quantiser, _ = load_replay_model(out / 'model.npz')
    assert model.n_pixels_ == 225 and model.n_actions_ == quantiser.n_actions_
    trips = _npz_arrays(out / 'triplets.npz')
    # i1 of the first triplet is frame 2 (t = 0.5 s) on the 15x15 retina.
    first = cv2.imread(str(folder / 'frames/000002.png'), cv2.IMREAD_GRAYSCALE) / 255.0
    expected = cv2.resize(first, (15, 15), interpolation=cv2.INTER_AREA).reshape(-1)
    i1 = next(v for k, v in trips.items() if k.lower() == 'i1')
    np.testing.assert_allclose(i1[0], expected, atol=1e-6)


@pytest.mark.parametrize('name', [samples.ARDRONE_BAG, samples.MCAP_BAG])
def test_shipped_sample_bags_replay_out_of_the_box(name, tmp_path, capsys):
    path = REPO / 'bags' / name
    # With the baselines: the references are what the model is judged against; the paper's
    # pairing and frame give the counts of bags/README.md.
    code, stdout, err = run([path, '--out', tmp_path / 'o', '--json', '--sensors', '9',
                             '--max-iter', '15', '--quiet', '--pairs', 'chain',
                             '--frame', 'world'], capsys)
    assert code == 0, err
    report = json.loads(stdout)
    assert report['n_triplets'] == 560 and report['n_actions'] == 117
    # The saved model is judged on the held-out blocks: it must beat predicting each image's
    # own mean, with a margin (it is about 0.74x on both bags at 15 iterations).
    models = report['models']
    assert models['snet_9']['test_rmse'] < 0.9 * models['patch_mean']['test_rmse'], models


# -- bad input ---------------------------------------------------------------------------------

def test_missing_recording_is_a_one_line_error(tmp_path, capsys):
    code, out, err = run([tmp_path / 'nope.bag', '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'nope.bag', 'does not exist', out_dir=tmp_path / 'o')


def test_truncated_bag_is_a_one_line_error(ardrone_bag, tmp_path, capsys):
    cut = tmp_path / 'cut.bag'
    data = ardrone_bag.read_bytes()
    cut.write_bytes(data[:len(data) // 2])
    code, out, err = run([cut, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'cut.bag', out_dir=tmp_path / 'o')


def test_garbage_bag_is_a_one_line_error(tmp_path, capsys):
    bad = tmp_path / 'garbage.bag'
    bad.write_bytes(b'#ROSBAG V2.0\n' + bytes(range(256)) * 8)
    code, out, err = run([bad, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'garbage.bag', out_dir=tmp_path / 'o')


def test_absent_topic_lists_the_topics_that_exist(ardrone_bag, tmp_path, capsys):
    code, out, err = run([ardrone_bag, '--image-topic', '/nope', '--out', tmp_path / 'o'],
                         capsys)
    assert_bad_input(code, out, err, 'ardrone.bag', "'/nope'", '/ardrone/front/image_raw',
                     '/ardrone/navdata', out_dir=tmp_path / 'o')


def test_unsupported_encoding_is_a_one_line_error(tmp_path, capsys):
    bag = write_bag(tmp_path / 'yuv.bag', encoding='yuv422')
    code, out, err = run([bag, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'yuv.bag', 'yuv422', out_dir=tmp_path / 'o')


def test_nan_pose_is_a_one_line_error(tmp_path, capsys):
    xs = [0.05 * k for k in range(64)]
    xs[10] = float('nan')
    bag = write_bag(tmp_path / 'nan.bag', odom_x=xs)
    code, out, err = run([bag, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'nan.bag', 'nan', out_dir=tmp_path / 'o')


@pytest.mark.parametrize('what', ['backwards', 'repeats'])
def test_image_time_going_backwards_or_repeating_is_a_one_line_error(what, tmp_path, capsys):
    stamps = [T0 + k * 10**8 for k in range(30)]
    stamps[12] = stamps[11] if what == 'repeats' else stamps[11] - 10**7
    bag = write_bag(tmp_path / 'time.bag', image_times=stamps)
    code, out, err = run([bag, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'time.bag', what, out_dir=tmp_path / 'o')


def test_empty_csv_is_a_one_line_error(tmp_path, capsys):
    csv = tmp_path / 'log.csv'
    csv.write_text('')
    code, out, err = run([csv, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'log.csv', out_dir=tmp_path / 'o')


def test_malformed_csv_is_a_one_line_error(tmp_path, capsys):
    csv = tmp_path / 'log.csv'
    csv.write_text('t,image,x,y,z,yaw\n0.0,a.png,0,0,1,zero\n')
    code, out, err = run([csv, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'log.csv', out_dir=tmp_path / 'o')


def test_recording_shorter_than_dt_says_no_triplet_can_be_formed_and_why(tmp_path, capsys):
    bag = write_bag(tmp_path / 'short.bag', n_frames=3)
    code, out, err = run([bag, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'short.bag', 'no triplet can be formed', 'span only 0.200 s',
                     'less than --dt 0.5 s', out_dir=tmp_path / 'o')


def test_frames_further_apart_than_the_gap_limit_say_why(tmp_path, capsys):
    bag = write_bag(tmp_path / 'sparse.bag', n_frames=20, fps=2)
    code, out, err = run([bag, '--dt', '0.1', '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'sparse.bag', 'no triplet can be formed', 'gap',
                     out_dir=tmp_path / 'o')


def test_pose_folder_flags_on_a_bag_are_a_one_line_error(ardrone_bag, tmp_path, capsys):
    code, out, err = run([ardrone_bag, '--pose-frame', 'enu', '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'ardrone.bag', out_dir=tmp_path / 'o')


def test_command_line_exits_2_without_traceback(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'snet_ros.tools.replay', str(tmp_path / 'x.bag')],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f'replay: error: {tmp_path / "x.bag"}: recording does not exist']


# -- real recordings (../shared/data) ------------------------------------------------------------

def test_t265_bag_at_default_dt_says_no_triplet_can_be_formed(shared_data, tmp_path, capsys):
    bag = shared_data / 'kapture_t265' / 'trimmed_locoffice.bag'
    code, out, err = run([bag, '--out', tmp_path / 'o'], capsys)
    assert_bad_input(code, out, err, 'trimmed_locoffice.bag', 'no triplet can be formed',
                     'the 3 frames span only 0.067 s', 'less than --dt 0.5 s',
                     out_dir=tmp_path / 'o')


def test_t265_bag_with_small_dt_forms_the_one_triplet_the_data_allows(shared_data, tmp_path,
                                                                       capsys):
    # 3 frames 33 ms apart give 2 pairs; the first frame is 10 ms before the first odometry
    # message, so only the second pair has poses around both frames.
    bag = shared_data / 'kapture_t265' / 'trimmed_locoffice.bag'
    code, stdout, err = run([bag, '--dt', '0.03', '--out', tmp_path / 'o', '--json', *FAST],
                            capsys)
    assert code == 0, err
    report = json.loads(stdout)
    assert report['n_triplets'] == 1 and report['n_actions'] == 1
    assert report['builder_stats']['n_pairs'] == 2 and report['builder_stats']['n_no_pose'] == 1
    assert report['recording']['image_topic'] == '/camera/fisheye1/image_raw'
    assert report['split']['n_test'] == 0 and report['models']['snet_9']['test_rmse'] is None


@pytest.mark.parametrize('dt, n_chain, n_triplets', [(0.5, 3, 11), (0.1, 15, 15)])
def test_tartanair_pose_folder_forms_the_triplets_the_data_allows(shared_data, tmp_path, capsys,
                                                                  dt, n_chain, n_triplets):
    # 16 frames at 10 Hz span 1.5 s: 3 pairs 0.5 s apart, or 15 pairs 0.1 s apart; with
    # overlapping pairs each of the first 11 frames starts a pair 0.5 s long.
    folder = shared_data / 'tartanair_excerpt'
    code, stdout, err = run([folder, '--dt', dt, '--out', tmp_path / 'o', '--json',
                             '--sensors', '9', '--max-iter', '15', '--quiet'], capsys)
    assert code == 0, err
    report = json.loads(stdout)
    assert report['n_triplets'] == n_triplets and report['n_non_overlapping'] == n_chain
    assert report['recording']['kind'] == 'pose_folder'
    assert 'linear_nnet' in report['models']


# -- the split -----------------------------------------------------------------------------------

def test_split_is_contiguous_disjoint_seeded_and_purged_at_boundaries():
    a, b = split_blocks(300, random_state=0), split_blocks(300, random_state=0)
    assert all(np.array_equal(getattr(a, s), getattr(b, s)) for s in ('train', 'val', 'test'))
    sets = [a.train, a.val, a.test, a.purged]
    assert sum(s.size for s in sets) == 300
    assert np.array_equal(np.sort(np.concatenate(sets)), np.arange(300))
    assert a.test.size >= 40 and a.val.size >= 20 and a.train.size >= 180
    label = np.empty(300, dtype=object)
    for name, idx in (('train', a.train), ('val', a.val), ('test', a.test), ('p', a.purged)):
        label[idx] = name
    # No two neighbouring triplets (which share a frame) are in different sets.
    for k in range(1, 300):
        if 'p' not in (label[k - 1], label[k]):
            assert label[k - 1] == label[k]
    c = split_blocks(300, random_state=1)
    assert a.blocks != c.blocks or not np.array_equal(a.test, c.test)


def test_split_of_few_triplets_trains_on_all():
    s = split_blocks(5)
    assert s.train.tolist() == [0, 1, 2, 3, 4] and s.test.size == 0 and s.val.size == 0


# -- several recordings, --jobs and --scheduler -------------------------------------------------

def _numbers(report):
    return {name: {k: res.get(k) for k in ('train_rmse', 'val_rmse', 'test_rmse', 'n_iter',
                                           'parameter_counts')}
            for name, res in report['models'].items()}


def test_replay_of_two_recordings_on_two_workers_matches_each_alone(ardrone_bag, mcap_bag,
                                                                    tmp_path, capsys):
    fast = ['--sensors', '4', '9', '--max-iter', '5', '--quiet']
    alone = {}
    for name, path in (('ardrone', ardrone_bag), ('flight', mcap_bag)):
        assert run([path, '--out', tmp_path / f'alone_{name}', *fast], capsys)[0] == 0
        alone[name] = json.loads((tmp_path / f'alone_{name}' / 'report.json').read_text())
    parent = tmp_path / 'fleet'
    code, _, err = run([ardrone_bag, mcap_bag, '--out', parent, '--jobs', '2', *fast], capsys)
    assert code == 0, err
    assert sorted(p.name for p in parent.iterdir()) == ['replay_ardrone', 'replay_flight']
    for name in alone:
        folder = parent / f'replay_{name}'
        report = json.loads((folder / 'report.json').read_text())
        assert (folder / '.snet_replay_output').is_file() and (folder / 'model.npz').is_file()
        assert report['out'] == str(folder)
        assert _numbers(report) == _numbers(alone[name])
        assert set(report['models']) == {'snet_4', 'snet_9', 'residual_4', 'residual_9', 'local',
                                         'linear_nnet', 'tanh_nnet', 'identity', 'patch_mean'}


def test_replay_refuses_two_recordings_that_would_share_an_output_folder(ardrone_bag, tmp_path,
                                                                         capsys):
    other = tmp_path / 'b'
    other.mkdir()
    (other / 'ardrone.bag').write_bytes(ardrone_bag.read_bytes())
    code, _, err = run([ardrone_bag, other / 'ardrone.bag', '--out', tmp_path / 'o', *FAST],
                       capsys)
    assert code == 2 and 'is also that of' in err, err
    assert not (tmp_path / 'o').exists()


def test_replay_checks_every_output_folder_before_reading_any_recording(ardrone_bag, mcap_bag,
                                                                        tmp_path, capsys):
    parent = tmp_path / 'fleet'
    (parent / 'replay_flight').mkdir(parents=True)
    (parent / 'replay_flight' / 'notes.txt').write_text('mine')
    code, _, err = run([ardrone_bag, mcap_bag, '--out', parent, *FAST], capsys)
    assert code == 2 and 'did not write' in err and 'replay_flight' in err, err
    assert sorted(p.name for p in parent.iterdir()) == ['replay_flight']   # nothing written
    assert (parent / 'replay_flight' / 'notes.txt').read_text() == 'mine'


def test_replay_with_a_bad_recording_among_several_writes_nothing(ardrone_bag, tmp_path,
                                                                  capsys):
    bad = tmp_path / 'garbage.bag'
    bad.write_bytes(b'not a bag at all')
    code, _, err = run([ardrone_bag, bad, '--out', tmp_path / 'fleet', '--jobs', '2', *FAST],
                       capsys)
    assert code == 2 and 'garbage.bag' in err, err
    assert not (tmp_path / 'fleet').exists() or not any((tmp_path / 'fleet').iterdir())


def test_replay_on_a_dask_local_cluster_matches_jobs_1(ardrone_bag, tmp_path, capsys):
    distributed = pytest.importorskip('distributed')
    assert run([ardrone_bag, '--out', tmp_path / 'local', *FAST], capsys)[0] == 0
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None, host='127.0.0.1') as cluster:
        code, _, err = run([ardrone_bag, '--out', tmp_path / 'dask', '--scheduler',
                            cluster.scheduler_address, *FAST], capsys)
    assert code == 0, err
    reports = [json.loads((tmp_path / k / 'report.json').read_text()) for k in ('local', 'dask')]
    assert _numbers(reports[0]) == _numbers(reports[1])


def test_replay_jobs_0_is_a_one_line_error(ardrone_bag, tmp_path, capsys):
    code, _, err = run([ardrone_bag, '--out', tmp_path / 'o', '--jobs', '0', *FAST], capsys)
    assert code == 2 and '--jobs: must be >= 1' in err, err
