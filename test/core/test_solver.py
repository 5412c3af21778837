# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""The SNet solver's pieces: gradients, steps, gauge, against independent computations."""

import numpy as np
import pytest

from snet_ros.core import _solver


def _problem(seed=0, n_per=6, n_pixels=16, n_actions=5, ns=4, nm=3):
    rng = np.random.default_rng(seed)
    actions = np.repeat(np.arange(n_actions), n_per)
    X = rng.random((actions.size, n_pixels))
    Y = rng.random((actions.size, n_pixels))
    data = _solver.prepare_data(X, Y, actions, n_actions, dtype=np.float64)
    state = _solver.init_state(n_pixels, n_actions, ns, nm, rng, s_norm=2.0, m_norm=2.0)
    state.P = rng.random((nm, ns, ns))
    return data, state, (X, Y, actions)


def _direct_loss(S, M, P, X, Y, actions):
    """1/2 sum_n ||S^T P^{a_n} S x_n - y_n||^2 with an explicit loop over samples."""
    total = 0.0
    for x, y, a in zip(X, Y, actions):
        Pa = np.tensordot(M[a], P, axes=1)
        total += 0.5 * np.sum((S.T @ Pa @ S @ x - y) ** 2)
    return total


def _finite_difference(f, x, eps=1e-6):
    grad = np.zeros_like(x)
    for idx in np.ndindex(x.shape):
        step = np.zeros_like(x)
        step[idx] = eps
        grad[idx] = (f(x + step) - f(x - step)) / (2 * eps)
    return grad


def test_loss_from_statistics_equals_the_per_sample_loss():
    data, st, (X, Y, actions) = _problem()
    A, B = _solver.code_stats(st.S, data)
    G = st.S @ st.S.T
    Pa = _solver.action_predictors(st.M, st.P)
    direct = _direct_loss(st.S, st.M, st.P, X, Y, actions)
    assert _solver.loss_from_stats(G, Pa, A, B, data.yy) == pytest.approx(direct, rel=1e-10)
    assert _solver.loss_and_grad_S(st.S, Pa, data)[0] == pytest.approx(direct, rel=1e-10)


def test_gradient_of_S_matches_finite_differences():
    data, st, (X, Y, actions) = _problem(1)
    Pa = _solver.action_predictors(st.M, st.P)
    _, grad = _solver.loss_and_grad_S(st.S, Pa, data)
    numeric = _finite_difference(lambda S: _direct_loss(S, st.M, st.P, X, Y, actions), st.S)
    np.testing.assert_allclose(grad, numeric, rtol=1e-5, atol=1e-6)


