"""Monte Carlo on Dask (127.0.0.1 only): the same artifacts as in-process, a worker killed
mid-run changes nothing, an unreachable scheduler or a foreign umpc version is exit 2."""

from __future__ import annotations

import json
import os
import signal
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from distributed import Client, LocalCluster

from umpc_cli.cli.app import main

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "thesis"
EX31 = CONFIGS / "ch3_ex1_double_integrator.yaml"
CH7 = CONFIGS / "ch7_mwps_double_integrator.yaml"
VOLATILE = {"created", "timings_s", "workers"}  # what may differ between executors


def _doc(path: Path) -> dict:
    doc = json.loads(path.read_text())
    for key in VOLATILE:
        doc.pop(key, None)
    if "solver" in doc:
        doc["solver"].pop("solve_time_s")
        doc["solver"].get("controller", {}).pop("profile_s", None)
    return doc


@pytest.fixture(scope="module")
def cluster():  # noqa: ANN201
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=40) as c, \
            Client(c, set_as_default=False) as client:
        yield c, client


def test_two_local_workers_simulate_like_in_process(tmp_path: Path) -> None:
    args = ["simulate", str(EX31), "--runs", "3500", "--steps", "8", "--quiet"]
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    assert main([*args, "-o", str(tmp_path / "b"), "--workers", "2"]) == 0
    a, b = tmp_path / "a", tmp_path / "b"
    assert json.loads((b / "simulation.json").read_text())["workers"] == 2
    assert json.loads((a / "simulation.json").read_text())["workers"] == 0
    assert _doc(a / "simulation.json") == _doc(b / "simulation.json")
    ta, tb = np.load(a / "trajectories.npz"), np.load(b / "trajectories.npz")
    assert ta.files == tb.files
    for key in ("x", "u", "w", "z", "status", "value"):
        assert np.array_equal(ta[key], tb[key], equal_nan=True), key
    assert not (b / ".chunks").exists()


def test_scheduler_verify_mwps_like_in_process(tmp_path: Path, cluster) -> None:  # noqa: ANN001
    args = ["verify-mwps", str(CH7), "--missions", "9000", "--quiet"]
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    assert main([*args, "-o", str(tmp_path / "b"), "--scheduler",
                 cluster[0].scheduler_address]) == 0
    a, b = _doc(tmp_path / "a" / "certificate.json"), _doc(tmp_path / "b" / "certificate.json")
    assert a == b and a["missions"] == 9000


def test_sequential_certificate_on_the_cluster_stops_where_in_process_does(
        tmp_path: Path, cluster) -> None:  # noqa: ANN001
    """``--missions auto`` decides after every chunk in index order: the same stopping
    point and certificate whatever order the workers finish in."""
    args = ["verify-mwps", str(CH7), "--missions", "auto", "--threshold", "0.99", "--quiet"]
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    assert main([*args, "-o", str(tmp_path / "b"), "--scheduler",
                 cluster[0].scheduler_address]) == 0
    a, b = _doc(tmp_path / "a" / "certificate.json"), _doc(tmp_path / "b" / "certificate.json")
    assert a == b and a["decision"] == "certified"
    assert a["missions"] < a["sequential"]["max_missions"]  # it stopped early


def test_compare_on_the_cluster_like_in_process(tmp_path: Path, cluster) -> None:  # noqa: ANN001
    args = ["compare", str(EX31), "--methods", "tube-tvcs,tube-rigid", "--runs", "1500",
            "--steps", "6", "--quiet"]
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    assert main([*args, "-o", str(tmp_path / "b"), "--scheduler",
                 cluster[0].scheduler_address]) == 0

    def strip(path: Path) -> dict:
        doc = _doc(path)
        for entry in doc["methods"].values():
            entry.pop("solve_time_s")
        return doc

    assert strip(tmp_path / "a" / "comparison.json") == strip(tmp_path / "b" / "comparison.json")


def test_a_worker_killed_mid_run_gives_the_same_certificate(tmp_path: Path,
                                                            cluster) -> None:  # noqa: ANN001
    c, client = cluster
    args = ["verify-mwps", str(CH7), "--missions", "24000", "--quiet"]
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    chunks = tmp_path / "b" / ".chunks"
    seen: dict[str, int] = {}

    def kill_when_running() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            done = len(list(chunks.rglob("chunk-*.npz"))) if chunks.exists() else 0
            if done >= 2:  # the run is under way, most chunks still to come
                seen["done_at_kill"] = done
                os.kill(victim, signal.SIGKILL)
                return
            time.sleep(0.01)

    killer = threading.Thread(target=kill_when_running)
    killer.start()
    code = main([*args, "-o", str(tmp_path / "b"), "--scheduler", c.scheduler_address])
    killer.join()
    assert code == 0
    assert "done_at_kill" in seen and seen["done_at_kill"] < 12  # 12 chunks of 2000
    assert victim not in client.run(os.getpid).values()  # it really died (and was replaced)
    assert _doc(tmp_path / "a" / "certificate.json") == _doc(tmp_path / "b" / "certificate.json")


