"""The chunk loop: in-order delivery whatever the completion order, stop, store, and chunks
that do not depend on which chunks ran before them (in-process, no Dask)."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.artifacts.runs import ChunkStore
from umpc_cli.distributed.chunks import InProcess, run_chunks
from umpc_cli.distributed.tasks import STATS_PREFIX, MissionChunks, SimulationChunks
from umpc_cli.errors import InterruptedRun
from umpc_cli.pipeline.stages import make_design
from umpc_cli.spec import load_problem

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "thesis"


class Numbers:
    """Chunk i = {"v": i}."""

    n_chunks = 8

    def size(self, index: int) -> int:
        return 1

    def compute(self, index: int) -> dict[str, np.ndarray]:
        return {"v": np.array(index)}


class Shuffled:
    """An executor that finishes chunks in a scrambled order and records cancellation."""

    workers = 3

    def __init__(self, order_seed: int) -> None:
        self.rng = np.random.default_rng(order_seed)
        self.closed = False
        self.computed: list[int] = []

    @contextmanager
    def stream(self, work, indices):  # noqa: ANN001, ANN201
        order = list(self.rng.permutation(indices))

        def gen():  # noqa: ANN202
            for i in order:
                self.computed.append(int(i))
                yield int(i), work.compute(int(i))

        try:
            yield gen()
        finally:
            self.closed = True


@pytest.mark.parametrize("order_seed", [0, 1, 2])
def test_delivery_is_in_index_order(order_seed: int) -> None:
    seen: list[int] = []
    ex = Shuffled(order_seed)
    run = run_chunks(Numbers(), executor=ex, store=None,
                     on_chunk=lambda i, a: seen.append(int(a["v"])))
    assert seen == list(range(8)) and run.delivered == 8 and not run.stopped
    assert sorted(ex.computed) == list(range(8)) and ex.computed != list(range(8))


def test_stop_ends_the_run_in_order_and_cancels() -> None:
    for seed in range(5):
        seen: list[int] = []
        ex = Shuffled(seed)
        run = run_chunks(Numbers(), executor=ex, store=None,
                         on_chunk=lambda i, a, seen=seen: seen.append(i),
                         stop=lambda i, a: i == 3)
        assert seen == [0, 1, 2, 3] and run.stopped and run.delivered == 4
        assert ex.closed


def test_store_is_written_as_chunks_arrive_and_reused(tmp_path: Path) -> None:
    store = ChunkStore(tmp_path, "test", {"k": 1})
    ex = Shuffled(4)
    run_chunks(Numbers(), executor=ex, store=store, on_chunk=lambda i, a: None,
               stop=lambda i, a: i == 1)
    saved = sorted(int(p.stem.split("-")[1]) for p in store.dir.glob("chunk-*.npz"))
    assert saved == sorted(ex.computed)  # every arrival saved, delivered or not
    again = Shuffled(5)
    seen: list[int] = []
    run = run_chunks(Numbers(), executor=again, store=store,
                     on_chunk=lambda i, a: seen.append(int(a["v"])))
    assert seen == list(range(8))
    assert sorted(again.computed) == sorted(set(range(8)) - set(saved))
    assert run.computed == len(again.computed)


def test_interrupt_names_the_kept_chunks(tmp_path: Path) -> None:
    class Breaks(Numbers):
        def compute(self, index: int) -> dict[str, np.ndarray]:
            if index == 5:
                raise KeyboardInterrupt
            return super().compute(index)

    store = ChunkStore(tmp_path, "test", {"k": 2})
    with pytest.raises(InterruptedRun, match="after 5 of 8 chunks.*resume"):
        run_chunks(Breaks(), executor=InProcess(), store=store, on_chunk=lambda i, a: None)
    assert store.done() == 5


@pytest.fixture(scope="module")
def ex31():  # noqa: ANN201
    p = load_problem(CONFIGS / "ch3_ex1_double_integrator.yaml")
    return make_design(p), np.asarray(p.x0, dtype=float)


def test_simulation_chunks_do_not_depend_on_earlier_chunks(ex31) -> None:  # noqa: ANN001
    """A controller reused across chunks changes the last bits of later chunks (its region
    cache); chunks must be the same in any order, as on workers of a cluster."""
    design, x0 = ex31
    work = SimulationChunks(design, x0, runs=2000, steps=8, seed=0, chunk=500)
    fwd = [work.compute(i) for i in range(work.n_chunks)]
    back = {i: work.compute(i) for i in reversed(range(work.n_chunks))}
    for i, a in enumerate(fwd):
        assert a.keys() == back[i].keys()
        for k in a:
            if k != "solve_time_s" and k != STATS_PREFIX + "profile.qp_s":
                assert np.array_equal(a[k], back[i][k], equal_nan=True), (i, k)


def test_mission_chunks_give_the_counts_of_run_missions() -> None:
    from umpc_cli.core.simulation.missions import run_missions
    from umpc_cli.core.verification.mwps import combine

    p = load_problem(CONFIGS / "ch7_mwps_double_integrator.yaml")
    design, x0 = make_design(p), np.asarray(p.x0, dtype=float)
    work = MissionChunks(design, x0, missions=300, length=11, seed=0, chunk=120,
                         safe_set=p.X)
    parts = []
    run_chunks(work, executor=Shuffled(0), store=None,
               on_chunk=lambda i, a: parts.append(MissionChunks.counts(a, 120)))
    got = combine(parts)
    ref = run_missions(design, x0, missions=300, length=11, seed=0, chunk=120, safe_set=p.X)
    assert (got.missions, got.successes) == (ref.missions, ref.successes)
    assert np.array_equal(got.stage_safe, ref.stage_safe)
    assert got.chunk_successes == ref.chunk_successes


def test_chunk_independent_controllers_keep_their_promise() -> None:
    """smpc-mwps says ``chunk_independent``: reused, it gives later chunks the same bits as
    a fresh controller does (the others are rebuilt per chunk). BLAS single-threaded, as
    the CLI and the workers run: multi-threaded BLAS alone changes the last bits of u."""
    from threadpoolctl import threadpool_limits

    from umpc_cli.core.controllers.base import build_controller
    from umpc_cli.core.simulation.closed_loop import run_closed_loop

    p = load_problem(CONFIGS / "ch7_mwps_double_integrator.yaml")
    design, x0 = make_design(p), np.asarray(p.x0, dtype=float)
    reused = build_controller(design)
    assert reused.chunk_independent
    with threadpool_limits(limits=1):
        for first in (0, 300, 600):
            a = run_closed_loop(design, x0, steps=p.steps, runs=300, seed=0, first_run=first,
                                controller=reused)
            b = run_closed_loop(design, x0, steps=p.steps, runs=300, seed=0, first_run=first,
                                controller=build_controller(design))
            assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)


def test_parametric_controllers_are_not_chunk_independent() -> None:
    from umpc_cli.core.controllers.parametric import ParametricController

    assert ParametricController.chunk_independent is False


def test_batch_size_aims_at_the_target_and_keeps_work_for_every_worker() -> None:
    from umpc_cli.distributed.cluster import MAX_BATCH, TARGET_TASK_S, batch_size

    assert batch_size(None, 1000, 2) == 1  # nothing timed yet: one chunk per task
    assert batch_size(TARGET_TASK_S / 5, 1000, 2) == 5  # 5 chunks make the target
    assert batch_size(TARGET_TASK_S / 5 * 1.01, 1000, 2) == 4  # never more than the target
    assert batch_size(2 * TARGET_TASK_S, 1000, 2) == 1  # slow chunks: one per task
    assert batch_size(1e-9, 10**6, 2) == MAX_BATCH
    assert batch_size(1e-9, 40, 4) == 5  # 40 left on 4 threads: ~2 tasks per thread
    assert batch_size(1e-9, 3, 4) == 1
    assert batch_size(0.01, 0, 2) == 1
