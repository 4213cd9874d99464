"""The API's arguments as a user gets them wrong: each is a ``umpc.errors.BadInputError``
(exit code 2) with a one-line message, never numpy's ValueError/TypeError, and never a
silently dropped imaginary part."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import umpc

EXAMPLE = Path(__file__).resolve().parents[2] / "configs" / "examples" / \
    "mwps_double_integrator_x0_box.yaml"


@pytest.fixture(scope="module")
def design() -> umpc.Design:
    return umpc.design(umpc.load_spec(EXAMPLE))


@pytest.mark.parametrize(("x0", "needle"), [
    ("a", "x0"),
    ([[1.0, 2.0], [3.0]], "x0"),
    ({"uniform": {"box": {"lower": [-8.5, -0.5], "upper": [-7.5, 0.5]}}}, "x0"),
    (np.array([1j, 0.0]), "real"),
    (np.zeros((2, 3)), "shape (2, 3)"),
    (np.zeros((2, 2, 1)), "shape (2, 2, 1)"),
    (np.array([[-8.0, 0.0], [np.inf, 0.0]]), "not finite"),
    ([np.nan, 0.0], "not finite"),
])
def test_a_bad_x0_is_bad_input_on_one_line(design: umpc.Design, x0: object,
                                           needle: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's ComplexWarning is not an answer
        with pytest.raises(umpc.errors.BadInputError) as info:
            umpc.simulate(design, runs=2, steps=3, x0=x0)
    msg = str(info.value)
    assert info.value.exit_code == 2 and needle in msg and "\n" not in msg, msg


@pytest.mark.parametrize("kw", [{"confidence": "x"}, {"threshold": "0.9"},
                                {"confidence": None}])
def test_a_bad_confidence_or_threshold_is_bad_input(design: umpc.Design, kw: dict) -> None:
    with pytest.raises(umpc.errors.BadInputError, match=next(iter(kw))):
        umpc.verify_mwps(design, missions=10, **kw)


def test_one_x0_per_run_sets_the_number_of_runs(design: umpc.Design) -> None:
    # the spec says runs: 100000; 3 given states are 3 runs, not a shape error
    X0 = np.array([[-8.0, 0.0], [-8.2, 0.1], [-7.9, -0.2]])
    s = umpc.simulate(design, steps=2, x0=X0)
    assert s.x.shape == (3, 3, 2) and np.array_equal(s.x[:, 0], X0)
    assert s.summary["runs"] == 3
    with pytest.raises(umpc.errors.BadInputError, match=r"\(4, 2\) array"):
        umpc.simulate(design, runs=4, steps=2, x0=X0)  # an explicit runs= still rules
