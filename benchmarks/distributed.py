"""Benchmark: Monte Carlo on Dask — thesis §7.6 missions in-process against local workers.

The engine of ``umpc verify-mwps`` (:func:`umpc_cli.distributed.chunks.run_chunks` over
:class:`~umpc_cli.distributed.tasks.MissionChunks`, chunk files written as in the CLI) on
configs/thesis/ch7_mwps_double_integrator.yaml:

1. ``--missions`` (default 10⁶) in-process, then on a local cluster of ``--workers``
   (default 2) processes: wall time (median of ``--repeats``), speedup, and whether the
   counts (hence the certificate) are identical;
2. the per-chunk overhead: directly, with ``--empty-chunks`` chunks that compute nothing
   (``workers × wall / chunks``), and on the real run, ``(workers × wall − Σ task compute) /
   chunks``, i.e. the seconds a worker spends per chunk on anything but computing it
   (scheduling, transfer, the client's chunk-file writes and bookkeeping), also in-process;
3. the chunk size minimizing wall time on the cluster (``--sweep-missions`` missions per
   size).

Cluster start-up (~1 s) is reported apart and excluded from the walls. The machine has 2
cores: another load on it shows directly in the speedup (``os.getloadavg`` is printed).

    python benchmarks/distributed.py [--missions 1000000] [--workers 2] [--repeats 1]
                                     [--sweep-missions 100000] [--sizes 500,1000,2000,5000,10000]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

# this file's name would shadow Dask's `distributed` package when run as a script
sys.path[:] = [q for q in sys.path if Path(q or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from umpc_cli.artifacts.runs import ChunkStore  # noqa: E402
from umpc_cli.core.verification.mwps import MissionCounts, combine  # noqa: E402
from umpc_cli.distributed.chunks import InProcess, run_chunks  # noqa: E402
from umpc_cli.distributed.cluster import MAX_BATCH, ClusterOptions, open_executor  # noqa: E402
from umpc_cli.distributed.tasks import MissionChunks  # noqa: E402
from umpc_cli.spec import load_problem  # noqa: E402

SPEC = Path(__file__).resolve().parents[1] / "configs/thesis/ch7_mwps_double_integrator.yaml"


class Timed:
    """A :class:`MissionChunks` whose chunks also report their compute seconds."""

    def __init__(self, work: MissionChunks) -> None:
        self.work = work
        self.n_chunks = work.n_chunks

    def size(self, index: int) -> int:
        return self.work.size(index)

    def compute(self, index: int) -> dict[str, np.ndarray]:
        t = time.perf_counter()
        out = self.work.compute(index)
        out["compute_s"] = np.array(time.perf_counter() - t)
        return out


class Empty:
    """Chunks that compute nothing: what their wall time measures is the executor's per-chunk
    overhead (submit, schedule, run, return, the client's chunk-file write)."""

    def __init__(self, n_chunks: int) -> None:
        self.n_chunks = n_chunks

    def size(self, index: int) -> int:
        return 1

    def compute(self, index: int) -> dict[str, np.ndarray]:
        return {"missions": np.array(1), "successes": np.array(1),
                "stage_safe": np.ones(11, dtype=np.int64), "independent": np.array(True)}


def overhead(executor, chunks: int, workers: int) -> float:  # noqa: ANN001
    """Seconds of a worker per empty chunk: workers × wall / chunks (chunk files written)."""
    with tempfile.TemporaryDirectory() as tmp:
        store = ChunkStore(tmp, "bench-empty", {"chunks": chunks})
        t = time.perf_counter()
        run_chunks(Empty(chunks), executor=executor, store=store, on_chunk=lambda i, a: None)
        return max(1, workers) * (time.perf_counter() - t) / chunks


def run_once(work: MissionChunks, executor) -> tuple[float, float, MissionCounts, int]:  # noqa: ANN001
    """(wall seconds, Σ chunk compute seconds, counts, tasks) of one run, chunk files in a
    temp dir; tasks = chunks in-process, Dask tasks (of one or more chunks) on a cluster."""
    parts: list[MissionCounts] = []
    compute = [0.0]

    def take(i: int, arrays: dict[str, np.ndarray]) -> None:
        compute[0] += float(arrays.pop("compute_s"))
        parts.append(MissionChunks.counts(arrays, work.chunk))

    with tempfile.TemporaryDirectory() as tmp:
        store = ChunkStore(tmp, "bench", {"chunk": work.chunk, "missions": work.missions})
        tasks0 = getattr(executor, "tasks", 0)
        t = time.perf_counter()
        run_chunks(Timed(work), executor=executor, store=store, on_chunk=take)
        wall = time.perf_counter() - t
    tasks = getattr(executor, "tasks", tasks0 + work.n_chunks) - tasks0
    return wall, compute[0], combine(parts), tasks


def _plain_part(missions: int, chunk: int, part: int, parts: int, barrier) -> float:  # noqa: ANN001
    """In a fresh process: design, wait for the others, then compute chunks
    ``part, part + parts, …`` in-process (no Dask, no chunk files); returns their wall time."""
    from umpc_cli.distributed.malloc import keep_freed_memory
    from umpc_cli.pipeline.stages import make_design

    keep_freed_memory()
    with threadpool_limits(limits=1):
        p = load_problem(SPEC)
        design = make_design(p)
        w = MissionChunks(design, np.asarray(p.x0, dtype=float), missions, p.steps, p.seed,
                          chunk, p.X)
        barrier.wait()
        t = time.perf_counter()
        for i in range(part, w.n_chunks, parts):
            w.compute(i)
        return time.perf_counter() - t


def ceiling(missions: int, chunk: int, parts: int) -> float:
    """Wall time of the missions split over ``parts`` plain processes started at once: what
    this machine allows without any executor (cores shared caches, memory, clock)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager, ProcessPoolExecutor(parts, mp_context=ctx) as pool:
        barrier = manager.Barrier(parts)
        futures = [pool.submit(_plain_part, missions, chunk, k, parts, barrier)
                   for k in range(parts)]
        return max(f.result() for f in futures)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--missions", type=int, default=1_000_000)
    ap.add_argument("--chunk", type=int, default=2000, help="chunk size of part 1")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--sweep-missions", type=int, default=100_000)
    ap.add_argument("--sizes", default="250,500,1000,2000,5000,10000")
    ap.add_argument("--empty-chunks", type=int, default=2000,
                    help="empty chunks for the direct per-chunk overhead")
    args = ap.parse_args()

    from umpc_cli.pipeline.stages import make_design

    with threadpool_limits(limits=1):
        p = load_problem(SPEC)
        design = make_design(p)
        x0 = np.asarray(p.x0, dtype=float)

        def work(missions: int, chunk: int) -> MissionChunks:
            return MissionChunks(design, x0, missions, p.steps, p.seed, chunk, p.X)

        print(f"load average at start: {os.getloadavg()[0]:.2f} (2 cores)")
        o_in = statistics.median(overhead(InProcess(), args.empty_chunks, 1)
                                 for _ in range(args.repeats))
        print(f"empty chunks in-process: {1e3 * o_in:.2f} ms per chunk (the chunk-file write)")
        w = work(args.missions, args.chunk)
        local = [run_once(w, InProcess()) for _ in range(args.repeats)]
        t_in = statistics.median(r[0] for r in local)
        over_in = statistics.median((r[0] - r[1]) / w.n_chunks for r in local)
        print(f"in-process: {args.missions} missions in {w.n_chunks} chunks of {args.chunk}: "
              f"{t_in:.2f} s (median of {args.repeats}); overhead {1e3 * over_in:.2f} ms/chunk")
        t_plain = statistics.median(ceiling(args.missions, args.chunk, args.workers)
                                    for _ in range(args.repeats))
        print(f"ceiling: the same chunks split over {args.workers} plain processes (no Dask, no "
              f"chunk files): {t_plain:.2f} s, {t_in / t_plain:.2f}× (what the cores allow)")

        t = time.perf_counter()
        with open_executor(ClusterOptions(args.workers, None, 10.0)) as ex:
            print(f"local cluster of {ex.workers} workers started in "
                  f"{time.perf_counter() - t:.2f} s")
            ex.max_batch = 1
            o_task = statistics.median(overhead(ex, args.empty_chunks, ex.workers)
                                       for _ in range(args.repeats))
            ex.max_batch = MAX_BATCH
            o_dk = statistics.median(overhead(ex, args.empty_chunks, ex.workers)
                                     for _ in range(args.repeats))
            print(f"empty chunks on {ex.workers} workers (workers × wall / chunks): "
                  f"{1e3 * o_task:.2f} ms of a worker per task of one chunk; "
                  f"{1e3 * o_dk:.2f} ms per chunk when batched into tasks")
            runs = [run_once(w, ex) for _ in range(args.repeats)]
            t_dk = statistics.median(r[0] for r in runs)
            over = statistics.median((ex.workers * r[0] - r[1]) / w.n_chunks for r in runs)
            over_task = statistics.median((ex.workers * r[0] - r[1]) / r[3] for r in runs)
            tasks = statistics.median(r[3] for r in runs)
            same = all(r[2].successes == local[0][2].successes
                       and np.array_equal(r[2].stage_safe, local[0][2].stage_safe)
                       and r[2].chunk_successes == local[0][2].chunk_successes for r in runs)
            per_chunk = statistics.median(r[1] / w.n_chunks for r in runs)
            print(f"{ex.workers} workers: {t_dk:.2f} s, speedup {t_in / t_dk:.2f}× "
                  f"(ideal {ex.workers}×); counts identical: {same} "
                  f"({local[0][2].successes}/{args.missions})")
            print(f"per chunk: compute {1e3 * per_chunk:.1f} ms on a worker, overhead "
                  f"{1e3 * over:.2f} ms (workers × wall − Σ compute, per chunk); "
                  f"{tasks:g} tasks of {w.n_chunks / tasks:.1f} chunks on average, "
                  f"{1e3 * over_task:.1f} ms overhead per task")
            print(f"load average now: {os.getloadavg()[0]:.2f}")
            print(f"chunk-size sweep, {args.sweep_missions} missions on {ex.workers} workers:")
            best = None
            for size in (int(s) for s in args.sizes.split(",")):
                sw = work(args.sweep_missions, size)
                rs = [run_once(sw, ex) for _ in range(args.repeats)]
                med = statistics.median(r[0] for r in rs)
                print(f"  chunk {size:6d} ({sw.n_chunks:5d} chunks, "
                      f"{statistics.median(r[3] for r in rs):g} tasks): {med:.2f} s")
                best = (med, size) if best is None or med < best[0] else best
            print(f"fastest chunk size: {best[1]} ({best[0]:.2f} s)")


if __name__ == "__main__":
    main()