def test_gradients_of_P_and_M_match_finite_differences():
    data, st, (X, Y, actions) = _problem(2)
    A, B = _solver.code_stats(st.S, data)
    G = st.S @ st.S.T
    gP = _solver.grad_P(st.P, st.M, G, A, B)
    gM = _solver.grad_M(st.M, st.P, G, A, B)
    nP = _finite_difference(lambda P: _direct_loss(st.S, st.M, P, X, Y, actions), st.P)
    nM = _finite_difference(lambda M: _direct_loss(st.S, M, st.P, X, Y, actions), st.M)
    np.testing.assert_allclose(gP, nP, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(gM, nM, rtol=1e-5, atol=1e-6)


def test_P_lipschitz_constant_is_the_exact_top_curvature():
    data, st, _ = _problem(3)
    A, B = _solver.code_stats(st.S, data)
    G = st.S @ st.S.T
    nm, ns = st.P.shape[:2]
    K = np.einsum('aj,ak,ars->jrks', st.M, st.M, A).reshape(nm * ns, nm * ns)
    lip = np.linalg.eigvalsh(K)[-1] * np.linalg.eigvalsh(G)[-1]
    rng = np.random.default_rng(0)
    base = _solver.grad_P(np.zeros_like(st.P), st.M, G, A, B)
    D = rng.standard_normal(st.P.shape)
    for _ in range(500):   # power iteration on the Hessian, an independent route to lambda_max
        HD = _solver.grad_P(D, st.M, G, A, B) - base
        curvature = np.sum(D * HD) / np.sum(D * D)
        D = HD / np.linalg.norm(HD)
    assert curvature <= lip * (1 + 1e-9)
    assert curvature == pytest.approx(lip, rel=1e-3)


@pytest.mark.parametrize('block', ['P', 'M', 'S', 'S_plain'])
def test_each_block_step_descends_and_keeps_parameters_nonnegative(block):
    data, st, _ = _problem(4)
    A, B = _solver.code_stats(st.S, data)
    G = st.S @ st.S.T
    loss0 = _solver.loss_from_stats(G, _solver.action_predictors(st.M, st.P), A, B, data.yy)
    if block == 'P':
        st.P = _solver.solve_P(st.P, st.M, G, A, B, data.yy, 20)
    elif block == 'M':
        st.M = _solver.solve_M(st.M, st.P, G, A, B, 20)
    elif block == 'S':
        _solver.minimise_S(st, _solver.action_predictors(st.M, st.P), data, 5)
    else:
        _solver.step_S(st, _solver.action_predictors(st.M, st.P), data, 5)
    A, B = _solver.code_stats(st.S, data)
    G = st.S @ st.S.T
    loss1 = _solver.loss_from_stats(G, _solver.action_predictors(st.M, st.P), A, B, data.yy)
    assert loss1 < loss0
    for arr in (st.S, st.M, st.P):
        assert np.all(arr >= 0)


def test_gauge_rescaling_keeps_the_predictions_and_fixes_the_norms():
    data, st, (X, Y, actions) = _problem(5)
    S, M, P = st.S.copy(), st.M.copy(), st.P.copy()
    start = _direct_loss(S, M, P, X, Y, actions)
    # The model's gauge: S -> cS with P -> P / c^2 and M -> dM with P -> P / d predict the same.
    assert _direct_loss(5.0 * S, 0.5 * M, P / 25.0 / 0.5, X, Y, actions) == pytest.approx(
        start, rel=1e-10)
    # An uncompensated scaling changes the predictions; gauge_S / gauge_M then fix the norms
    # and compensate in P, so the predictions of the scaled model are kept.
    st.S *= 3.7
    st.M *= 0.3
    scaled = _direct_loss(st.S, st.M, st.P, X, Y, actions)
    assert abs(scaled - start) > 0.01 * start
    _solver.gauge_S(st.S, st.P, 2.0)
    _solver.gauge_M(st.M, st.P, 2.0)
    assert np.linalg.norm(st.S) == pytest.approx(2.0)
    assert np.linalg.norm(st.M) == pytest.approx(2.0)
    assert _direct_loss(st.S, st.M, st.P, X, Y, actions) == pytest.approx(scaled, rel=1e-10)
    # A compensated scaling of the start (norms 2) is undone exactly.
    st.S, st.M, st.P = 5.0 * S, 0.5 * M, P / 12.5
    _solver.gauge_S(st.S, st.P, 2.0)
    _solver.gauge_M(st.M, st.P, 2.0)
    np.testing.assert_allclose(st.S, S)
    np.testing.assert_allclose(st.M, M)
    np.testing.assert_allclose(st.P, P)


def test_partition_start_puts_each_pixel_in_one_field():
    rng = np.random.default_rng(0)
    st = _solver.init_state(225, 81, 9, 9, rng, noise=0.0, s_norm=3.0, m_norm=9.0)
    assert np.all(np.count_nonzero(st.S, axis=0) == 1)
    assert np.all(np.count_nonzero(st.M, axis=1) == 1)


def test_joint_gradients_match_the_block_gradients():
    data, st, _ = _problem(6)
    A, B = _solver.code_stats(st.S, data)
    G = st.S @ st.S.T
    loss, gS, gM, gP = _solver.loss_and_grads(st.S, st.M, st.P, data)
    Pa = _solver.action_predictors(st.M, st.P)
    ref_loss, ref_gS = _solver.loss_and_grad_S(st.S, Pa, data)
    assert loss == pytest.approx(ref_loss, rel=1e-12)
    np.testing.assert_allclose(gS, ref_gS, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(gP, _solver.grad_P(st.P, st.M, G, A, B), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(gM, _solver.grad_M(st.M, st.P, G, A, B), rtol=1e-10, atol=1e-10)


def test_unequal_action_segments_give_the_same_loss_and_gradients():
    rng = np.random.default_rng(7)
    actions = np.array([0, 0, 0, 1, 2, 2, 4, 4, 4, 4, 4])       # action 3 unseen
    X, Y = rng.random((actions.size, 16)), rng.random((actions.size, 16))
    data = _solver.prepare_data(X, Y, actions, 5, dtype=np.float64)
    st = _solver.init_state(16, 5, 4, 3, rng, s_norm=2.0, m_norm=2.0)
    st.P = rng.random((3, 4, 4))
    loss, gS, gM, gP = _solver.loss_and_grads(st.S, st.M, st.P, data)
    assert loss == pytest.approx(_direct_loss(st.S, st.M, st.P, X, Y, actions), rel=1e-10)
    nM = _finite_difference(lambda M: _direct_loss(st.S, M, st.P, X, Y, actions), st.M)
    nP = _finite_difference(lambda P: _direct_loss(st.S, st.M, P, X, Y, actions), st.P)
    np.testing.assert_allclose(gM, nM, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(gP, nP, rtol=1e-5, atol=1e-6)


def test_float32_images_give_the_float64_loss_and_gradient_closely():
    data64, st, (X, Y, actions) = _problem(8, n_per=40)
    data32 = _solver.prepare_data(X, Y, actions, 5, dtype=np.float32)
    assert data32.ZT.dtype == np.float32
    Pa = _solver.action_predictors(st.M, st.P)
    l64, g64 = _solver.loss_and_grad_S(st.S, Pa, data64)
    l32, g32 = _solver.loss_and_grad_S(st.S, Pa, data32)
    assert l32 == pytest.approx(l64, rel=1e-5)
    np.testing.assert_allclose(g32, g64, rtol=1e-4, atol=1e-4 * np.abs(g64).max())


def test_joint_step_descends_and_keeps_parameters_nonnegative():
    data, st, (X, Y, actions) = _problem(9)
    before = _direct_loss(st.S, st.M, st.P, X, Y, actions)
    loss = _solver.minimise_joint(st, data, 10)
    after = _direct_loss(st.S, st.M, st.P, X, Y, actions)
    assert after == pytest.approx(loss, rel=1e-9)
    assert after < before
    for arr in (st.S, st.M, st.P):
        assert np.all(arr >= 0)


def test_lanczos_lipschitz_of_K_matches_the_dense_one():
    rng = np.random.default_rng(10)
    nm, ns, n_actions = 12, 90, 6                      # nm * ns > 1000 takes the Lanczos path
    M = rng.random((n_actions, nm))
    codes = rng.random((n_actions, 30, ns))
    A = np.matmul(codes.transpose(0, 2, 1), codes)
    K = np.einsum('aj,ak,ars->jrks', M, M, A).reshape(nm * ns, nm * ns)
    dense = np.linalg.eigvalsh(K)[-1]
    lip = _solver._lipschitz_K(M, A)
    assert dense <= lip <= dense * 1.002


def test_per_action_M_hessians_match_the_trace_formula():
    data, st, _ = _problem(11)
    A, _ = _solver.code_stats(st.S, data)
    G = st.S @ st.S.T
    H = _solver._hessians_M(st.P, G, A)
    assert H.shape == (A.shape[0], st.P.shape[0], st.P.shape[0])
    for a in range(A.shape[0]):
        for j in range(st.P.shape[0]):
            for k in range(st.P.shape[0]):
                expected = np.trace(G @ st.P[j] @ A[a] @ st.P[k].T)
                assert H[a, j, k] == pytest.approx(expected, rel=1e-10)


def test_images_are_stored_once_transposed_and_contiguous():
    data, _, (X, Y, actions) = _problem(8, n_per=10)
    assert data.ZT.flags.c_contiguous and data.ZT.shape == (X.shape[1], 2 * X.shape[0])
    order = np.argsort(actions, kind='stable')
    np.testing.assert_allclose(data.X, X[order])
    np.testing.assert_allclose(data.Y, Y[order])
    np.testing.assert_allclose(data.ZT.T, np.vstack([X[order], Y[order]]) - data.mean)
