"""Chunks as tasks on a Dask cluster: ``--workers N`` (a local cluster of N processes) or
``--scheduler ADDRESS`` (a running ``dask scheduler`` with ``dask worker ADDRESS`` processes).

This module imports ``distributed`` only inside :func:`open_executor`'s Dask branch, so the
default in-process run never loads Dask. What it guarantees:

* the work (design, x₀, settings) is scattered to the workers once; a task carries only its
  chunk index, and returns ``(index, umpc version, arrays)``;
* every worker runs one thread, BLAS single-threaded (``threadpool_limits(1)`` around each
  chunk; local workers also get ``OMP_NUM_THREADS=1``), like the CLI;
* a worker whose umpc version differs from this one is refused, at connect and on every
  result (it could give another answer): exit 2 naming the worker;
* a scheduler that cannot be reached within ``UMPC_CONNECT_TIMEOUT`` seconds (default
  :data:`DEFAULT_CONNECT_TIMEOUT_S`), or that has no worker by then: exit 2 naming it;
* a worker that dies mid-chunk: Dask reruns the chunk elsewhere (chunks are pure), the
  answer is unchanged.
"""

from __future__ import annotations

import logging
import os
import re
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from umpc_cli import __version__
from umpc_cli.distributed.chunks import Arrays, ChunkWork, Executor, InProcess
from umpc_cli.distributed.malloc import MMAP_THRESHOLD_B, TRIM_THRESHOLD_B, keep_freed_memory
from umpc_cli.errors import BadInputError

DEFAULT_CONNECT_TIMEOUT_S = 5.0
TIMEOUT_ENV = "UMPC_CONNECT_TIMEOUT"
_ADDRESS = re.compile(
    r"^(?:(?:tcp|tls|ws|wss|ucx)://)?"
    r"(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?)"
    r":(?P<port>\d{1,5})$")
_SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                      "MKL_NUM_THREADS": "1"}
# A local cluster shares the machine with the client: single-threaded BLAS, glibc's malloc
# thresholds of umpc_cli.distributed.malloc instead of Dask's MALLOC_TRIM_THRESHOLD_=65536
# (the nanny also writes these into this process's os.environ), no statistical profiler sampling
# the task every 10 ms, and the periodic monitors (memory, system, work stealing, event-loop
# ticks) at 1-5 s instead of 20-500 ms: measured idle, 8 % of a core → 2 % over 3 processes.
_LOCAL_CLUSTER_CONFIG = {
    "distributed.nanny.pre-spawn-environ": {
        **_SINGLE_THREAD_ENV, "MALLOC_TRIM_THRESHOLD_": str(TRIM_THRESHOLD_B),
        "MALLOC_MMAP_THRESHOLD_": str(MMAP_THRESHOLD_B)},
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1000ms",
    "distributed.admin.system-monitor.interval": "5000ms",
    "distributed.scheduler.work-stealing-interval": "1000ms",
    "distributed.admin.tick.interval": "1000ms",
}
TARGET_TASK_S = 1.0
MAX_BATCH = 32


@dataclass(frozen=True, slots=True)
class ClusterOptions:
    """Validated ``--workers`` / ``--scheduler`` (exactly one is set)."""

    workers: int | None
    scheduler: str | None
    timeout_s: float


def connect_timeout() -> float:
    """Seconds to wait for a scheduler (``UMPC_CONNECT_TIMEOUT``, default 5)."""
    text = os.environ.get(TIMEOUT_ENV)
    if text is None:
        return DEFAULT_CONNECT_TIMEOUT_S
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0.0 < value <= 3600.0:
        raise BadInputError(f"{TIMEOUT_ENV}={text!r}: expected seconds in (0, 3600]")
    return value


def max_workers() -> int:
    """Most local workers ``--workers`` may start: 4 per core the machine has (each is a
    process of its own; more only compete for the same cores and memory)."""
    return 4 * (os.cpu_count() or 1)


def cluster_options(workers: int | None, scheduler: str | None) -> ClusterOptions | None:
    """Check ``--workers``/``--scheduler`` before any work; ``None`` means in-process."""
    if workers is not None and scheduler is not None:
        raise BadInputError("--workers and --scheduler exclude each other: --workers N starts "
                            "a local cluster, --scheduler ADDRESS uses a running one")
    if workers is not None and workers < 1:
        raise BadInputError(f"--workers must be ≥ 1, got {workers}")
    if workers is not None and workers > max_workers():
        raise BadInputError(f"--workers {workers}: at most {max_workers()} local workers on "
                            f"this machine (4 per core, {os.cpu_count() or 1} cores); use "
                            "--scheduler for a larger cluster")
    if scheduler is not None:
        m = _ADDRESS.match(scheduler.strip())
        if m is None or not 1 <= int(m["port"]) <= 65535:
            raise BadInputError(f"--scheduler {scheduler!r}: expected an address like "
                                "tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786)")
        scheduler = scheduler.strip()
    if workers is None and scheduler is None:
        return None
    return ClusterOptions(workers, scheduler, connect_timeout())


