"""smpc-prs and the Gaussian (issue 28.2): docs/choosing-a-method.md and the code agree —
a plain Gaussian is refused with a message that names what works (a truncated Gaussian on
W, χ² quantile; smpc-ppi), and every law the docs list is accepted."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import pytest
import yaml

from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.errors import AssumptionError
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
design = design_function("smpc-prs")
BASE = yaml.safe_load((ROOT / "configs" / "thesis" / "ch5_prs.yaml").read_text())
COV = BASE["disturbance"]["distribution"]["cov"]


def _problem(tmp_path: Path, disturbance: dict):
    d = copy.deepcopy(BASE)
    d["disturbance"] = disturbance
    f = tmp_path / "spec.yaml"
    f.write_text(yaml.safe_dump(d, sort_keys=False))
    return load_problem(f)


def _needs_cell() -> str:
    text = (ROOT / "docs" / "choosing-a-method.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| `smpc-prs`"))
    return row.strip("|").split("|")[-1]


@pytest.mark.parametrize("with_set", [False, True])
def test_plain_gaussian_is_refused_with_what_works(tmp_path: Path, with_set: bool) -> None:
    dist = {"distribution": {"type": "gaussian", "mean": [0, 0], "cov": COV}}
    if with_set:
        dist["set"] = BASE["disturbance"]["set"]
    with pytest.raises(AssumptionError) as e:
        design(_problem(tmp_path, dist))
    assert e.value.check == "supp ω ⊆ W"
    msg = e.value.message
    assert "truncated_gaussian" in msg and "smpc-ppi" in msg and "χ²" in msg


def test_docs_say_so() -> None:
    cell = _needs_cell()
    assert "not** a plain Gaussian" in cell and "smpc-ppi" in cell
    assert "truncated Gaussian" in cell and "χ² quantile" in cell
    assert not re.search(r"(?<!truncated )Gaussian \(χ² quantile\)", cell)


def test_the_laws_the_docs_list_are_accepted(tmp_path: Path) -> None:
    W = BASE["disturbance"]["set"]
    tg = design(_problem(tmp_path, BASE["disturbance"]))  # truncated Gaussian, symmetric W
    assert tg.ok and tg.info["prs_basis"].startswith("Gaussian quantile χ²")
    mom = design(_problem(tmp_path, {"set": W, "distribution": {"type": "uniform"}}))
    assert mom.ok and mom.info["prs_basis"].startswith("Chebyshev")