def test_unreachable_scheduler_is_exit_2_naming_it(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    monkeypatch.setenv("UMPC_CONNECT_TIMEOUT", "1")
    t = time.monotonic()
    code = main(["verify-mwps", str(CH7), "--missions", "100", "-o", str(tmp_path),
                 "--scheduler", address])
    assert code == 2 and time.monotonic() - t < 15
    assert address in capsys.readouterr().err
    assert not (tmp_path / "certificate.json").exists()


@pytest.mark.parametrize("option", [["--workers", "0"], ["--scheduler", "nowhere"],
                                    ["--scheduler", "tcp://127.0.0.1:70000"],
                                    ["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"]])
def test_bad_cluster_options_are_exit_2_before_any_work(tmp_path: Path, option: list[str]
                                                        ) -> None:
    assert main(["simulate", str(EX31), "-o", str(tmp_path), "--quiet", *option]) == 2
    assert not any(tmp_path.iterdir())


def test_a_worker_with_another_umpc_version_is_refused(tmp_path: Path, cluster,  # noqa: ANN001
                                                       monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    import umpc_cli.distributed.cluster as dc

    monkeypatch.setattr(dc, "__version__", "0.0.0-other")  # this client now differs
    code = main(["simulate", str(EX31), "--runs", "50", "-o", str(tmp_path),
                 "--scheduler", cluster[0].scheduler_address])
    assert code == 2
    err = capsys.readouterr().err
    assert "refused" in err and "0.0.0-other" in err


class Noise:
    """Chunk i: a pure function of i (its own seed), fast enough to be batched."""

    n_chunks = 90

    def size(self, index: int) -> int:
        return 10

    def compute(self, index: int) -> dict[str, np.ndarray]:
        return {"v": np.random.default_rng([7, index]).standard_normal(10)}


def test_chunks_batched_into_tasks_arrive_whole_and_in_order(cluster) -> None:  # noqa: ANN001
    """Fast chunks go several to a task; each is still stored and delivered one by one, in
    index order, equal to the in-process chunk; ``stop`` cancels the batches in flight."""
    from umpc_cli.distributed.chunks import InProcess, run_chunks
    from umpc_cli.distributed.cluster import DaskExecutor

    ex = DaskExecutor(cluster[1], cluster[0].scheduler_address, 10.0)
    local: list[tuple[int, np.ndarray]] = []
    run_chunks(Noise(), executor=InProcess(), store=None,
               on_chunk=lambda i, a: local.append((i, a["v"])))
    got: list[tuple[int, np.ndarray]] = []
    run = run_chunks(Noise(), executor=ex, store=None,
                     on_chunk=lambda i, a: got.append((i, a["v"])))
    assert [i for i, _ in got] == list(range(Noise.n_chunks)) and run.computed == 90
    assert all(np.array_equal(a, b) for (_, a), (_, b) in zip(local, got, strict=True))
    assert ex.tasks < Noise.n_chunks  # batches happened
    before = ex.tasks
    stopped = run_chunks(Noise(), executor=ex, store=None, on_chunk=lambda i, a: None,
                         stop=lambda i, a: i == 40)
    assert stopped.stopped and stopped.delivered == 41
    assert ex.tasks - before < Noise.n_chunks


def _worker_settings() -> tuple[str | None, str | None, bool, str | None, list[bool]]:
    import dask

    from umpc_cli.distributed import malloc

    return (os.environ.get("MALLOC_TRIM_THRESHOLD_"), os.environ.get("MALLOC_MMAP_THRESHOLD_"),
            bool(dask.config.get("distributed.worker.profile.enabled")),
            os.environ.get("OMP_NUM_THREADS"), list(malloc._applied))


def test_local_workers_run_without_the_profiler_and_dasks_malloc_trim() -> None:
    """``--workers``: no statistical profiler, glibc's thresholds fixed (Dask's
    MALLOC_TRIM_THRESHOLD_=65536 froze the mmap threshold: ≈ 25 % of a chunk in system
    time), single-threaded BLAS; a chunk sets the thresholds on any worker too."""
    from umpc_cli.distributed.chunks import run_chunks
    from umpc_cli.distributed.cluster import ClusterOptions, open_executor
    from umpc_cli.distributed.malloc import MMAP_THRESHOLD_B, TRIM_THRESHOLD_B

    with open_executor(ClusterOptions(1, None, 10.0)) as ex:
        [before] = ex.client.run(_worker_settings).values()
        run_chunks(Noise(), executor=ex, store=None, on_chunk=lambda i, a: None)
        [after] = ex.client.run(_worker_settings).values()
    assert before == (str(TRIM_THRESHOLD_B), str(MMAP_THRESHOLD_B), False, "1", [])
    assert after[-1] == [True]

def test_x0_law_on_two_workers_like_in_process(tmp_path: Path, cluster) -> None:  # noqa: ANN001
    """Each mission draws its x₀ from its own stream (seed, mission index): the 2 workers of
    the cluster give the certificate and trajectories of the in-process run."""
    example = CONFIGS.parent / "examples" / "mwps_double_integrator_x0_box.yaml"
    addr = cluster[0].scheduler_address
    args = ["verify-mwps", str(example), "--missions", "7000", "--quiet"]
    assert main([*args, "-o", str(tmp_path / "a")]) == 0
    assert main([*args, "-o", str(tmp_path / "b"), "--scheduler", addr]) == 0
    a, b = _doc(tmp_path / "a" / "certificate.json"), _doc(tmp_path / "b" / "certificate.json")
    assert a == b and a["certifies"]["x0"] == {"uniform": {"box": {"lower": [-8.5, -0.5],
                                                                   "upper": [-7.5, 0.5]}}}
    sim = ["simulate", str(example), "--runs", "2500", "--steps", "4", "--quiet"]
    assert main([*sim, "-o", str(tmp_path / "c")]) == 0
    assert main([*sim, "-o", str(tmp_path / "d"), "--scheduler", addr]) == 0
    tc, td = np.load(tmp_path / "c" / "trajectories.npz"), np.load(tmp_path / "d" /
                                                                   "trajectories.npz")
    assert np.array_equal(tc["x"], td["x"]) and len(np.unique(tc["x"][:, 0], axis=0)) == 2500
