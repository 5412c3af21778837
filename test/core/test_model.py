# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The SNet estimator: fitting, prediction, determinism, input checks and model files."""

import json
import warnings
import zipfile

import numpy as np
import pytest

from snet_ros.core.baselines import PatchMeanPredictor
from snet_ros.core.errors import ConvergenceWarning, ModelFileError, NotFittedError
from snet_ros.core.model import SNet
from snet_ros.sim import ACT_XY, make_environment, make_splits


@pytest.fixture(scope='module')
def xy_splits():
    env = make_environment('texture', size=256, random_state=0)
    return make_splits(env, ACT_XY, n_per_action=12, retina_shape=(9, 9), random_state=0)


@pytest.fixture(scope='module')
def fitted(xy_splits):
    train, val, _ = xy_splits
    model = SNet(n_sensors=4, n_motors=4, max_iter=25, patience=5, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        model.fit(*train.as_fit_args(), validation=val.as_fit_args())
    return model


def test_fit_learns_shapes_and_nonnegative_parameters(fitted):
    assert fitted.S_.shape == (4, 81)
    assert fitted.M_.shape == (81, 4)
    assert fitted.P_.shape == (4, 4, 4)
    for arr in (fitted.S_, fitted.M_, fitted.P_):
        assert np.all(arr >= 0)
    assert fitted.n_iter_ == len(fitted.history_) >= 1
    assert 1 <= fitted.best_iter_ <= fitted.n_iter_


def test_fit_beats_the_patch_mean_on_held_out_triplets(fitted, xy_splits):
    _, _, test = xy_splits
    rmse = fitted.rmse(*test.as_fit_args())
    patch_mean = np.sqrt(np.mean((test.I0.mean(axis=1, keepdims=True) - test.I1) ** 2))
    assert rmse < 0.97 * patch_mean


def test_validation_rmse_is_recorded_and_the_best_iteration_kept(fitted, xy_splits):
    _, val, _ = xy_splits
    vals = [h['val_rmse'] for h in fitted.history_]
    assert fitted.rmse(*val.as_fit_args()) == pytest.approx(min(vals), rel=1e-9)
    assert vals[fitted.best_iter_ - 1] == min(vals)


def test_predict_matches_the_formula_triplet_by_triplet(fitted, xy_splits):
    _, _, test = xy_splits
    pred = fitted.predict(test.I0[:5], test.actions[:5])
    for k in range(5):
        Pq = np.tensordot(fitted.M_[test.actions[k]], fitted.P_, axes=1)
        expected = fitted.S_.T @ Pq @ fitted.S_ @ test.I0[k]
        np.testing.assert_allclose(pred[k], expected, rtol=1e-10, atol=1e-12)


def test_same_seed_gives_the_same_model_and_another_seed_does_not(xy_splits):
    train, _, _ = xy_splits
    kw = dict(n_sensors=3, n_motors=3, max_iter=3, patience=3)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        a = SNet(random_state=7, **kw).fit(*train.as_fit_args())
        b = SNet(random_state=7, **kw).fit(*train.as_fit_args())
        c = SNet(random_state=8, **kw).fit(*train.as_fit_args())
    np.testing.assert_array_equal(a.S_, b.S_)
    np.testing.assert_array_equal(a.P_, b.P_)
    assert not np.allclose(a.S_, c.S_)


def test_running_out_of_iterations_warns_and_sets_n_iter(xy_splits):
    train, _, _ = xy_splits
    with pytest.warns(ConvergenceWarning, match='max_iter=2'):
        model = SNet(n_sensors=3, n_motors=3, max_iter=2, patience=5).fit(*train.as_fit_args())
    assert model.n_iter_ == 2
    assert not model.stopped_


def test_norms_of_S_and_M_are_held_fixed(fitted):
    assert np.linalg.norm(fitted.S_) == pytest.approx(np.sqrt(4))
    assert np.linalg.norm(fitted.M_) == pytest.approx(np.sqrt(81))


def test_parameter_counts_follow_tables_one_and_two(fitted):
    counts = fitted.parameter_counts()
    assert counts['all'] == 4 * 81 + 81 * 4 + 4 * 4 * 4
    values = np.concatenate([fitted.S_.ravel(), fitted.M_.ravel(), fitted.P_.ravel()])
    assert counts['nonzero'] == np.count_nonzero(values)
    assert counts['ge_1e-3'] == np.count_nonzero(values >= 1e-3)   # all are >= 0
    # The non-negativity bounds leave exact zeros (Table I: 1140 of 3483 are nonzero).
    assert counts['nonzero'] < counts['all']
    # Known values: exact zeros, entries either side of the threshold, a negative one.
    known = SNet()
    known.S_ = np.array([[0.0, 5e-4, 1e-3, 2.0]])
    known.M_ = np.array([[0.0], [-3e-3]])
    known.P_ = np.zeros((1, 1, 1))
    assert known.parameter_counts() == {'all': 7, 'nonzero': 4, 'ge_1e-3': 3}
    assert known.parameter_counts(threshold=1e-2)['ge_1e-3'] == 1
    paper = SNet()
    paper.S_, paper.M_, paper.P_ = np.ones((9, 225)), np.ones((81, 9)), np.ones((9, 9, 9))
    assert paper.parameter_counts()['all'] == 3483


def test_predict_before_fit_raises_not_fitted():
    with pytest.raises(NotFittedError, match='not fitted'):
        SNet().predict(np.zeros((1, 4)), [0])


@pytest.mark.parametrize('change, match', [
    (lambda I0, I1, a: (I0[:, :-1], I1, a), r'I1\): expected shape'),
    (lambda I0, I1, a: (I0, I1[:-1], a), r'I1\): expected \d+ rows'),
    (lambda I0, I1, a: (np.where(np.eye(*I0.shape) > 0, np.nan, I0), I1, a), r'I0\).*NaN'),
    (lambda I0, I1, a: (I0, I1, np.where(a == 0, -1, a)), r'actions\).*negative'),
    (lambda I0, I1, a: (I0[:0], I1[:0], a[:0]), r'I0\): got no samples'),
    (lambda I0, I1, a: (I0, I1, a.astype(float) + 0.5), r'actions\).*whole numbers'),
])
def test_bad_input_to_fit_raises_value_error_naming_the_argument(xy_splits, change, match):
    train, _, _ = xy_splits
    args = change(*train.as_fit_args())
    with pytest.raises(ValueError, match=match):
        SNet(max_iter=1).fit(*args)


def test_action_id_out_of_range_raises(fitted, xy_splits):
    _, _, test = xy_splits
    with pytest.raises(ValueError, match=r'SNet.predict \(actions\).*out of range'):
        fitted.predict(test.I0[:2], [0, 81])
    with pytest.raises(ValueError, match=r'SNet.fit \(actions\).*out of range'):
        SNet(n_actions=10, max_iter=1).fit(test.I0, test.I1, test.actions)


def test_bad_constructor_arguments_are_refused_at_fit(xy_splits):
    train, _, _ = xy_splits
    with pytest.raises(ValueError, match='n_sensors must be a positive integer'):
        SNet(n_sensors=0).fit(*train.as_fit_args())
    with pytest.raises(ValueError, match="solver must be 'fast', 'alternating' or 'plain'"):
        SNet(solver='magic').fit(*train.as_fit_args())


def test_save_and_load_round_trip_predicts_identically(fitted, xy_splits, tmp_path):
    _, _, test = xy_splits
    path = tmp_path / 'model.npz'
    fitted.save(path, extra_arrays={'edges': np.arange(3.0)}, extra={'note': 'hi'})
    loaded, arrays, extra = SNet.load(path, with_extras=True)
    np.testing.assert_array_equal(loaded.predict(test.I0, test.actions),
                                  fitted.predict(test.I0, test.actions))
    assert loaded.get_params() == fitted.get_params()
    np.testing.assert_array_equal(arrays['edges'], np.arange(3.0))
    assert extra == {'note': 'hi'}
    assert loaded.history_ == fitted.history_
    with np.load(path, allow_pickle=False) as npz:     # no pickle needed to read it
        assert 'S' in npz.files


def test_loading_a_wrong_shape_model_file_is_refused(fitted, tmp_path):
    path = tmp_path / 'model.npz'
    fitted.save(path)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays['S'] = arrays['S'][:, :-1]
    bad = tmp_path / 'bad.npz'
    np.savez(bad, **arrays)
    with pytest.raises(ModelFileError, match=r'bad.npz: array S has shape \(4, 80\)'):
        SNet.load(bad)


def test_loading_another_format_version_is_refused(fitted, tmp_path):
    path = tmp_path / 'model.npz'
    fitted.save(path)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(arrays['__meta__'].tobytes())
    meta['format_version'] = 99
    arrays['__meta__'] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(tmp_path / 'v99.npz', **arrays)
    with pytest.raises(ModelFileError, match='format version 99 is not supported'):
        SNet.load(tmp_path / 'v99.npz')


def test_loading_a_truncated_or_missing_file_is_refused(fitted, tmp_path):
    path = tmp_path / 'model.npz'
    fitted.save(path)
    data = path.read_bytes()
    (tmp_path / 'cut.npz').write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelFileError, match='cut.npz: not a readable npz'):
        SNet.load(tmp_path / 'cut.npz')
    with pytest.raises(ModelFileError, match='nothere.npz: no such file'):
        SNet.load(tmp_path / 'nothere.npz')


