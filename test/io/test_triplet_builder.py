# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from snet_ros.core.triplets import Triplets
from snet_ros.io.errors import StreamError, TimeOrderError
from snet_ros.io.images import image_fields
from snet_ros.io.motion import Pose, PoseTrack, pose_from_ned, yaw_from_quaternion
from snet_ros.io.quantiser import MotionQuantiser
from snet_ros.io.triplet_builder import TripletBuilder, build_triplets

NS = 1_000_000_000
N_PAIRS = 21
FPS = 30


def _velocities(seed=0):
    """Per 0.5 s segment: (vx, vy, vz, vyaw) drawn from two well separated values each."""
    rng = np.random.default_rng(seed)
    choice = rng.integers(0, 2, size=(N_PAIRS + 2, 4))
    values = np.array([[-1.0, 1.0], [0.0, 2.0], [0.0, 0.0], [0.0, 0.4]])
    return values[np.arange(4), choice]


def _expected_ids(vel):
    seen = {}
    return [seen.setdefault(tuple(v), len(seen)) for v in vel[:N_PAIRS].tolist()]


def _poses(vel, rate_hz=100, yaw0=0.0):
    """Piecewise-linear 4-DoF path with knots every 0.5 s, sampled at ``rate_hz``."""
    knots = np.vstack([[0.0, 0.0, 5.0, yaw0], np.cumsum(vel * 0.5, axis=0) + [0, 0, 5.0, yaw0]])
    times = np.arange(0, (N_PAIRS + 1) * 0.5 * rate_hz + 1) / rate_hz
    kt = np.arange(len(knots)) * 0.5
    cols = [np.interp(times, kt, knots[:, j]) for j in range(4)]
    return [Pose(int(round(t * NS)), cols[0][i], cols[1][i], cols[2][i], cols[3][i])
            for i, t in enumerate(times)]


def _frames():
    n = int((N_PAIRS * 0.5) * FPS) + 1
    return [(int(round(i * NS / FPS)), np.full((12, 16), (i % 97) / 97.0, np.float32))
            for i in range(n)]


def _events(vel, pose_lag_ns=30_000_000):
    """Images and poses in arrival order; poses arrive ``pose_lag_ns`` late."""
    events = [(t, 0, 'image', (t, g)) for t, g in _frames()]
    events += [(p.t_ns + pose_lag_ns, 1, 'pose', p) for p in _poses(vel)]
    return [(kind, item) for _, _, kind, item in sorted(events, key=lambda e: e[:2])]


def _run(builder, events):
    records = []
    for kind, item in events:
        records += builder.add_image(*item) if kind == 'image' else builder.add_pose(item)
    return records


def test_builder_emits_one_triplet_per_pair_with_first_appearance_action_ids():
    vel = _velocities()
    builder = TripletBuilder(retina_shape=(3, 4), warmup=10, frame='world')
    records = _run(builder, _events(vel))
    assert len(records) == N_PAIRS and builder.stats.n_triplets == N_PAIRS
    assert [r.action for r in records] == _expected_ids(vel)
    np.testing.assert_allclose(np.stack([r.motion for r in records]), vel[:N_PAIRS] * 0.5,
                               atol=1e-9)
    assert [r.t1_ns for r in records] == [int(round(k * 0.5 * NS)) for k in range(1, 22)]
    # i0 of each pair is the retina of frame 15 k, i1 that of frame 15 (k + 1)
    np.testing.assert_allclose([r.i0[0] for r in records], [(15 * k % 97) / 97 for k in
                                                            range(N_PAIRS)], atol=1e-6)
    assert records[0].i0.shape == (12,) and records[0].i1 is records[1].i0
    assert not records[0].i0.flags.writeable


def test_builder_buffers_the_warmup_then_emits_all_of_it_at_once():
    builder = TripletBuilder(retina_shape=(3, 4), warmup=10, frame='world')
    sizes = [len(builder.add_image(*i) if k == 'image' else builder.add_pose(i))
             for k, i in _events(_velocities())]
    sizes = [s for s in sizes if s]
    assert sizes[0] == 10 and set(sizes[1:]) == {1}
    assert builder.quantiser_.n_bins_.tolist() == [2, 2, 1, 2]


