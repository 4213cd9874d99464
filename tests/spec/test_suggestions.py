"""Did-you-mean hints name only keys valid at the place of the unknown key (issue 28.5):
``constraints.input_rate`` once suggested ``input_risk``, a key of ``controller.chance``."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.spec.test_models import issues, variant
from umpc_cli.spec.keys import keys_at


def test_no_suggestion_from_another_block(tmp_path: Path) -> None:
    con = {"input_risks": {"box": {"lower": [-1], "upper": [1]}},
           "input": {"box": {"lower": [-1], "upper": [1]}}}
    got = issues(tmp_path, variant(constraints=con))
    assert got == [("constraints.input_risks", "unknown key 'input_risks'")]


@pytest.mark.parametrize(("changes", "path", "hint"), [
    ({"controller": {"method": "smpc-ppi", "chance": {"input_rsk": 0.2}}},
     "controller.chance.input_rsk", "input_risk"),
    ({"disturbance__distribution": {"type": "gaussian", "mean": [0, 0], "covv": 1}},
     "disturbance.distribution.covv", "cov"),
    ({"system": {"Ac": [[0, 1], [0, 0]], "Bc": [[0], [1]], "dt": 0.1, "discretisation": "zoh"}},
     "system.discretisation", "discretization"),
    ({"constraints__state": {"boxx": {"lower": [-1, -1], "upper": [1, 1]}}},
     "constraints.state.boxx", "box"),
    ({"simulation": {"x0": {"unifrm": {"box": {"lower": [0, 0], "upper": [1, 1]}}}}},
     "simulation.x0", None),  # the law's own message lists its keys
])
def test_suggestion_from_the_same_block(tmp_path: Path, changes: dict, path: str,
                                        hint: str | None) -> None:
    got = dict(issues(tmp_path, variant(**changes)))
    assert path in got, got
    if hint is not None:
        assert got[path].endswith(f"(did you mean '{hint}'?)"), got[path]


def test_keys_at_walks_union_tags() -> None:
    assert keys_at(("disturbance", "distribution", "moments", "sample_as", "gaussian", "x")) \
        == ["cov", "mean", "type"]
    assert keys_at(("system", "continuous", "x")) == ["Ac", "Bc", "discretization", "dt"]
    assert keys_at(("constraints", "x")) == ["input", "input_rate", "mixed", "output", "state"]
    assert "horizon" in keys_at(("x",))
