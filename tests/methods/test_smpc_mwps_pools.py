"""The default ``fixed`` pools: the tightening uses exactly N_k scenarios of the pool."""

from __future__ import annotations

import numpy as np

from tests.methods.test_smpc_mwps import ch7_problem
from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.core.synthesis.scenario import project


def test_fixed_pool_tightening_is_the_max_over_the_first_n_k_scenarios() -> None:
    d = design_function("smpc-mwps")(ch7_problem())
    ctrl = build_controller(d)
    k = 2
    E = ctrl._fixed_samples(k, 1, 3000)
    H = project(E, ctrl.C)  # (N, L, n_c)
    # N_k at which the row-wise maximum of H is reached only by the second half of the list
    last = H.reshape(H.shape[0], -1).argmax(axis=0).max()
    N_k = np.array([int(last) + 1, 2482, 3000])
    T = ctrl._tightening(k, N_k)
    for i, N in enumerate(N_k):
        np.testing.assert_array_equal(T[i], H[:N].max(axis=0) + ctrl.c)
    half = H[: int(N_k[0]) // 2].max(axis=0) + ctrl.c
    assert np.any(T[0] > half)  # half the scenarios would give a smaller (unsafe) tightening
