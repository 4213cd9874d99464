"""Bad sizes and magnitudes refused before any work (issue 12): singular covariances for
smpc-ppi, huge system entries, overflowing discretizations and size budgets. The exit code
and message of each corpus case are in ``tests/data/bad_specs``; these check the edges."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from umpc_cli.errors import SpecError
from umpc_cli.spec import load_spec
from umpc_cli.spec.sizes import MAX_ARRAY_BYTES, MAX_NORMALS, size_issues

ROOT = Path(__file__).resolve().parents[2]
DCDC = ROOT / "configs" / "thesis" / "ch4_dcdc.yaml"
SHIPPED = sorted((ROOT / "configs").rglob("*.yaml")) + sorted(
    (ROOT / "tests" / "data" / "good_specs").glob("*.yaml"))


def dcdc(tmp_path: Path, edit: dict) -> Path:
    d = yaml.safe_load(DCDC.read_text())
    for path, v in edit.items():
        *parents, last = path.split(".")
        cur = d
        for p in parents:
            cur = cur[p]
        cur[last] = v
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def paths(tmp_path: Path, edit: dict) -> list[str]:
    with pytest.raises(SpecError) as e:
        load_spec(dcdc(tmp_path, edit))
    return [i.path for i in e.value.issues]


@pytest.mark.parametrize("spec", SHIPPED, ids=lambda p: p.name)
def test_shipped_configs_are_well_inside_the_budgets(spec: Path) -> None:
    s = load_spec(spec)  # raises if any check refuses it
    n = len(s.system.A if hasattr(s.system, "A") else s.system.Ac)
    m = len((s.system.B if hasattr(s.system, "B") else s.system.Bc)[0])
    assert size_issues(s, n, m) == []
    assert s.controller.normals is None or s.controller.normals <= MAX_NORMALS // 100
    assert s.horizon ** 2 * n * m * 8 < MAX_ARRAY_BYTES / 100


ZERO = [[0.0, 0.0], [0.0, 0.0]]


def test_singular_moments_cov_refused_for_ppi(tmp_path: Path) -> None:
    assert paths(tmp_path, {"disturbance.distribution.cov": ZERO}) == [
        "disturbance.distribution.cov"]
    rank1 = [[1e-4, 1e-4], [1e-4, 1e-4]]
    assert paths(tmp_path, {"disturbance.distribution.cov": rank1}) == [
        "disturbance.distribution.cov"]


def test_singular_cov_only_matters_where_ppi_inverts_it(tmp_path: Path) -> None:
    # the simulation's law (sample_as) is never inverted: a degenerate one is fine
    sample = {"type": "gaussian", "mean": [0.005, 0.005], "cov": ZERO}
    load_spec(dcdc(tmp_path, {"disturbance.distribution.sample_as": sample}))
    # a degenerate w written as w = E d with a definite cov of d is accepted
    d = {"type": "moments", "mean": [0.005], "cov": [[1e-4]],
         "sample_as": {"type": "gaussian", "mean": [0.005], "cov": [[1e-4]]}}
    load_spec(dcdc(tmp_path, {"disturbance.distribution": d, "disturbance.input": [[1], [0]]}))
    # another method does not invert it
    load_spec(dcdc(tmp_path, {"disturbance.distribution.cov": ZERO,
                              "controller": {"method": "nominal"}, "feedback": {}}))


def test_system_entry_magnitude(tmp_path: Path) -> None:
    load_spec(dcdc(tmp_path, {"system.A": [[1e10, 0.0075], [-0.143, 0.996]],
                              "controller": {"method": "nominal"}, "disturbance": None,
                              "feedback": {}, "cost.P": "lqr"}))
    assert paths(tmp_path, {"system.B": [[4.798], [2e10]]}) == ["system.B"]


def test_euler_with_a_huge_step_is_refused(tmp_path: Path) -> None:
    sysm = {"Ac": [[0, 1], [-1, 0]], "Bc": [[0], [1]], "dt": 1e11, "discretization": "euler"}
    assert "system.dt" in paths(tmp_path, {"system": sysm})
    sysm["dt"] = 0.01
    load_spec(dcdc(tmp_path, {"system": sysm}))


def test_normals_bound_is_inclusive(tmp_path: Path) -> None:
    assert paths(tmp_path, {"controller.normals": MAX_NORMALS + 1}) == ["controller.normals"]
    load_spec(dcdc(tmp_path, {"controller.normals": MAX_NORMALS}))
