"""The Python API with a law of x₀ (the spec's), or one x₀ per run (a (runs, n) array)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import umpc
from umpc_cli.core.initial_state import UniformBox, initial_states

EXAMPLE = Path(__file__).resolve().parents[2] / "configs" / "examples" / \
    "mwps_double_integrator_x0_box.yaml"


@pytest.fixture(scope="module")
def design() -> umpc.Design:
    return umpc.design(umpc.load_spec(EXAMPLE))


def test_simulate_draws_x0_from_the_spec_law_like_the_cli(design: umpc.Design) -> None:
    s = umpc.simulate(design, runs=1200, steps=3)
    law = UniformBox(np.array([-8.5, -0.5]), np.array([-7.5, 0.5]))
    assert np.array_equal(s.x[:, 0], initial_states(law, 0, 0, 1200))
    assert s.summary["x0"] == {"uniform": {"box": {"lower": [-8.5, -0.5],
                                                   "upper": [-7.5, 0.5]}}}


def test_simulate_takes_one_x0_per_run(design: umpc.Design) -> None:
    X0 = np.column_stack([np.full(1500, -8.0), np.linspace(-0.5, 0.5, 1500)])
    s = umpc.simulate(design, runs=1500, steps=3, x0=X0)  # two chunks of 1000 runs
    assert np.array_equal(s.x[:, 0], X0)
    assert s.summary["x0"] == {"given": {"rows": 1500}}
    one = umpc.simulate(design, runs=1, steps=3, x0=X0[1234])
    assert np.array_equal(one.x[0, 0], X0[1234])
    with pytest.raises(umpc.errors.BadInputError, match=r"\(1500, 2\) array"):
        umpc.simulate(design, runs=1500, steps=3, x0=X0[:10])
    far = X0.copy()
    far[7] = [50.0, 1.9]
    with pytest.raises(umpc.errors.UmpcError, match="run 7's x₀"):
        umpc.simulate(design, runs=1500, steps=3, x0=far)


def test_verify_mwps_certifies_over_the_law(design: umpc.Design) -> None:
    c = umpc.verify_mwps(design, missions=3000)
    assert c["certifies"]["x0"] == {"uniform": {"box": {"lower": [-8.5, -0.5],
                                                        "upper": [-7.5, 0.5]}}}
    assert c["missions"] == 3000 and c["certified"]
