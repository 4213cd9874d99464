"""Every ✓ passes on a margin ≥ 0, never on a tolerance in the unsafe direction."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.sets.invariant import RPICertificate, certify_rpi
from umpc_cli.core.synthesis import tube
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.errors import AssumptionError
from umpc_cli.spec import load_problem

THESIS = Path(__file__).resolve().parents[2] / "configs" / "thesis"


@pytest.mark.parametrize("config", ["ch3_ex1_double_integrator", "ch3_ex2_ac9"])
def test_x_f_is_strictly_rpi(config: str) -> None:
    """The claimed X_f passes a fresh certificate with every facet margin ≥ 0 (AC9 needs
    max_rpi's δ-tightening: its plain iteration leaves a margin of −4.5e-13)."""
    d = design_function("tube-tvcs")(load_problem(THESIS / f"{config}.yaml"))
    A_K = d.problem.A + d.problem.B @ d.K
    cert = certify_rpi(A_K, d.sets["X_f"], d.problem.W)
    assert cert.worst >= 0.0
    assert d.sets_info["X_f"]["certified_margin"] >= 0.0


@pytest.mark.parametrize("defect", [-1e-12, -1e-4])
def test_x_f_check_fails_on_any_negative_margin(defect: float,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    real = tube.max_rpi

    def worse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        res = real(*args, **kwargs)
        return replace(res, certificate=RPICertificate(
            np.minimum(res.certificate.margins, defect)))

    monkeypatch.setattr(tube, "max_rpi", worse)
    with pytest.raises(AssumptionError, match="X_f robustly positively invariant"):
        design_function("tube-tvcs")(load_problem(THESIS / "ch3_ex1_double_integrator.yaml"))


EXAMPLES = THESIS.parent / "examples"


@pytest.mark.parametrize(("config", "method"), [
    (THESIS / "ch3_ex1_double_integrator.yaml", "tube-rigid"),
    (THESIS / "ch3_ex1_double_integrator.yaml", "tube-mayne-langson"),
    (EXAMPLES / "cart3.yaml", "tube-rigid"),
])
def test_rigid_z_f_is_strictly_pi_and_inside(config: Path, method: str) -> None:
    """Z_f's PI margin and its margin inside the tightened set, both from fresh LPs, are ≥ 0
    and reported in sets_info."""
    d = design_function(method)(load_problem(config, method=method))
    info = d.sets_info["Z_f"]
    assert info["certified_margin"] >= 0.0 and info["containment_margin"] >= 0.0
    K_f = d.K_f
    A_Kf = d.problem.A + d.problem.B @ K_f
    assert certify_rpi(A_Kf, d.sets["Z_f"], None).worst >= 0.0
    Y = d.data["Y"]
    rows = (Y.C + Y.D @ K_f) / (1 - d.tightening["h_S"])[:, None]
    assert np.min(1.0 - d.sets["Z_f"].support(rows)) >= 0.0


def test_rigid_z_f_fails_on_a_rounding_level_excursion(monkeypatch: pytest.MonkeyPatch) -> None:
    """Z_f built 1e-12 outside the tightened set: the check must fail (it passed on
    margins ≥ −1e-7 before)."""
    monkeypatch.setattr(tube, "ROOM", -1e-12)
    with pytest.raises(AssumptionError, match="Z_f PI"):
        design_function("tube-rigid")(load_problem(
            THESIS / "ch3_ex1_double_integrator.yaml", method="tube-rigid"))


def test_rigid_z_f_fails_on_a_negative_pi_margin(monkeypatch: pytest.MonkeyPatch) -> None:
    real = tube.certify_rpi

    def worse(A, Omega, W):  # noqa: ANN001, ANN202, N803
        cert = real(A, Omega, W)
        return cert if W is not None else RPICertificate(np.minimum(cert.margins, -1e-12))

    monkeypatch.setattr(tube, "certify_rpi", worse)
    with pytest.raises(AssumptionError, match="Z_f PI"):
        design_function("tube-rigid")(load_problem(
            THESIS / "ch3_ex1_double_integrator.yaml", method="tube-rigid"))


@pytest.mark.parametrize("config", [THESIS / "ch4_dcdc.yaml",
                                    EXAMPLES / "cart3_force_ppi.yaml"])
def test_smpc_ppi_sets_are_strictly_certified(config: Path) -> None:
    """R_x, R_u pass (4.17) on a fresh-LP margin ≥ 0 (DC-DC's Trodden optimum had −9e-17,
    passed on a tolerance before); Z_f is PI and inside Z ∩ {K_f z ∈ V} on margins ≥ 0."""
    from umpc_cli.core.synthesis import ppi

    d = design_function("smpc-ppi")(load_problem(config))
    assert d.ok, [c.name for c in d.checks if not c.ok]
    p = d.problem
    A_Kf = p.A + p.B @ d.K_f
    for label in ("x", "u"):
        info = d.sets_info[f"R_{label}"]
        assert info["certified_margin"] >= 0.0
        assert info["facets"] == d.sets[f"R_{label}"].n_facets
    zf = d.sets_info["Z_f"]
    assert zf["certified_margin"] >= 0.0 and zf["containment_margin"] >= 0.0
    assert certify_rpi(A_Kf, d.sets["Z_f"], None).worst >= 0.0
    Y = ppi.terminal_constraints(d.K_f, d.sets["Z"], d.sets["V"])
    assert np.min(Y.b - d.sets["Z_f"].support(Y.A)) >= 0.0


def test_smpc_ppi_r_check_fails_on_a_rounding_level_defect(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A (4.17) margin of −1e-12 is a failed check (it passed on ≥ −1e-7·max|q| before)."""
    from umpc_cli.core.synthesis import ppi

    real = ppi.ppi_margins
    monkeypatch.setattr(ppi, "ppi_margins",
                        lambda *a: np.minimum(real(*a), -1e-12))
    d = design_function("smpc-ppi")(load_problem(THESIS / "ch4_dcdc.yaml"))
    failed = [c.name for c in d.checks if not c.ok]
    assert failed and failed[0].startswith("R_x PPI")


def test_smpc_ppi_z_f_fails_outside_its_constraints(monkeypatch: pytest.MonkeyPatch) -> None:
    """Z_f built 1e-12 outside Z ∩ {K_f z ∈ V} is a failed check."""
    from umpc_cli.core import tolerances
    from umpc_cli.core.synthesis import ppi

    monkeypatch.setattr(ppi, "CERTIFICATE_ROOM", -1e-12)
    assert tolerances.CERTIFICATE_ROOM > 0
    d = design_function("smpc-ppi")(load_problem(THESIS / "ch4_dcdc.yaml"))
    assert [c.name for c in d.checks if not c.ok][0].startswith("Z_f nonempty, PI")


def test_remove_redundancy_keeps_a_row_that_cuts_by_less_than_a_tolerance() -> None:
    """x + y ≤ 2 − 1e-8 cuts the corner (1, 1) of the unit box: it must stay (dropped before,
    as implied within 1e-7, which enlarged the set); x + y ≤ 2 is implied and goes; of two
    copies of a row the smaller right-hand side stays."""
    from umpc_cli.core.sets.polytope import HPolytope, remove_redundancy

    box = np.vstack([np.eye(2), -np.eye(2)])
    cut = HPolytope(np.vstack([box, [[1.0, 1.0]]]), np.array([1, 1, 1, 1, 2 - 1e-8]))
    P = remove_redundancy(cut)
    assert P.n_facets == 5
    k = int(np.argmax(P.A @ np.array([1.0, 1.0])))
    assert np.allclose(P.A[k], np.sqrt(0.5)) and P.b[k] * np.sqrt(2) <= 2 - 1e-8 + 1e-15
    touch = HPolytope(np.vstack([box, [[1.0, 1.0]]]), np.array([1, 1, 1, 1, 2.0]))
    assert remove_redundancy(touch).n_facets == 4
    dup = HPolytope(np.vstack([box, [[2.0, 0.0]]]), np.array([1, 1, 1, 1, 2 - 2e-9]))
    Q = remove_redundancy(dup)
    assert Q.n_facets == 4 and Q.b[np.argmax(Q.A[:, 0])] == 1 - 1e-9


def test_smpc_prs_x_f_is_strictly_rpi(monkeypatch: pytest.MonkeyPatch) -> None:
    """smpc-prs's X_f had no invariance check: now its certificate margin is reported and
    checked ≥ 0 (a margin of −1e-12 fails)."""
    from umpc_cli.core.synthesis.methods import smpc_prs

    d = design_function("smpc-prs")(load_problem(THESIS / "ch5_prs.yaml"))
    p = d.problem
    A_K = p.A + p.B @ d.K
    assert d.sets_info["X_f"]["certified_margin"] >= 0.0
    assert certify_rpi(A_K, d.sets["X_f"], p.W).worst >= 0.0
    real = smpc_prs.max_rpi

    def worse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        res = real(*args, **kwargs)
        return replace(res, certificate=RPICertificate(
            np.minimum(res.certificate.margins, -1e-12)))

    monkeypatch.setattr(smpc_prs, "max_rpi", worse)
    d = design_function("smpc-prs")(load_problem(THESIS / "ch5_prs.yaml"))
    assert [c.name for c in d.checks if not c.ok] == [
        "X_f robustly positively invariant (certificate)"]


def test_a_violation_is_any_excess() -> None:
    """simulate counts a point 1e-12 outside as a violation (it counted as inside up to 1e-7,
    while verify-mwps counted the same mission failed)."""
    from umpc_cli.core.sets.polytope import HPolytope
    from umpc_cli.core.simulation.summary import violations

    box = HPolytope(np.vstack([np.eye(2), -np.eye(2)]), np.ones(4))
    X = np.array([[1.0 + 1e-12, 0.0], [1.0, -1.0], [0.5, 0.5]])
    assert violations(box, X).tolist() == [True, False, False]


def test_applied_inputs_lie_in_a_box_u_exactly() -> None:
    """AC9's inputs at saturation exceeded |u| ≤ bound by up to 4.3e-13 (868 of 6000
    steps): the applied input is put on the bound, so u ∈ U holds with no tolerance, and a
    real excess (1e-6) is left to be counted."""
    import umpc
    from umpc_cli.core.controllers.base import applied_input, input_box

    d = umpc.design(umpc.load_spec(THESIS / "ch3_ex2_ac9.yaml"))
    U = d.core.problem.U
    sim = umpc.simulate(d, runs=60)
    assert float(np.max(sim.u @ U.A.T - U.b)) <= 0.0
    assert max(sim.summary["input_violation_rate"]) == 0.0
    lo, hi = input_box(U)
    u = np.vstack([hi + 1e-13, hi + 1e-6, lo - 1e-13])
    out = applied_input(u, (lo, hi))
    assert np.array_equal(out[0], hi) and np.array_equal(out[1], hi + 1e-6)
    assert np.array_equal(out[2], lo)


def test_rpi_certificate_uses_the_lps_certified_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    """A solver whose optimal value is 1e-9 short (within its accepted accuracy) must not
    make a certificate margin larger: the reach is the weak-duality bound from the solver's
    own multipliers. Ω = the unit cube, x⁺ = 0.5·x + w, w ∈ 0.1·cube: every margin 0.4."""
    from umpc_cli.core.sets import lp as lpmod
    from umpc_cli.core.sets.basic import Box
    from umpc_cli.core.sets.polytope import HPolytope

    real = lpmod.PolytopeLP.maximize

    def short(self, y):  # noqa: ANN001, ANN202
        r = real(self, y)
        return replace(r, value=r.value - 1e-9) if r.ok else r

    monkeypatch.setattr(lpmod.PolytopeLP, "maximize", short)
    cube = HPolytope(np.vstack([np.eye(3), -np.eye(3)]), np.ones(6))
    W = Box(-0.1 * np.ones(3), 0.1 * np.ones(3))
    cert = certify_rpi(0.5 * np.eye(3), cube, W)
    assert np.all(cert.margins <= 0.4 + 1e-12) and cert.worst >= 0.4 - 1e-12


@pytest.mark.parametrize(("method", "config"), [
    ("tube-rigid", THESIS / "ch3_ex1_double_integrator.yaml"),   # explicit polygon S
    ("tube-mayne-langson", THESIS / "ch3_ex1_double_integrator.yaml"),
    ("tube-rigid", EXAMPLES / "cart3.yaml"),                      # template RPI S (n = 3)
])
def test_rigid_s_a_hair_short_of_rpi_is_refused(method: str, config: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """A real non-RPI S — the certified one shrunk by a factor 1 − 1e-9, so that
    A_K S ⊕ W ⊄ S by about 1e-9 — must be refused by the S certificate (it passed when the
    check accepted margins ≥ −1e-6)."""
    real = tube.cross_section

    def short(problem, base, timer):  # noqa: ANN001, ANN202
        S, info = real(problem, base, timer)
        A_K = problem.A + problem.B @ base.gains.K
        assert certify_rpi(A_K, S, base.W).worst >= 0.0
        shrunk = type(S)(S.A, S.b * (1.0 - 1e-9))
        margin = certify_rpi(A_K, shrunk, base.W).worst
        assert -1e-6 < margin < 0.0       # short by a hair, not by a mile
        return shrunk, info

    monkeypatch.setattr(tube, "cross_section", short)
    with pytest.raises(AssumptionError, match="S robustly positively invariant"):
        design_function(method)(load_problem(config, method=method))
