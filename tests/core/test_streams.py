"""Many runs' streams at once, trajectories written fast, entry steps one row at a time:
each the same numbers as the plain per-run / per-array / all-rows code (issue 26)."""

from __future__ import annotations

import io

import numpy as np
import pytest

from umpc_cli.artifacts.atomic import npz_bytes
from umpc_cli.core import seeding
from umpc_cli.core.distributions import Gaussian
from umpc_cli.core.seeding import draw_per_run, pcg64_states, run_generator
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.simulation.summary import entry_steps


@pytest.mark.parametrize("seed", [0, 1, 7, 2**32 - 1, 2**32, 12345678901234567890])
@pytest.mark.parametrize("stream", [0, 1, 2])
def test_pcg64_states_are_numpys(seed: int, stream: int) -> None:
    """SeedSequence(seed, spawn_key=(run, stream)) → PCG64, vectorized: the same states
    (seeds of one and several 32-bit words, runs up to 2³² − 1)."""
    runs = np.array([0, 1, 2, 99, 12345, 2**31, 2**32 - 1])
    for r, st in zip(runs, pcg64_states(seed, runs, stream), strict=True):
        assert st == run_generator(seed, int(r), stream).bit_generator.state


def test_draw_per_run_equals_one_generator_per_run() -> None:
    g = Gaussian(np.array([0.005, -0.01]), np.array([[1e-4, 2e-5], [2e-5, 3e-4]]))
    fast = np.stack(draw_per_run(lambda rng: g.sample(rng, 25), 3, 40, 500, 0))
    slow = np.stack([g.sample(run_generator(3, 40 + i, 0), 25) for i in range(500)])
    assert np.array_equal(fast, slow)
    assert draw_per_run(lambda rng: rng.random(), 3, 0, 0, 0) == []


def test_draw_per_run_falls_back_when_numpys_seeding_differs(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A wrong state for run 0 (numpy changed its seeding) is caught by the check against
    numpy's own generator: the draws are then the per-run generators', still equal."""
    real = seeding.pcg64_states

    def off_by_one(seed: int, runs: np.ndarray, stream: int) -> list[dict]:
        return real(seed, np.asarray(runs) + 1, stream)

    monkeypatch.setattr(seeding, "pcg64_states", off_by_one)
    fast = draw_per_run(lambda rng: rng.standard_normal(3), 5, 0, 50, 1)
    slow = [run_generator(5, i, 1).standard_normal(3) for i in range(50)]
    assert all(np.array_equal(a, b) for a, b in zip(fast, slow, strict=True))


def test_npz_bytes_round_trips_stored_and_deflated_arrays() -> None:
    """Incompressible arrays are stored, the others deflated; np.load reads all back
    with shape, dtype and values."""
    import zipfile

    rng = np.random.default_rng(0)
    arrays = {"x": rng.standard_normal((400, 26, 2)), "status": np.zeros((400, 25), np.int8),
              "empty": np.zeros((3, 0)), "scalar": np.float64(2.5),
              "fortran": np.asfortranarray(np.arange(600.0).reshape(20, 30))}
    data = npz_bytes(**arrays)
    kinds = {i.filename: i.compress_type for i in zipfile.ZipFile(io.BytesIO(data)).infolist()}
    assert kinds["x.npy"] == zipfile.ZIP_STORED
    assert kinds["status.npy"] == zipfile.ZIP_DEFLATED
    back = np.load(io.BytesIO(data))
    for k, a in arrays.items():
        assert back[k].dtype == np.asarray(a).dtype and np.array_equal(back[k], a)


def test_entry_steps_one_row_at_a_time_equals_all_rows() -> None:
    rng = np.random.default_rng(1)
    x = rng.standard_normal((300, 11, 2)) * np.linspace(2, 0.2, 11)[None, :, None]
    t = np.linspace(0, 2 * np.pi, 37, endpoint=False)
    S = HPolytope(np.column_stack([np.cos(t), np.sin(t)]), np.full(37, 1.2))
    steps, fractions = entry_steps({"S": S}, x)
    inside = np.max(x @ S.A.T - S.b, axis=-1) <= 1e-9
    assert fractions["S"] == inside.mean(axis=0).tolist()
    first = np.where(inside.any(axis=1), inside.argmax(axis=1), -1)
    assert steps["S"] == (int(first.max()) if inside.any(axis=1).all() else None)
