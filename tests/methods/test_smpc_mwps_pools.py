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


def test_fixed_tightening_across_blocks_equals_the_prefix_maxima() -> None:
    """The tightening kept per N (each 4096-block's maximum, the first rows of N's own
    block) equals the prefix maxima over the whole list, for N inside, at and across block
    ends, asked in any order (the cache fills as chunks ask)."""
    from umpc_cli.core.synthesis.scenario import prefix_tightening

    d = design_function("smpc-mwps")(ch7_problem())
    ctrl = build_controller(d)
    k, B = 1, ctrl._BLOCK
    E = np.concatenate([ctrl._fixed_block(k, 1, b) for b in range(3)])  # whole blocks
    full = prefix_tightening(E, ctrl.C_t, ctrl.c_t)
    for asked in ([9000, 17], [B, B + 1, 1], [2 * B + 5, B - 1, 3 * B]):
        T = ctrl._tightening(k, np.array(asked))
        for i, N in enumerate(asked):
            np.testing.assert_array_equal(T[i], full[N - 1])


def test_fixed_rollouts_of_the_first_rows_equal_the_whole_blocks() -> None:
    """A block's first rows are formed alone (the estimation pool uses 1000 of 4096): the
    same rollouts as the whole block's, bit for bit."""
    d = design_function("smpc-mwps")(ch7_problem())
    ctrl = build_controller(d)
    for k, purpose, rows in ((0, 0, 1000), (3, 1, 17), (2, 0, 4096)):
        np.testing.assert_array_equal(ctrl._fixed_block(k, purpose, 0, rows),
                                      ctrl._fixed_block(k, purpose, 0)[:rows])
    np.testing.assert_array_equal(ctrl._fixed_samples(1, 1, 5000),
                                  np.concatenate([ctrl._fixed_block(1, 1, b)
                                                  for b in range(2)])[:5000])
