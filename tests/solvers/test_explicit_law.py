"""Explicit laws beyond 2-D parameters (issue 25): the enumeration against an independent QP
solver (DAQP) at thousands of points, degenerate QPs, random small parametric QPs
(hypothesis), and the verification that gates every published law — which must fail on
each way a law can be wrong."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from umpc_cli.core.sets.sampling import hit_and_run
from umpc_cli.core.solvers.explicit import RegionCache
from umpc_cli.core.solvers.mpqp import CriticalRegion, _candidates, _facets, enumerate_regions
from umpc_cli.core.verification.explicit_law import verify_law

from .mpqp_cases import daqp_solve, mpc_qp


def independent_check(H, F, G, h, G_p, regions, points: np.ndarray) -> dict:  # noqa: ANN001
    """At each point: DAQP's answer vs. the law of the regions containing it (our own
    point location, no tolerance beyond 1e-9 relative)."""
    A = np.vstack([r.A for r in regions])
    b = np.concatenate([r.b for r in regions])
    starts = np.concatenate([[0], np.cumsum([r.A.shape[0] for r in regions])[:-1]])
    out = {"feasible": 0, "uncovered": 0, "wrong": 0, "outside": 0, "worst": 0.0}
    for th in points:
        m = np.maximum.reduceat((A @ th - b) / (1 + np.abs(b)), starts)
        inside = np.flatnonzero(m <= 1e-9)
        x = daqp_solve(H, F @ th, G, h - G_p @ th)
        if x is None:
            out["outside"] += int(np.any(m < -1e-7))
            continue
        out["feasible"] += 1
        if not inside.size:
            out["uncovered"] += 1
            continue
        for k in inside:  # every region containing θ must give the optimizer
            err = np.abs(regions[k].D @ th + regions[k].e - x).max() / (1 + np.abs(x).max())
            out["worst"] = max(out["worst"], err)
            out["wrong"] += int(err > 1e-7)
    return out


def points_of(G, h, G_p, lo, hi, n: int, seed: int) -> np.ndarray:  # noqa: ANN001
    rng = np.random.default_rng(seed)
    box = rng.uniform(3 * lo, 3 * hi, size=(n, lo.size))
    return np.vstack([box, hit_and_run(G, h, G_p, n, rng)])


CASES = [  # (n_θ, n_u, N, degenerate)
    (3, 1, 2, False),
    (3, 2, 2, True),
    (4, 2, 1, False),
    (4, 1, 2, True),
    (6, 1, 1, False),
    (3, 3, 1, True),
]


@pytest.mark.parametrize(("n", "m", "N", "degenerate"), CASES)
def test_law_equals_an_independent_qp_solver(n: int, m: int, N: int, degenerate: bool) -> None:
    H, F, G, h, G_p, lo, hi = mpc_qp(n, m, N, seed=10 * n + m, degenerate=degenerate)
    en = enumerate_regions(H, F, G, h, G_p, max_seconds=300)
    assert en.complete and len(en.regions) > 5
    res = independent_check(H, F, G, h, G_p, en.regions,
                            points_of(G, h, G_p, lo, hi, 1500, seed=n + m))
    assert res["feasible"] > 300
    assert res["uncovered"] == 0 and res["wrong"] == 0 and res["outside"] == 0, res
    ver = verify_law(H, F, G, h, G_p, en.regions, samples=1000, seed=1)
    assert ver.ok, ver.failed


@pytest.mark.slow
@pytest.mark.parametrize(("n", "m", "N", "degenerate"), [(5, 2, 2, True), (6, 1, 2, False),
                                                         (6, 2, 1, True)])
def test_law_equals_an_independent_qp_solver_larger(n: int, m: int, N: int,
                                                    degenerate: bool) -> None:
    H, F, G, h, G_p, lo, hi = mpc_qp(n, m, N, seed=10 * n + m, degenerate=degenerate)
    en = enumerate_regions(H, F, G, h, G_p, max_seconds=900)
    assert en.complete and len(en.regions) > 100
    res = independent_check(H, F, G, h, G_p, en.regions,
                            points_of(G, h, G_p, lo, hi, 3000, seed=n + m))
    assert res["uncovered"] == 0 and res["wrong"] == 0 and res["outside"] == 0, res
    assert verify_law(H, F, G, h, G_p, en.regions, samples=2000, seed=1).ok


@st.composite
def small_mpqp(draw: st.DrawFn) -> tuple[np.ndarray, ...]:
    """A random parametric QP: H ≻ 0, n_d ∈ 1..3, n_θ ∈ 2..3, 4..9 rows, bounded parameters
    (a box on θ through G_p with G = 0 rows), possibly with a duplicated row."""
    seed = draw(st.integers(0, 10_000))
    nd, nt = draw(st.integers(1, 3)), draw(st.integers(2, 3))
    m = draw(st.integers(3, 7))
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(nd, nd))
    H = M @ M.T + 0.5 * np.eye(nd)
    F = rng.normal(size=(nd, nt))
    G = rng.normal(size=(m, nd))
    G_p = rng.normal(size=(m, nt))
    h = rng.uniform(0.2, 1.5, size=m)
    G = np.vstack([G, np.zeros((2 * nt, nd))])
    G_p = np.vstack([G_p, np.eye(nt), -np.eye(nt)])
    h = np.concatenate([h, np.full(2 * nt, 2.0)])
    if draw(st.booleans()):
        G, G_p, h = np.vstack([G, G[:1]]), np.vstack([G_p, G_p[:1]]), np.r_[h, h[:1]]
    return H, F, G, h, G_p, seed


@settings(max_examples=12, deadline=None)
@given(small_mpqp())
def test_random_parametric_qps_match_daqp(case: tuple[np.ndarray, ...]) -> None:
    H, F, G, h, G_p, seed = case
    en = enumerate_regions(H, F, G, h, G_p, max_seconds=60)
    assert en.unresolved_facets == 0
    if not en.regions:  # no feasible parameter at all: DAQP agrees everywhere
        th = np.random.default_rng(seed).uniform(-2, 2, size=(50, F.shape[1]))
        assert all(daqp_solve(H, F @ t, G, h - G_p @ t) is None for t in th)
        return
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-2.5, 2.5, size=(400, F.shape[1]))
    res = independent_check(H, F, G, h, G_p, en.regions, pts)
    assert res["uncovered"] == 0 and res["wrong"] == 0 and res["outside"] == 0, res


# --- the verification bites: each way a law can be wrong is caught ----------------------


@pytest.fixture(scope="module")
def law3() -> tuple:
    H, F, G, h, G_p, lo, hi = mpc_qp(3, 1, 2, seed=31)
    en = enumerate_regions(H, F, G, h, G_p)
    assert en.complete
    return H, F, G, h, G_p, en.regions


def _failed(law3: tuple, regions: list) -> set[str]:
    H, F, G, h, G_p, _ = law3
    ver = verify_law(H, F, G, h, G_p, regions, samples=600, seed=2)
    return {c.name for c in ver.checks if not c.ok}


def test_a_correct_law_passes_every_check(law3: tuple) -> None:
    H, F, G, h, G_p, regions = law3
    ver = verify_law(H, F, G, h, G_p, regions, samples=1500, seed=2)
    assert ver.ok and ver.feasible_samples > 100 and ver.uncovered_fraction_bound < 0.05
    assert ver.as_dict()["checks"][0]["name"] == "KKT law"


def _largest(regions: list) -> int:
    return int(np.argmax([r.radius for r in regions]))


def test_a_region_that_lost_a_row_is_refused(law3: tuple) -> None:
    """The bug of issue 25: a defining row dropped, the region reaches past its critical
    region (into neighbours, or outside the feasible set)."""
    regions = list(law3[5])
    k = _largest(regions)
    r = regions[k]
    for i in range(min(3, r.A.shape[0])):
        keep = np.delete(np.arange(r.A.shape[0]), i)
        regions[k] = dataclasses.replace(r, A=r.A[keep], b=r.b[keep])
        failed = _failed(law3, regions)
        assert "region ⊆ critical region" in failed, i


def test_a_wrong_law_is_refused(law3: tuple) -> None:
    regions = list(law3[5])
    k = _largest(regions)
    regions[k] = dataclasses.replace(regions[k], e=regions[k].e + 1e-6)
    assert {"KKT law", "law = QP"} <= _failed(law3, regions)


def test_a_missing_region_is_a_coverage_failure(law3: tuple) -> None:
    regions = list(law3[5])
    del regions[_largest(regions)]
    assert "coverage" in _failed(law3, regions)


def test_overlapping_regions_are_a_partition_failure(law3: tuple) -> None:
    regions = list(law3[5])
    regions.append(regions[_largest(regions)])
    assert _failed(law3, regions) == {"partition"}


def test_a_region_reaching_outside_the_feasible_set_is_refused(law3: tuple) -> None:
    """Shift the largest region by its own radius: it leaves its critical region; points
    near the feasible set's boundary may also lie outside."""
    regions = list(law3[5])
    k = _largest(regions)
    r = regions[k]
    regions[k] = dataclasses.replace(r, b=r.b + 0.5 * r.radius)
    assert "region ⊆ critical region" in _failed(law3, regions)