def test_saving_never_leaves_a_partial_file(fitted, tmp_path, monkeypatch):
    path = tmp_path / 'model.npz'
    fitted.save(path)
    good = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError('disk full')
    monkeypatch.setattr('os.replace', boom)
    with pytest.raises(OSError, match='disk full'):
        fitted.save(path)
    assert path.read_bytes() == good
    assert [p.name for p in tmp_path.iterdir()] == ['model.npz']
    assert zipfile.is_zipfile(path)


def test_the_alternating_and_fast_solvers_reach_similar_fits(xy_splits):
    train, val, test = xy_splits
    kw = dict(n_sensors=4, n_motors=4, max_iter=40, patience=5, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        fast = SNet(solver='fast', **kw).fit(*train.as_fit_args(), validation=val.as_fit_args())
        alt = SNet(solver='alternating', **kw).fit(*train.as_fit_args(),
                                                    validation=val.as_fit_args())
    a, b = fast.rmse(*test.as_fit_args()), alt.rmse(*test.as_fit_args())
    assert abs(a - b) / b < 0.05


def test_large_problems_restart_the_joint_solver_less_often():
    small = SNet(9, 9)._settings(81, 225)            # 3.5k parameters
    large = SNet(36, 16)._settings(81, 1024)         # 59k parameters
    assert small.s_steps == 40 and large.s_steps == 100
    assert small.maxcor == 30 and large.maxcor == 10
    assert SNet(36, 16, s_steps=7)._settings(81, 1024).s_steps == 7
    assert SNet(36, 16, solver='alternating')._settings(81, 1024).s_steps == 10


def test_warm_start_continues_from_the_fitted_parameters(fitted, xy_splits):
    train, val, _ = xy_splits
    warm = SNet(fitted.n_sensors, fitted.n_motors, max_iter=1, warm_start=True)
    warm.S_, warm.M_, warm.P_ = fitted.S_.copy(), fitted.M_.copy(), fitted.P_.copy()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', ConvergenceWarning)
        warm.fit(*train.as_fit_args())
        cold = SNet(fitted.n_sensors, fitted.n_motors, max_iter=1).fit(*train.as_fit_args())
    # one iteration from the fitted model stays near its RMSE; one from scratch does not
    assert warm.rmse(*val.as_fit_args()) < 1.02 * fitted.rmse(*val.as_fit_args())
    assert warm.rmse(*val.as_fit_args()) < cold.rmse(*val.as_fit_args())
    wrong = SNet(fitted.n_sensors + 1, fitted.n_motors, warm_start=True)
    wrong.S_, wrong.M_, wrong.P_ = fitted.S_, fitted.M_, fitted.P_
    with pytest.raises(ValueError, match=r'warm_start.*S_ has shape'):
        wrong.fit(*train.as_fit_args())


def test_a_full_plain_solver_fit_descends_every_iteration_and_learns(xy_splits):
    # Algorithm 1 with one projected gradient step per block: each step is line-searched and the
    # renormalisation keeps the predictions, so the training RMSE never goes up.
    train, val, test = xy_splits
    model = SNet(n_sensors=4, n_motors=4, solver='plain', max_iter=300, patience=10,
                 random_state=0)
    with pytest.warns(ConvergenceWarning, match='max_iter=300'):
        model.fit(*train.as_fit_args(), validation=val.as_fit_args())
    assert model.n_iter_ == len(model.history_) == 300
    train_rmse = np.array([h['train_rmse'] for h in model.history_])
    assert np.all(np.diff(train_rmse) <= 1e-12 * train_rmse[:-1])
    assert train_rmse[-1] < 0.97 * train_rmse[0]
    for arr in (model.S_, model.M_, model.P_):
        assert np.all(arr >= 0)
    assert np.linalg.norm(model.S_) == pytest.approx(2.0)
    patch_mean = PatchMeanPredictor().fit(*train.as_fit_args()).rmse(*test.as_fit_args())
    assert model.rmse(*test.as_fit_args()) < 0.98 * patch_mean
