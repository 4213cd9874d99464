"""``umpc export --format c --law implicit``: the condensed QP solved in C by DAQP
replays ``simulate``'s inputs within DAQP's stated tolerance, never exceeds its iteration
limit, and bad input writes nothing."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import umpc
from umpc_cli.cli.app import main
from umpc_cli.core.controllers.export import export_qp
from umpc_cli.core.solvers.ldp import dense_ldp
from umpc_cli.core.verification.iterations import dual_active_set, feasible_parameters

from .conftest import compile_driver, replay

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
AC9 = ROOT / "configs" / "thesis" / "ch3_ex2_ac9.yaml"
VEHICLE = ROOT / "configs" / "examples" / "vehicle_lateral.yaml"
DCDC = ROOT / "configs" / "thesis" / "ch4_dcdc.yaml"
PRS = ROOT / "configs" / "thesis" / "ch5_prs.yaml"
CASES = {"ex31": EX31, "ac9": AC9, "vehicle": VEHICLE, "dcdc": DCDC, "prs": PRS}


def tolerance(doc: dict, u: np.ndarray) -> float:
    """DAQP's stated tolerance, relative to the inputs' size."""
    return doc["implicit"]["primal_tolerance"] * (1.0 + float(np.abs(u).max()))


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    made: dict[str, tuple[Path, dict, Path]] = {}

    def get(name: str) -> tuple[Path, dict, Path]:
        if name not in made:
            tmp = tmp_path_factory.mktemp(name)
            assert main(["design", str(CASES[name]), "-o", str(tmp), "--quiet"]) == 0
            assert main(["export", str(tmp), "--format", "c", "--law", "implicit",
                         "--certify-seconds", "3", "--quiet"]) == 0
            doc = json.loads((tmp / "controller.json").read_text(encoding="utf-8"))
            made[name] = tmp, doc, compile_driver(tmp)
        return made[name]

    return get


@pytest.mark.parametrize("name,runs,steps", [("ex31", 200, 40), ("ac9", 100, 40),
                                             ("vehicle", 200, 40), ("dcdc", 200, 25),
                                             ("prs", 100, 40)])
def test_c_replays_simulate(exported, name: str, runs: int, steps: int) -> None:  # noqa: ANN001
    folder, doc, exe = exported(name)
    assert doc["evaluator"] == "implicit" and doc["explicit"] is None
    files = {p.name for p in folder.iterdir()}
    assert {"umpc_controller.c", "umpc_controller.h", "daqp.c", "auxiliary.c",
            "factorization.c", "LICENSE-DAQP"} <= files
    sim = umpc.simulate(umpc.design(CASES[name]), runs=runs, steps=steps, seed=1)
    u, status, its = replay(exe, sim.x[:, :-1], sim.u.shape[2], iterations=True)
    assert np.all(status == 0)
    limit = doc["implicit"]["certificate"]["iteration_limit"]
    assert 1 <= its.min() and its.max() <= limit
    assert np.abs(u - sim.u).max() <= tolerance(doc, sim.u)


def test_the_header_holds_the_contract_constants(exported) -> None:  # noqa: ANN001
    folder, doc, _ = exported("ex31")
    h = (folder / "umpc_controller.h").read_text(encoding="utf-8")
    limit = doc["implicit"]["certificate"]["iteration_limit"]
    for line in ("#define UMPC_NX 2", "#define UMPC_NU 1", "#define UMPC_NY 2",
                 f"#define UMPC_MAX_ITERATIONS {limit}",
                 f'#define UMPC_DESIGN_SHA256 "{doc["design_sha256"]}"'):
        assert line in h
    assert "void umpc_init(umpc_state *s);" in h
    assert "int umpc_step(umpc_state *s, const double *y_or_x, const double *r, double *u);" in h
    assert "malloc" not in (folder / "umpc_controller.c").read_text(encoding="utf-8")


def test_c_iterations_match_the_reference_method(exported) -> None:  # noqa: ANN001
    """The C solver's iteration count at dense parameters is the reference
    :func:`dual_active_set`'s (what the certificate partitions), and the fallback is
    applied outside the feasible set."""
    folder, doc, exe = exported("ex31")
    qp = export_qp(umpc.design(EX31).core)
    ldp = dense_ldp(qp)
    g = np.linspace(-6.0, 2.0, 41)
    X = np.array([[a, b] for a in g for b in np.linspace(-2.5, 2.5, 21)])
    u, status, its = replay(exe, X[:, None, :], 1, iterations=True)
    ok = status[:, 0] == 0
    assert 0.2 < ok.mean() < 1.0  # points inside and outside the feasible set
    limit = doc["implicit"]["certificate"]["iteration_limit"]
    for x, k, good in zip(X, its[:, 0], ok, strict=True):
        st, ref, _ = dual_active_set(ldp, ldp.rhs(x), limit=limit + 1)
        assert (st == "optimal" and ldp.parameter_ok(x)) == good
        if not ldp.parameter_ok(x):
            continue
        if good:
            assert k == ref <= limit
    K = np.asarray(doc["fallback"]["V"])
    assert np.allclose(u[~ok, 0], X[~ok] @ K.T)  # u = K x, as simulate applies


def test_setpoint_must_be_null_without_tracking(exported) -> None:  # noqa: ANN001
    folder, _, _ = exported("ex31")
    (folder / "sp.c").write_text(r"""