# --- the pieces of the fix --------------------------------------------------------------


def _cube(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.vstack([np.eye(n), -np.eye(n)]), np.ones(2 * n)


def test_a_facet_beside_a_nearly_parallel_row_is_kept() -> None:
    """The cause of issue 25: with full norms, a facet next to a row tilted by 1e-6 had
    a Chebyshev radius ~1e-6 · (distance) ≈ 0 and its row was dropped; with the norms
    projected onto the facet's hyperplane both rows are facets."""
    A, b = _cube(3)
    tilt = np.array([1.0, 1e-6, 0.0])
    A = np.vstack([A, tilt / np.linalg.norm(tilt)])
    b = np.r_[b, 1.0 + 1e-9]
    reg = CriticalRegion((), A, b, np.zeros((1, 3)), np.zeros(1), np.zeros(3), 1.0)
    rows, facets = _facets(reg)
    assert 0 in rows and {i for i, _ in facets} >= {0, 1, 2, 3, 4, 5}


def test_duplicated_rows_keep_one_copy_and_the_facet() -> None:
    A, b = _cube(3)
    A, b = np.vstack([A, A[:1]]), np.r_[b, b[:1]]
    cand = _candidates(A, b)
    assert len(cand) == 6 and (0 in cand) != (6 in cand)
    reg = CriticalRegion((), A, b, np.zeros((1, 3)), np.zeros(1), np.zeros(3), 1.0)
    rows, facets = _facets(reg)
    assert len(rows) == 6 and len(facets) == 6


def test_a_row_cutting_off_a_sliver_is_kept() -> None:
    """Only a row implied by the others may be dropped: one cutting 1e-8 off a corner stays."""
    A, b = _cube(3)
    c = np.ones(3) / np.sqrt(3.0)
    A, b = np.vstack([A, c]), np.r_[b, np.sqrt(3.0) - 1e-8]
    reg = CriticalRegion((), A, b, np.zeros((1, 3)), np.zeros(1), np.zeros(3), 1.0)
    rows, _ = _facets(reg)
    assert 6 in rows
    A2, b2 = np.vstack([A[:6], c]), np.r_[b[:6], np.sqrt(3.0) + 1e-3]  # misses the cube
    reg2 = CriticalRegion((), A2, b2, np.zeros((1, 3)), np.zeros(1), np.zeros(3), 1.0)
    assert 6 not in _facets(reg2)[0]


def test_law_of_nearly_dependent_active_rows_is_accurate() -> None:
    """The QR form keeps the law's KKT residual at rounding level where M = G_𝒜H⁻¹G_𝒜ᵀ is
    ill-conditioned (cond ≈ 1e9), and equals the textbook formula where it is not."""
    rng = np.random.default_rng(0)
    nd, nt = 6, 3
    Mh = rng.normal(size=(nd, nd))
    H = Mh @ Mh.T + np.eye(nd)
    F, G_p = rng.normal(size=(nd, nt)), rng.normal(size=(3, nt))
    G = rng.normal(size=(3, nd))
    h = rng.uniform(1, 2, size=3)
    Hi = np.linalg.inv(H)
    reg = RegionCache(H, F, G, h, G_p).build((0, 1, 2))
    L = np.linalg.solve(G @ Hi @ G.T, G_p - G @ Hi @ F)
    assert np.allclose(reg.D, -Hi @ (F + G.T @ L), atol=1e-12)
    G[2] = G[1] + 1e-4 * rng.normal(size=nd)  # nearly dependent
    reg = RegionCache(H, F, G, h, G_p).build((0, 1, 2))
    assert reg is not None
    stat = H @ reg.D + F + G.T @ reg.L
    act = G @ reg.D + G_p
    # relative to the terms' size: λ itself is ill-determined (|L| ~ 1e4 here)
    assert np.abs(stat).max() / (1 + np.abs(G.T @ reg.L).max()) < 1e-10
    assert np.abs(act).max() < 1e-10
    Mi = np.linalg.inv(G @ Hi @ G.T)  # the textbook formula loses ~cond(M) ε
    D_old = -Hi @ (F + G.T @ (Mi @ (G_p - G @ Hi @ F)))
    assert np.abs(G @ D_old + G_p).max() > 1000 * np.abs(act).max()  # 2e-7 vs 5e-12


def test_a_theta_independent_row_violated_everywhere_empties_the_region() -> None:
    """A copy of an active row with a smaller right-hand side makes the active set's
    critical region empty (its row is 0·θ ≤ −δ); it used to be dropped as a zero row and
    the region declared all of θ-space."""
    H = np.eye(1)
    F = np.array([[1.0, 0.0]])
    G = np.array([[1.0], [1.0], [0.0], [0.0], [0.0], [0.0]])
    G_p = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    h = np.array([0.5, 0.5 - 1e-6, 1.0, 1.0, 1.0, 1.0])
    from umpc_cli.core.solvers.mpqp import MPQP

    mp = MPQP(H, F, G, h, G_p)
    assert mp.region((0,), np.array([-0.9, 0.0])) is None  # row 1 is tighter
    assert mp.region((1,), np.array([-0.9, 0.0])) is not None
    en = enumerate_regions(H, F, G, h, G_p)
    res = independent_check(H, F, G, h, G_p, en.regions,
                            np.random.default_rng(0).uniform(-1, 1, size=(500, 2)))
    assert res["wrong"] == 0 and res["uncovered"] == 0


def test_a_duplicated_active_row_still_gives_its_region() -> None:
    """Both copies of a constraint active (the solver splits the multiplier) is a dependent
    active set with no region; its independent part is the region (found by hypothesis:
    the enumeration returned no region at all, as 'unresolved')."""
    from umpc_cli.core.solvers.mpqp import _independent

    G = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [2.0, 0.0]])
    assert _independent((0, 1, 2, 3), G) == (0, 1)
    H = np.eye(1)
    F = np.array([[1.0, 0.0]])
    G = np.array([[-1.0], [-1.0], [0.0], [0.0], [0.0], [0.0]])
    G_p = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    h = np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0])  # d ≥ θ₁ twice, |θ| ≤ 1
    en = enumerate_regions(H, F, G, h, G_p)
    assert en.complete and len(en.regions) >= 2
    res = independent_check(H, F, G, h, G_p, en.regions,
                            np.random.default_rng(1).uniform(-1, 1, size=(400, 2)))
    assert res["uncovered"] == 0 and res["wrong"] == 0


