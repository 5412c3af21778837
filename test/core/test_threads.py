# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""scipy's bundled BLAS is pinned to one thread during the solves and restored afterwards."""

import numpy as np
import pytest

from snet_ros.core import _solver, _threads


def test_the_context_pins_scipy_blas_to_one_thread_and_restores_it():
    controls = _threads._scipy_openblas_controls()
    if controls is None:
        pytest.skip('this scipy does not bundle its own OpenBLAS')
    get, put = controls
    before = get()
    put(2)
    try:
        with _threads.scipy_blas_single_threaded():
            assert get() == 1
        assert get() == 2
        with pytest.raises(RuntimeError):         # restored on the way out of an error too
            with _threads.scipy_blas_single_threaded():
                raise RuntimeError('boom')
        assert get() == 2
    finally:
        put(before)


def test_the_context_is_a_no_op_without_a_bundled_openblas(monkeypatch):
    asked = []

    def no_controls():
        asked.append(True)
        return None

    monkeypatch.setattr(_threads, '_scipy_openblas_controls', no_controls)
    with _threads.scipy_blas_single_threaded() as value:
        assert value is None
        assert asked == [True]      # it looked for the controls and found none
    with pytest.raises(RuntimeError, match='boom'):     # errors pass through unchanged
        with _threads.scipy_blas_single_threaded():
            raise RuntimeError('boom')
    assert len(asked) == 2


def test_the_joint_solver_runs_inside_the_context(monkeypatch):
    entered = []

    class Spy:
        def __enter__(self):
            entered.append(True)

        def __exit__(self, *exc):
            return False

    monkeypatch.setattr(_solver, 'scipy_blas_single_threaded', Spy)
    rng = np.random.default_rng(0)
    X, Y = rng.random((40, 16)), rng.random((40, 16))
    actions = np.repeat(np.arange(4), 10)
    data = _solver.prepare_data(X, Y, actions, 4)
    state = _solver.init_state(16, 4, 3, 2, rng)
    state.P = rng.random(state.P.shape)
    _solver.minimise_joint(state, data, 3)
    assert entered