@contextmanager
def open_executor(options: ClusterOptions | None) -> Iterator[Executor]:
    """The executor of the options: in-process, a local cluster, or a running scheduler
    (closed on exit; a local cluster is shut down)."""
    if options is None:
        yield InProcess()
        return
    import dask
    from distributed import Client, LocalCluster

    cluster = None
    if options.workers is not None:
        with dask.config.set(_LOCAL_CLUSTER_CONFIG):
            cluster = LocalCluster(n_workers=options.workers, threads_per_worker=1,
                                   processes=True, host="127.0.0.1", dashboard_address=None,
                                   silence_logs=logging.ERROR, env=dict(_SINGLE_THREAD_ENV))
        address = cluster.scheduler_address
    else:
        address = str(options.scheduler)
        probe_scheduler(address, options.timeout_s)
    try:
        try:
            client = Client(cluster if cluster is not None else address,
                            timeout=options.timeout_s, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise BadInputError(f"cannot reach the Dask scheduler at {address} within "
                                f"{options.timeout_s:g} s ({type(exc).__name__}); start it "
                                f"with `dask scheduler`, or raise {TIMEOUT_ENV}") from None
        except (MemoryError, ValueError, TypeError, EOFError) as exc:
            raise BadInputError(f"{address} does not speak the Dask protocol "
                                f"({type(exc).__name__})") from None
        try:
            yield DaskExecutor(client, address, options.timeout_s)
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()


MAX_HANDSHAKE_BYTES = 1 << 20
"""Largest first message accepted from a scheduler (its handshake is about 200 bytes)."""


def probe_scheduler(address: str, timeout_s: float) -> None:
    """Connect to a plain-TCP scheduler and read its handshake message (a Dask TCP server
    writes it first: an 8-byte length, then the frames) within ``timeout_s`` in all,
    before Dask's own client (whose handshake wait is not bounded by the connect timeout,
    and which allocates whatever length a garbage answer claims).

    Raises
    ------
    BadInputError
        Unreachable, silent, or not answering like a Dask scheduler within ``timeout_s``.
    """
    import socket
    import struct

    if "://" in address and not address.startswith("tcp://"):
        return  # tls/ws/ucx: Dask's own connect (and its timeout) only
    m = _ADDRESS.match(address)
    if m is None:  # pragma: no cover - cluster_options validated it
        raise BadInputError(f"--scheduler {address!r}: not an address")
    host, port = m["host"].strip("[]"), int(m["port"])
    deadline = time.monotonic() + timeout_s

    def left() -> float:
        t = deadline - time.monotonic()
        if t <= 0:
            raise TimeoutError
        return t

    def read(sock: socket.socket, n: int) -> bytes:
        buf = b""
        while len(buf) < n:
            sock.settimeout(left())
            part = sock.recv(n - len(buf))
            if not part:
                raise EOFError
            buf += part
        return buf

    try:
        with socket.create_connection((host, port), timeout=timeout_s) as sock:
            (size,) = struct.unpack("<Q", read(sock, 8))
            if not 0 < size <= MAX_HANDSHAKE_BYTES:
                raise ValueError(size)
            read(sock, size)
    except TimeoutError:
        raise BadInputError(f"the Dask scheduler at {address} did not complete its handshake "
                            f"within {timeout_s:g} s ({TIMEOUT_ENV}); is it a Dask scheduler?"
                            ) from None
    except OSError as exc:
        raise BadInputError(f"cannot reach the Dask scheduler at {address} within "
                            f"{timeout_s:g} s ({exc.strerror or type(exc).__name__}); start "
                            f"it with `dask scheduler`, or raise {TIMEOUT_ENV}") from None
    except (EOFError, ValueError):
        raise BadInputError(f"{address} does not answer like a Dask scheduler (no valid "
                            "handshake): check the address") from None


def _worker_version() -> str:
    return __version__


def _run_chunks(work: ChunkWork, indices: tuple[int, ...]
                ) -> tuple[tuple[int, ...], str, str, list[Arrays], float]:
    """One task: chunks ``indices`` of the scattered ``work``, BLAS single-threaded; returns
    ``(indices, umpc version, worker address, arrays per chunk, compute seconds)``."""
    from distributed import get_worker
    from threadpoolctl import threadpool_limits

    keep_freed_memory()
    t = time.perf_counter()
    with threadpool_limits(limits=1):
        out = [work.compute(i) for i in indices]
    return indices, __version__, get_worker().address, out, time.perf_counter() - t


def batch_size(per_chunk_s: float | None, remaining: int, threads: int,
               max_batch: int = MAX_BATCH) -> int:
    """Chunks per task: enough for :data:`TARGET_TASK_S` of compute, so that Dask's
    per-task cost (a few ms of scheduler, transfer and bookkeeping) is spread over several
    chunks, but at most ``remaining / (2 · threads)`` so that every worker thread still gets
    about two tasks of what is left (balance at the end), and at most ``max_batch``.
    Before any chunk has been timed, one chunk per task.

    The batching changes no result: a chunk is a pure function of the work and its index,
    and chunks are still stored and delivered one by one, in index order.
    """
    if per_chunk_s is None or remaining <= 0:
        return 1
    want = int(TARGET_TASK_S / max(per_chunk_s, 1e-6))
    return max(1, min(want, remaining // (2 * max(1, threads)), max_batch))


def _refuse(worker: str, version: Any) -> BadInputError:  # noqa: ANN401
    return BadInputError(f"Dask worker {worker} runs umpc {version}, this client umpc "
                         f"{__version__}: refused (it could give another answer); install "
                         "the same version on every worker")


class DaskExecutor:
    """Chunks as Dask tasks of one or more consecutive chunks (:func:`batch_size`); at most
    ``window`` tasks in flight (more are submitted as they finish, in index order), the
    rest cancelled when the caller stops early."""

    def __init__(self, client: Any, address: str, timeout_s: float) -> None:  # noqa: ANN401
        self.client, self.address = client, address
        try:
            client.wait_for_workers(1, timeout=timeout_s)
        except (TimeoutError, OSError):
            raise BadInputError(f"the Dask scheduler at {address} has no worker after "
                                f"{timeout_s:g} s; start some with `dask worker {address}`"
                                ) from None
        try:
            versions = client.run(_worker_version)
        except Exception as exc:  # noqa: BLE001 - any failure to run umpc there is a refusal
            raise BadInputError(f"the Dask workers at {address} cannot run umpc "
                                f"({type(exc).__name__}: {exc}); install umpc {__version__} "
                                "on every worker") from None
        for worker, version in sorted(versions.items()):
            if version != __version__:
                raise _refuse(worker, version)
        info = client.scheduler_info()["workers"]
        self.workers = len(info)
        self.threads = sum(int(w.get("nthreads", 1)) for w in info.values())
        self.window = max(4, 4 * self.threads)
        self.max_batch = MAX_BATCH  # 1: a task per chunk
        self.tasks = 0  # tasks submitted (chunks / tasks is the mean batch)

    @contextmanager
    def stream(self, work: ChunkWork, indices: list[int]
               ) -> Iterator[Iterator[tuple[int, Arrays]]]:
        from distributed import as_completed

        client = self.client
        [handle] = client.scatter([work], broadcast=True, hash=False)
        tag = uuid.uuid4().hex[:12]
        todo = list(indices)
        pos = [0]
        timing = {"chunks": 0, "seconds": 0.0}
        live: dict[str, Any] = {}

        def submit_next() -> Any | None:  # noqa: ANN401 - a distributed.Future
            remaining = len(todo) - pos[0]
            if remaining <= 0:
                return None
            per_chunk = (timing["seconds"] / timing["chunks"]) if timing["chunks"] else None
            b = batch_size(per_chunk, remaining, self.threads, self.max_batch)
            batch = tuple(todo[pos[0]:pos[0] + b])
            pos[0] += b
            f = client.submit(_run_chunks, handle, batch, pure=False,
                              key=f"umpc-chunks-{tag}-{batch[0]}-{batch[-1]}")
            live[f.key] = f
            self.tasks += 1
            return f

        first = [f for f in (submit_next() for _ in range(self.window)) if f is not None]
        done = as_completed(first, with_results=True, loop=client.loop)

        def results() -> Iterator[tuple[int, Arrays]]:
            for f, result in done:  # results gathered as they finish: no round trip each
                batch, version, worker, arrays, seconds = result
                if version != __version__:
                    raise _refuse(worker, version)
                live.pop(f.key, None)
                f.release()
                timing["chunks"] += len(batch)
                timing["seconds"] += seconds
                nxt = submit_next()
                if nxt is not None:
                    done.add(nxt)
                yield from zip(batch, arrays, strict=True)

        try:
            yield results()
        finally:
            if live:
                client.cancel(list(live.values()), force=True)
            client.cancel([handle], force=True)