@pytest.mark.parametrize("seed", range(6))
def test_vertex_facets_agree_with_the_lp_facets(seed: int) -> None:
    """The region's vertices (Qhull) drop only implied rows and cross every facet the LPs
    find (a copy of a row may stand for it), on polytopes with copies, nearly parallel
    rows, a sliver and rows through a vertex."""
    from umpc_cli.core.sets.lp import solve_lp
    from umpc_cli.core.solvers.mpqp import _hull_facets, _lp_facets

    rng = np.random.default_rng(seed)
    n = 3 + seed % 2
    A = rng.normal(size=(30, n))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    b = rng.uniform(0.5, 1.5, size=30)
    from scipy.spatial import HalfspaceIntersection

    V = HalfspaceIntersection(np.hstack([A, -b[:, None]]), _chebyshev_of(A, b)[0]).intersections
    v = V[np.argmax(V @ rng.normal(size=n))]  # a vertex: a row through it alone
    through = A[np.abs(A @ v - b) <= 1e-9].sum(axis=0)
    tilt = A[0] + 1e-6 * rng.normal(size=n)
    extra = np.vstack([A[:2], tilt / np.linalg.norm(tilt), through / np.linalg.norm(through)])
    A = np.vstack([A, extra])
    b = np.r_[b, b[:2], b[0] + 1e-9, extra[3] @ v]
    ball = _chebyshev_of(A, b)
    reg = CriticalRegion((), A, b, np.zeros((1, n)), np.zeros(1), ball[0], ball[1])
    got = _hull_facets(reg, (-10 * np.ones(n), 10 * np.ones(n)))
    assert got is not None
    rows, facets = got
    for i in set(range(len(b))) - set(rows):  # every dropped row is implied by the kept
        r = solve_lp(A[i], A[rows], b[rows], maximize=True)
        assert r.ok and r.value <= b[i] + 1e-9
    key = {i: tuple(np.round(np.r_[A[i], b[i]], 9)) for i in range(len(b))}
    lp_rows, lp_facets = _lp_facets(A, b, list(range(len(b))))
    assert {key[i] for i, _ in lp_facets} == {key[i] for i, _ in facets}
    for i, c in facets:  # each crossing point lies on its facet, inside the others
        assert abs(A[i] @ c - b[i]) <= 1e-9 and np.all(A @ c <= b + 1e-9)