def test_builder_body_frame_rotates_by_the_heading():
    vel = _velocities()
    builder = TripletBuilder(retina_shape=(3, 4), warmup=5, frame='body')
    events = [(k, i) if k == 'image' else
              (k, Pose(i.t_ns, -i.y, i.x, i.z, i.yaw + math.pi / 2))  # rotated world
              for k, i in _events(vel)]
    records = _run(builder, events)
    # body deltas are those of the unrotated path with zero initial heading
    expected = []
    poses = {p.t_ns: p for p in _poses(vel)}
    for r in records:
        p0, p1 = poses[r.t1_ns - NS // 2], poses[r.t1_ns]
        c, s = math.cos(p0.yaw), math.sin(p0.yaw)
        dx, dy = p1.x - p0.x, p1.y - p0.y
        expected.append([c * dx + s * dy, -s * dx + c * dy])
    np.testing.assert_allclose([r.motion[:2] for r in records], expected, atol=1e-9)


def test_builder_drops_pairs_without_poses_and_counts_them():
    vel = _velocities()
    events = [(k, i) for k, i in _events(vel)
              if k == 'image' or not 3 * NS < i.t_ns < 4 * NS]  # a 1 s pose dropout
    builder = TripletBuilder(retina_shape=(3, 4), warmup=5)
    records = _run(builder, events)
    stats = builder.stats
    # pairs (3.0, 3.5) and (3.5, 4.0) fall in the gap; poses at 3.0 and 4.0 remain
    assert stats.n_no_pose == 2 and len(records) == N_PAIRS - 2
    assert stats.n_pairs == N_PAIRS and stats.n_images == len(_frames())


def test_builder_counts_bad_images_and_poses_instead_of_crashing():
    builder = TripletBuilder(retina_shape=(3, 4), warmup=5)
    bad = SimpleNamespace(height=2, width=2, encoding='yuv422', step=4, is_bigendian=0,
                          data=b'\0' * 8)
    assert builder.add_image(0, bad) == []
    nan_odom = SimpleNamespace(
        header=SimpleNamespace(stamp=SimpleNamespace(sec=0, nanosec=0)),
        pose=SimpleNamespace(pose=SimpleNamespace(
            position=SimpleNamespace(x=math.nan, y=0.0, z=0.0),
            orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0))))
    assert builder.add_pose(nan_odom) == []
    builder.add_image(NS, np.zeros((4, 4)))
    builder.add_image(NS // 2, np.zeros((4, 4)))  # backwards
    s = builder.stats
    assert (s.n_bad_images, s.n_bad_poses, s.n_backwards) == (1, 1, 1)


def test_strict_builder_raises_stream_errors():
    builder = TripletBuilder(warmup=5, strict=True)
    builder.add_image(NS, np.zeros((4, 4)))
    with pytest.raises(TimeOrderError):
        builder.add_image(0, np.zeros((4, 4)))


def test_builder_with_a_fitted_quantiser_skips_warmup():
    vel = _velocities()
    q = MotionQuantiser().fit(vel[:N_PAIRS] * 0.5)
    builder = TripletBuilder(retina_shape=(3, 4), quantiser=q, frame='world')
    sizes = [len(builder.add_image(*i) if k == 'image' else builder.add_pose(i))
             for k, i in _events(vel)]
    assert max(sizes) == 1 and sum(sizes) == N_PAIRS


def test_build_triplets_streams_and_decodes_only_kept_frames():
    vel = _velocities()
    decoded = []

    class CountingImage:
        def __init__(self, i, gray):
            self.i, self._fields = i, image_fields(gray)
            self.__dict__.update({k: v for k, v in self._fields.items() if k != 'data'})

        @property
        def data(self):
            decoded.append(self.i)
            return self._fields['data']

    def images():
        for i, (t, g) in enumerate(_frames()):
            yield t, CountingImage(i, g)

    triplets, q, stats = build_triplets(images(), _poses(vel), retina_shape=(3, 4),
                                        frame='world', return_stats=True)
    assert isinstance(triplets, Triplets) and len(triplets) == N_PAIRS
    assert triplets.actions.tolist() == _expected_ids(vel)
    assert triplets.n_actions == q.n_actions_ == len(set(_expected_ids(vel)))
    assert triplets.motion.shape == (N_PAIRS, 4) and triplets.stamps_ns[0] == NS // 2
    assert decoded == list(range(0, 316, 15)) and stats.n_images == 316


def test_build_triplets_accepts_a_pose_track_and_raises_when_nothing_pairs():
    track = PoseTrack.from_poses(_poses(_velocities()))
    with pytest.raises(StreamError, match='no triplets could be built'):
        build_triplets(iter(_frames()[:10]), track)


TARTANAIR = Path(__file__).resolve().parents[2] / '..' / 'shared' / 'data' / 'tartanair_excerpt'


@pytest.mark.skipif(not TARTANAIR.is_dir(), reason='shared TartanAir excerpt not present')
def test_build_triplets_on_the_real_tartanair_excerpt():
    import cv2
    rows = np.loadtxt(TARTANAIR / 'pose_left.txt')[:16]
    poses = [pose_from_ned(i * NS // 10, tx, ty, tz, yaw_from_quaternion(qx, qy, qz, qw))
             for i, (tx, ty, tz, qx, qy, qz, qw) in enumerate(rows)]

    def images():
        for i in range(16):
            path = TARTANAIR / 'image_left' / f'{i:06d}_left.png'
            yield i * NS // 10, cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)

    triplets, q = build_triplets(images(), poses)
    assert len(triplets) == 3 and triplets.I0.shape == (3, 225)
    assert 0.0 < triplets.I0.min() and triplets.I0.max() < 1.0
    steps = np.linalg.norm(triplets.motion[:, :3], axis=1)
    assert np.all((0.3 < steps) & (steps < 0.8))  # ~0.106 m per 0.1 s frame
