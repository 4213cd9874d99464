"""HiGHS QP backend: the last fallback of :class:`~umpc_cli.core.solvers.qp.DenseQP`.

The model ``min ½xᵀHx + gᵀx  s.t.  [b; l] ≤ [A; C] x ≤ [b; u]`` (free columns) is
passed once, with the Hessian as ``tril(H)`` in CSC and format ``kTriangular``; a solve
changes only the costs and the row bounds. HiGHS's convention is
``Hx + g = [A; C]ᵀ λ + s`` (row duals ``λ``, column duals ``s = 0`` for free columns),
so proxsuite's multipliers are ``(y, z) = −λ``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from umpc_cli.core.sets.lp import map_highs_status, new_highs, run_highs
from umpc_cli.core.solvers.proxsuite_qp import RawAnswer
from umpc_cli.core.status import SolveStatus


class HighsQP:
    """A HiGHS QP with fixed ``H, A, C``; ``solve(g, b, l, u)`` changes vectors only."""

    name = "highs"

    def __init__(
        self,
        H: np.ndarray | sp.spmatrix,
        A: np.ndarray | sp.spmatrix,
        C: np.ndarray | sp.spmatrix,
    ) -> None:
        import highspy

        n = H.shape[0]
        self.n, self.n_eq, self.n_in = n, A.shape[0], C.shape[0]
        m = self.n_eq + self.n_in
        inf = highspy.kHighsInf
        self._inf = inf
        M = sp.vstack([sp.csc_matrix(A, dtype=float), sp.csc_matrix(C, dtype=float)],
                      format="csc")
        model = highspy.HighsModel()
        lp = model.lp_
        lp.num_col_, lp.num_row_ = n, m
        lp.col_cost_ = np.zeros(n)
        lp.col_lower_ = np.full(n, -inf)
        lp.col_upper_ = np.full(n, inf)
        lp.row_lower_ = np.full(m, -inf)
        lp.row_upper_ = np.full(m, inf)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = M.indptr
        lp.a_matrix_.index_ = M.indices
        lp.a_matrix_.value_ = M.data
        Ht = sp.csc_matrix(sp.tril(sp.csc_matrix(H, dtype=float)))
        Ht.sort_indices()
        hess = model.hessian_
        hess.dim_ = n
        hess.format_ = highspy.HessianFormat.kTriangular
        hess.start_ = Ht.indptr
        hess.index_ = Ht.indices
        hess.value_ = Ht.data
        self.h = new_highs()
        self.h.passModel(model)
        self._cols = np.arange(n, dtype=np.int32)
        self._rows = np.arange(m, dtype=np.int32)

    def solve(
        self, g: np.ndarray, b: np.ndarray, l: np.ndarray, u: np.ndarray
    ) -> RawAnswer:
        """Change costs and row bounds, run HiGHS's QP solver, convert the duals."""
        h, inf = self.h, self._inf
        h.changeColsCost(self.n, self._cols, np.asarray(g, dtype=float))
        if self._rows.size:
            lo = np.concatenate((b, np.where(l > -np.inf, l, -inf)))
            up = np.concatenate((b, np.where(u < np.inf, u, inf)))
            h.changeRowsBounds(self._rows.size, self._rows, lo, up)
        run_highs(h)
        name = h.getModelStatus().name
        status = map_highs_status(name)
        iters = int(h.getInfo().qp_iteration_count)
        if status is not SolveStatus.OPTIMAL:
            return RawAnswer(status, None, None, None, iters, name)
        sol = h.getSolution()
        x = np.array(sol.col_value, dtype=float)
        lam = -np.array(sol.row_dual, dtype=float)
        if not sol.dual_valid:
            lam = None
        y = None if lam is None else lam[: self.n_eq]
        z = None if lam is None else lam[self.n_eq :]
        return RawAnswer(status, x, y, z, iters, name)
