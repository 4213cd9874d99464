"""AC9 tube-tvcs design against a plain reference implementation of the same algorithm
(issue 26, item 2): medians of alternating runs in one process, one BLAS thread.

The reference is what the thesis's Table 3.1 asks for, written plainly: K and P by the
DARE, ``η_i = c_i + Kᵀd_i``, the minimal-RPI test (3.16) through the ε-outer set of
Raković et al. (``h(F, η) = (1 − α)⁻¹ Σ_{j<s} h(W, (A_Kʲ)ᵀη)``), X_f by the
Kolmanovsky–Gilbert iteration (every row of each step tested by one LP against the rows
kept so far, stop when a whole step is implied), the irredundant form by one LP per row,
and f, g (Remark 3.1). Its LPs are ``scipy.optimize.linprog(method="highs")``, one call
each, no warm start, no certificate. umpc's design does all of that plus the strict RPI
certificate, the explicit X_O polytope (figures) and every check of design.json.

    python benchmarks/ac9_xf.py               # medians and the ratio (target ≤ 0.5)
    python benchmarks/ac9_xf.py --reps 40
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from scipy.linalg import solve_discrete_are
from scipy.optimize import linprog
from threadpoolctl import threadpool_limits

from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

AC9 = Path(__file__).resolve().parents[1] / "configs" / "thesis" / "ch3_ex2_ac9.yaml"


class LinprogLP:
    """``max cᵀx s.t. A x ≤ b`` by one ``linprog`` call each (the plain way)."""

    def __init__(self, A: np.ndarray, b: np.ndarray) -> None:
        self.A, self.b = A, b.copy()

    def add_rows(self, A: np.ndarray, b: np.ndarray) -> None:
        self.A, self.b = np.vstack([self.A, A]), np.concatenate([self.b, b])

    def set_upper(self, i: int, value: float) -> None:
        self.b[i] = value

    def max(self, c: np.ndarray) -> float:
        fin = np.isfinite(self.b)
        r = linprog(-c, A_ub=self.A[fin], b_ub=self.b[fin], bounds=(None, None),
                    method="highs")
        if r.status == 3:
            return np.inf
        if r.status != 0:
            raise RuntimeError(f"linprog: {r.message}")
        return float(-r.fun)


class HighsLP:
    """The same LPs on one highspy model, warm-started (cost and bounds changed in place),
    unchecked: what a careful plain implementation does."""

    def __init__(self, A: np.ndarray, b: np.ndarray) -> None:
        import highspy

        self.hs = highspy
        self.h = highspy.Highs()
        self.h.setOptionValue("output_flag", False)
        self.h.setOptionValue("threads", 1)
        self.h.setOptionValue("presolve", "off")
        self.n = A.shape[1]
        inf = highspy.kHighsInf
        self.h.addVars(self.n, np.full(self.n, -inf), np.full(self.n, inf))
        self.h.changeObjectiveSense(highspy.ObjSense.kMaximize)
        self.add_rows(A, b)

    def add_rows(self, A: np.ndarray, b: np.ndarray) -> None:
        from scipy.sparse import csr_matrix

        S = csr_matrix(A)
        self.h.addRows(S.shape[0], np.full(S.shape[0], -self.hs.kHighsInf), b, S.nnz,
                       S.indptr[:-1].astype(np.int32), S.indices.astype(np.int32), S.data)

    def set_upper(self, i: int, value: float) -> None:
        inf = self.hs.kHighsInf
        self.h.changeRowBounds(i, -inf, inf if np.isinf(value) else value)

    def max(self, c: np.ndarray) -> float:
        self.h.changeColsCost(self.n, np.arange(self.n, dtype=np.int32), c)
        self.h.run()
        status = self.h.getModelStatus()
        if status == self.hs.HighsModelStatus.kUnbounded:
            return np.inf
        if status != self.hs.HighsModelStatus.kOptimal:
            raise RuntimeError(f"highspy: {status}")
        return float(self.h.getInfo().objective_function_value)


def reference_design(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, N: int,
                     x_max: float, u_max: float, w_radius: float, LP: type = LinprogLP
                     ) -> dict:
    """The plain tube-tvcs design of AC9 (Y = x_max·B∞ × u_max·B∞, W = w_radius·B₂)."""
    n, m = B.shape
    P = solve_discrete_are(A, B, Q, R)
    K = -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    A_K = A + B @ K
    eta = np.vstack([np.eye(n) / x_max, -np.eye(n) / x_max, K / u_max, -K / u_max])

    def h_W(rows: np.ndarray) -> np.ndarray:
        return w_radius * np.linalg.norm(np.atleast_2d(rows), axis=1)

    # (3.16) with the ε-outer minimal RPI set, ε = 1e-4 (Raković et al. 2005, Alg. 1)
    E = np.vstack([np.eye(n), -np.eye(n)])
    acc, Ai, eps = np.zeros(2 * n), np.eye(n), 1e-4
    for s in range(1, 1000):  # noqa: B007 - s is used after the loop
        acc += h_W(E @ Ai)
        Ai = Ai @ A_K
        alpha = float(np.max(h_W(Ai.T) / w_radius))  # A_Kˢ W ⊆ α W for the 2-norm ball
        if alpha <= eps / (eps + acc.max()):
            break
    h_F = sum(h_W(eta @ np.linalg.matrix_power(A_K, j)) for j in range(s)) / (1 - alpha)
    assert h_F.max() < 1.0, "(3.16) fails"
    # X_f: Kolmanovsky–Gilbert
    rows, rhs = [eta], [np.ones(eta.shape[0])]
    lp = LP(eta, rhs[0])
    M, shift = np.eye(n), np.zeros(eta.shape[0])
    for j in range(1, 200):  # noqa: B007 - j is used after the loop
        shift = shift + h_W(eta @ M)
        M = M @ A_K
        cand, c_rhs = eta @ M, 1.0 - shift
        new = [i for i in range(cand.shape[0]) if lp.max(cand[i]) > c_rhs[i] + 1e-9]
        if not new:
            break
        rows.append(cand[new])
        rhs.append(c_rhs[new])
        lp.add_rows(cand[new], c_rhs[new])
    Ak, bk = np.vstack(rows), np.concatenate(rhs)
    keep = np.ones(Ak.shape[0], dtype=bool)
    lp = LP(Ak, bk)
    for i in range(Ak.shape[0]):
        lp.set_upper(i, np.inf)
        if lp.max(Ak[i]) <= bk[i] + 1e-9:
            keep[i] = False
        else:
            lp.set_upper(i, bk[i])
    Hf = Ak[keep] / bk[keep, None]
    # f_(k,i) (3.18), g_i (3.20)
    f = np.zeros((N, eta.shape[0]))
    for k in range(1, N):
        f[k] = f[k - 1] + h_W(eta @ np.linalg.matrix_power(A_K, k - 1))
    g = sum(h_W(Hf @ np.linalg.matrix_power(A_K, j)) for j in range(N))
    return {"K": K, "X_f": Hf, "iterations": j, "f": f, "g": g}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=20)
    args = ap.parse_args()
    problem = load_problem(AC9)
    design = design_function("tube-tvcs")
    args_ref = (problem.A, problem.B, problem.Q, problem.R, problem.N, 500.0, 50.0, 1.0)
    engines = {"linprog": LinprogLP, "highspy": HighsLP}
    with threadpool_limits(limits=1):
        d = design(problem)  # warm-up
        refs = {k: reference_design(*args_ref, LP=v) for k, v in engines.items()}
        ours, xf = [], []
        plain: dict[str, list[float]] = {k: [] for k in engines}
        for _ in range(args.reps):  # alternate, so all see the same load
            t = time.perf_counter()
            d = design(problem)
            ours.append(time.perf_counter() - t)
            xf.append(d.timings_s["X_f (maximal RPI)"])
            for k, v in engines.items():
                t = time.perf_counter()
                refs[k] = reference_design(*args_ref, LP=v)
                plain[k].append(time.perf_counter() - t)
    mo = statistics.median(ours)
    print(f"AC9 tube-tvcs, {args.reps} alternating runs, medians (min) (1 BLAS thread)")
    print(f"  umpc design                    {1e3 * mo:8.1f} ms ({1e3 * min(ours):.1f})   (X_f "
          f"{1e3 * statistics.median(xf):.1f} ms, {d.sets['X_f'].n_facets} facets, "
          f"certified margin {d.sets_info['X_f']['certified_margin']:.2e})")
    for k, ref in refs.items():
        assert ref["X_f"].shape[0] == d.sets["X_f"].n_facets, f"reference ({k}): another X_f"
        mp = statistics.median(plain[k])
        print(f"  plain reference, {k:<8}      {1e3 * mp:8.1f} ms ({1e3 * min(plain[k]):.1f})"
              f"   ratio {mo / mp:5.2f}"
              f"   target ≤ 0.5: {'met' if mo / mp <= 0.5 else 'MISSED'}")


if __name__ == "__main__":
    main()
