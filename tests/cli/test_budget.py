"""``--time-limit`` (exit 3 naming the stage) and stage progress on stderr (issue #10)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from umpc_cli.cli import progress
from umpc_cli.cli.app import main
from umpc_cli.core.budget import Budget
from umpc_cli.errors import TimeLimitError
from umpc_cli.pipeline import budget as cli_budget

ROOT = Path(__file__).resolve().parents[2]
CART = ROOT / "configs" / "examples" / "cart3.yaml"
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_budget_names_the_stage_it_ran_out_in() -> None:
    clock = FakeClock()
    seen = []
    b = Budget(2.0, lambda stage, detail: seen.append((stage, detail)), clock=clock)
    b.enter("X_f (maximal RPI)")
    b.tick("iteration 1")
    clock.t = 2.5
    with pytest.raises(TimeLimitError, match="'X_f \\(maximal RPI\\)'") as exc:
        b.tick("iteration 2")
    assert exc.value.exit_code == 3
    assert seen == [("X_f (maximal RPI)", None), ("X_f (maximal RPI)", "iteration 1")]
    Budget().enter("anything")  # no limit: never raises


@pytest.mark.parametrize("command", ["design", "simulate", "compare"])
def test_time_limit_exit_3_names_the_stage(capsys, tmp_path: Path, command: str) -> None:  # noqa: ANN001
    extra = ["--methods", "tube-tvcs,tube-rigid"] if command == "compare" else []
    code = main([command, str(CART), "-o", str(tmp_path), "--time-limit", "0.01", "--json",
                 *extra])
    out, err = capsys.readouterr()
    assert code == 3
    doc = json.loads(out)
    assert doc["error"]["type"] == "TimeLimitError"
    assert "time limit of 0.01 s spent in stage '" in doc["error"]["message"]
    assert "Traceback" not in err
    assert not (tmp_path / "design.json").exists()


def test_time_limit_generous_changes_nothing(capsys, tmp_path: Path) -> None:  # noqa: ANN001
    assert main(["design", str(EX31), "-o", str(tmp_path), "--time-limit", "600", "-q"]) == 0
    assert main(["design", str(EX31), "-o", str(tmp_path), "--time-limit", "-1", "-q"]) == 2


def test_stage_lines_on_stderr_unless_quiet(capsys, tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    monkeypatch.setattr(progress, "SHOW_AFTER_S", 0.0)
    slow = cli_budget.Budget.enter

    def enter(self, stage: str) -> None:  # every stage lasts long enough to be shown
        slow(self, stage)
        time.sleep(0.3)

    monkeypatch.setattr(cli_budget.Budget, "enter", enter)
    assert main(["design", str(CART), "-o", str(tmp_path), "--method", "tube-rigid"]) == 0
    err = capsys.readouterr().err
    assert "… S (template RPI)" in err
    assert main(["design", str(CART), "-o", str(tmp_path), "--method", "tube-rigid",
                 "--quiet"]) == 0
    assert "…" not in capsys.readouterr().err


def test_max_rpi_iterations_report_and_stop_on_the_budget() -> None:
    import numpy as np

    from umpc_cli.core.sets.basic import Box
    from umpc_cli.core.sets.invariant import max_rpi

    A_K = np.array([[0.9, 0.3], [-0.3, 0.9]])
    X0 = Box([-1, -1], [1, 1]).to_hpolytope()
    W = Box([-0.01, -0.01], [0.01, 0.01])
    seen = []
    clock = FakeClock()
    b = Budget(10.0, lambda stage, detail: seen.append(detail), clock=clock)
    b.enter("X_f (maximal RPI)")
    res = max_rpi(A_K, X0, W, progress=b.tick)
    assert res.iterations >= 2 and len(seen) >= res.iterations
    assert seen[-1].startswith("X_f: iteration")
    clock.t = 11.0
    with pytest.raises(TimeLimitError, match="maximal RPI"):
        max_rpi(A_K, X0, W, progress=b.tick)


@pytest.mark.parametrize("limit", ["inf", "1e300"])
def test_time_limit_infinite_or_huge_is_no_traceback(capsys, tmp_path: Path, limit: str) -> None:  # noqa: ANN001
    """inf is refused as bad input; a huge finite limit works (the SIGALRM backstop cannot
    take more than the platform's time_t, so it is capped, the cooperative check is not)."""
    code = main(["design", str(EX31), "-o", str(tmp_path), "--time-limit", limit, "--json"])
    out, err = capsys.readouterr()
    doc = json.loads(out)
    if limit == "inf":
        assert code == 2 and doc["error"]["type"] == "BadInputError"
        assert "finite" in doc["error"]["message"]
    else:
        assert code == 0 and doc["kind"] == "design"
    assert "Traceback" not in err and "InternalError" not in out


def test_the_alarm_never_breaks_an_import() -> None:
    import sys

    assert not cli_budget._importing(sys._getframe())
    assert cli_budget._importing(type("F", (), {
        "f_code": type("C", (), {"co_filename": "<frozen importlib._bootstrap>"})(),
        "f_back": None})())