def _chebyshev_of(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    from umpc_cli.core.solvers.mpqp import _chebyshev

    ball = _chebyshev(A, b)
    assert ball is not None
    return ball


def test_the_point_index_finds_what_a_scan_finds() -> None:
    """The stacked, appended and compacted point index equals a region-by-region scan,
    also where most regions have their box (then only those holding θ are tested)."""
    from umpc_cli.core.solvers.mpqp import _Index

    rng = np.random.default_rng(3)
    index, regs = _Index(3), []
    for k in range(300):
        c = rng.uniform(-5, 5, size=3)
        G = rng.normal(size=(20, 3))  # rows implied by the box: reducing keeps the set
        A = np.vstack([np.eye(3), -np.eye(3), G])
        b = np.r_[c + 0.3, 0.3 - c, G @ c + 0.3 * np.abs(G).sum(axis=1) + rng.uniform(size=20)]
        reg = CriticalRegion((k,), A, b, np.zeros((1, 3)), np.zeros(1), c, 0.1)
        regs.append(reg)
        index.add(reg)
        if k % 7:
            regs[k] = dataclasses.replace(reg, A=A[:6], b=b[:6])
            index.reduced(k, regs[k], (c - 0.3, c + 0.3) if k % 3 else None)  # its box
    assert index._rows < sum(26 if k % 7 == 0 else 6 for k in range(300)) * 2  # compacted
    P = rng.uniform(-6, 6, size=(1000, 3))
    scan = np.array([any(np.all(r.A @ p <= r.b) for r in regs) for p in P])
    assert scan.sum() > 30 and np.array_equal(index.find_many(P), scan)
    assert all(index.find(p) == s for p, s in zip(P[:300], scan[:300], strict=True))
    assert all(index.holds(k, regs[k].centre) for k in range(300))


def _vehicle_region_256() -> tuple[tuple[np.ndarray, ...], CriticalRegion]:
    """Region 256 of the vehicle's law at N = 5 (configs/examples/vehicle_lateral.yaml,
    tube-tvcs; tests/data/vehicle_n5_regions.npz): active set (18, 64), cond 3.9, whose two
    multiplier rows have one normal and right-hand sides 8.7e-8 apart."""
    z = np.load(Path(__file__).resolve().parents[1] / "data" / "vehicle_n5_regions.npz")
    qp = tuple(z[k] for k in ("H", "F", "G", "h", "G_p"))
    reg = CriticalRegion(tuple(int(i) for i in z["active"]), z["A"], z["b"], z["D"], z["e"],
                         z["centre"], float(z["radius"]), z["kind"])
    return qp, reg


def test_a_region_keeping_the_tighter_of_two_parallel_rows_verifies() -> None:
    """The vehicle's law failed 'region ⊆ critical region' by a multiplier deficit of 7.5e-9
    (1.5e-7 unscaled) in this region, although the region keeps λ₂ ≥ 0 as a row: HiGHS
    ended on the parallel row λ₁ ≥ 0, 8.7e-8 looser, and the certified bound used it. The
    bound now swaps a row for its tightest copy; dropping the λ₂ row (a region reaching
    past its critical region by that sliver) is still refused."""
    from umpc_cli.core.verification.explicit_law import LAW_TOL, _exact

    (H, F, G, h, G_p), reg = _vehicle_region_256()
    _, excess, deficit, _ = _exact(H, F, G, h, G_p, [reg])
    assert excess[0] <= LAW_TOL and deficit[0] <= 1e-12, (excess, deficit)
    keep = reg.kind != -2  # the tighter multiplier row
    wider = dataclasses.replace(reg, A=reg.A[keep], b=reg.b[keep], kind=reg.kind[keep])
    _, _, deficit, _ = _exact(H, F, G, h, G_p, [wider])
    assert deficit[0] > LAW_TOL, deficit


def test_a_thin_regions_ball_lies_inside_it() -> None:
    """Region (5, 9, 13, 30) of the vehicle's law at N = 5 (tests/data/vehicle_n5_regions.npz,
    its rows before reduction) is 4e-9 thin: HiGHS's Chebyshev centre (tolerance 1e-7) lay
    4.9e-8 outside it, so the verification found that centre in no region ('coverage'
    failed). The ball returned is inside every row, its radius the least slack."""
    from umpc_cli.core.solvers.mpqp import _chebyshev

    z = np.load(Path(__file__).resolve().parents[1] / "data" / "vehicle_n5_regions.npz")
    A, b = z["thin_A"], z["thin_b"]
    c, r = _chebyshev(A, b)
    slack = b - A @ c
    assert 1e-9 < r <= slack.min() + 1e-15, (r, slack.min())
