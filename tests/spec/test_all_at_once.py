"""Model errors and shape errors of one spec are reported together."""

from __future__ import annotations

from pathlib import Path

import pytest

from umpc_cli.errors import SpecError
from umpc_cli.spec import load_spec

SPEC = """\
version: 1
name: x
system: {A: [[1, 1], [0, 1]], B: [[0.5], [1], [2]]}
constraints: {state: {box: {lower: [-1, -1], upper: [1, 1]}}}
cost: {Q: no, R: 1e-3}
horizon: 0
controler: {method: tube-tvcs}
simulation: {x0: [1, 2, 3]}
"""


def test_model_and_shape_errors_in_one_report(tmp_path: Path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(SPEC)
    with pytest.raises(SpecError) as e:
        load_spec(f)
    paths = {i.path: i for i in e.value.issues}
    expected = {"controller", "cost.Q", "horizon", "controler", "system.B", "simulation.x0"}
    assert expected <= set(paths)
    assert paths["system.B"].line == 3 and "expected 2 rows" in paths["system.B"].message
    assert "expected 2 entries" in paths["simulation.x0"].message
    assert len(e.value.issues) == 6