#include <stdio.h>
#include "umpc_controller.h"
int main(void) {
    umpc_state s; double x[UMPC_NX] = {0}, r[1] = {0}, u[UMPC_NU] = {42.0};
    umpc_init(&s);
    int a = umpc_step(&s, x, r, u);
    printf("%d %g\n", a, u[0]);
    return 0;
}
""", encoding="utf-8")
    exe = folder / "sp"
    srcs = [str(folder / f) for f in ("sp.c", "umpc_controller.c", "daqp.c", "auxiliary.c",
                                      "factorization.c")]
    subprocess.run(["cc", "-std=c99", "-o", str(exe), *srcs, "-lm"], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["-3", "42"]


def test_law_option_and_bad_output_folders(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    d = tmp_path / "d"
    assert main(["design", str(EX31), "-o", str(d), "--quiet"]) == 0
    assert main(["export", str(d), "--law", "sometimes"]) == 2
    assert "--law: expected one of" in capsys.readouterr().err
    afile = tmp_path / "afile"
    afile.write_text("x", encoding="utf-8")
    for out in (afile, afile / "sub"):
        assert main(["export", str(d), "--format", "c", "-o", str(out)]) == 2
        assert "is a file, not a folder" in capsys.readouterr().err
    assert afile.read_text(encoding="utf-8") == "x"
    assert not (d / "controller.json").exists()
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        try:
            assert main(["export", str(d), "--format", "c", "-o", str(ro)]) == 2
            assert "not writable" in capsys.readouterr().err
            assert not any(ro.iterdir())
        finally:
            ro.chmod(0o700)


def test_auto_is_explicit_where_it_fits_else_implicit(tmp_path: Path) -> None:
    d = tmp_path / "d"
    assert main(["design", str(EX31), "-o", str(d), "--quiet"]) == 0
    assert main(["export", str(d), "--format", "c", "--max-regions", "10",
                 "--certify-seconds", "2", "--quiet"]) == 0
    doc = json.loads((d / "controller.json").read_text(encoding="utf-8"))
    assert doc["evaluator"] == "implicit" and "implicit law" in doc["explicit_omitted"]
    assert (d / "daqp.c").exists()


def _cross_compiler() -> list[str] | None:
    for cc in ("i686-linux-gnu-gcc", "arm-linux-gnueabihf-gcc"):
        if shutil.which(cc):
            return [cc]
    probe = subprocess.run(["cc", "-m32", "-x", "c", "-", "-o", os.devnull],
                           input="int main(void){return 0;}", text=True, capture_output=True)
    return ["cc", "-m32"] if probe.returncode == 0 else None


def test_cross_compiles_for_32_bit(exported) -> None:  # noqa: ANN001
    cc = _cross_compiler()
    if cc is None:
        pytest.skip("no 32-bit cross compiler (i686-linux-gnu-gcc, cc -m32) on this machine")
    folder, doc, _ = exported("ex31")
    srcs = [str(p) for p in folder.glob("*.c") if p.name in {
        "driver.c", "umpc_controller.c", "daqp.c", "auxiliary.c", "factorization.c"}]
    subprocess.run([*cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o",
                    str(folder / "replay32"), *srcs, "-lm"], check=True)
    if cc[-1] != "-m32":
        return  # a cross compiler for another machine: compiled, cannot run here
    # runs here: the 32-bit build (x87 arithmetic by default) replays simulate's loops
    sim = umpc.simulate(umpc.design(CASES["ex31"]), runs=20, steps=30, seed=3)
    u, status = replay(folder / "replay32", sim.x[:, :-1], sim.u.shape[2])
    assert np.all(status == 0)
    assert np.abs(u - sim.u).max() <= tolerance(doc, sim.u)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ex31", "ac9", "vehicle"])
def test_c_replays_1000_runs_of_40_steps(exported, name: str) -> None:  # noqa: ANN001
    _, doc, exe = exported(name)
    sim = umpc.simulate(umpc.design(CASES[name]), runs=1000, steps=40, seed=2)
    u, status, its = replay(exe, sim.x[:, :-1], sim.u.shape[2], iterations=True)
    assert np.all(status == 0)
    assert its.max() <= doc["implicit"]["certificate"]["iteration_limit"]
    assert np.abs(u - sim.u).max() <= tolerance(doc, sim.u)


def test_dcdc_certificate_is_exact_and_the_c_never_exceeds_it(tmp_path: Path) -> None:
    """DC-DC (smpc-ppi, θ = z): the partition finishes; DAQP in C at a dense grid of the
    nominal state z (the QP's parameter; x only enters u) and along simulate's loops never
    needs more iterations than the certified worst case (15; the 61 × 61 grid meets 13,
    a thin set it misses: the reference method counts 15 at the worst leaf's centre, so 15
    is attained), and the C's counts are the reference method's."""
    assert main(["design", str(DCDC), "-o", str(tmp_path), "--quiet"]) == 0
    assert main(["export", str(tmp_path), "--format", "c", "--law", "implicit",
                 "--certify-seconds", "300", "--quiet"]) == 0
    doc = json.loads((tmp_path / "controller.json").read_text(encoding="utf-8"))
    cert = doc["implicit"]["certificate"]
    assert cert["method"] == "exact" and cert["worst_case_iterations"] == cert["iteration_limit"]
    worst = cert["worst_case_iterations"]
    assert worst >= cert["empirical_max_iterations"]
    assert cert["count_at_attained_at"] == worst  # attained: the bound is tight
    exe = compile_driver(tmp_path)
    qp = export_qp(umpc.design(DCDC).core)
    ldp = dense_ldp(qp)
    cols = qp.qp_columns()
    S = feasible_parameters(qp.G, qp.g, qp.E[:, cols], 500, np.random.default_rng(0))
    lo, hi = S.min(axis=0), S.max(axis=0)
    lo, hi = lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo)
    a, b = np.meshgrid(*(np.linspace(lo[k], hi[k], 61) for k in range(2)))
    P = np.zeros((a.size, qp.n_p))
    P[:, cols] = np.column_stack([a.ravel(), b.ravel()])
    # each grid point is the first step of a loop started at x0 = z0 = that point
    X = P[:, cols][:, None, :]
    _, status, its = replay(exe, X, 1, iterations=True)
    solved = status[:, 0] == 0
    assert solved.sum() > 100 and its[solved].max() <= worst
    refs = [dual_active_set(ldp, ldp.rhs(p))[1] for p in P[solved]]
    assert np.array_equal(its[solved, 0], refs)
    witness = np.array(cert["attained_at"])[None, None, cols]  # x0 = z0 = the witness
    assert replay(exe, witness, 1, iterations=True)[2][0, 0] == worst  # the C reaches it
    sim = umpc.simulate(umpc.design(DCDC), runs=300, steps=25, seed=3)
    _, status, its = replay(exe, sim.x[:, :-1], 1, iterations=True)
    assert np.all(status == 0) and its.max() <= worst
