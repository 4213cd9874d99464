"""Issue 23.5: every hostile input ends fast and clean: a scheduler that accepts and never
answers, or answers garbage, is exit 2 within UMPC_CONNECT_TIMEOUT; a matrix shorthand is
refused before it is expanded; --workers is bounded by the machine.

"In seconds" is CPU seconds (this process's, or its children's): what the old code burnt
was CPU, and a loaded machine (CI's other xdist worker) stretches wall time, not CPU time.
Where waiting is the point (a silent scheduler), the bound is wall time, well below dask's
own 30 s connect timeout."""

from __future__ import annotations

import os
import resource
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from . import EX1


def _umpc(*args: str, timeout: float = 60, **env: str) -> tuple[int, str, float, float]:
    """Exit code, stderr, wall seconds and CPU seconds of one ``umpc`` process."""
    def cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    t, c = time.monotonic(), cpu()
    r = subprocess.run([sys.executable, "-m", "umpc_cli", *map(str, args)],
                       capture_output=True, text=True, timeout=timeout,
                       env={**os.environ, **env})
    return r.returncode, r.stderr, time.monotonic() - t, cpu() - c


def _server(answer: bytes | None) -> Iterator[str]:
    """A TCP server that accepts and then sends ``answer`` (or nothing), never closing."""
    srv = socket.create_server(("127.0.0.1", 0))
    conns: list[socket.socket] = []
    stop = threading.Event()

    def serve() -> None:
        srv.settimeout(0.2)
        while not stop.is_set():
            try:
                c, _ = srv.accept()
            except TimeoutError:
                continue
            conns.append(c)
            if answer:
                c.sendall(answer)

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    try:
        yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    finally:
        stop.set()
        th.join()
        for c in conns:
            c.close()
        srv.close()


@pytest.fixture
def silent() -> Iterator[str]:
    yield from _server(None)


@pytest.fixture
def garbage() -> Iterator[str]:
    yield from _server(b"HTTP/1.1 400 Bad Request\r\n\r\n" + b"\xff" * 64)


@pytest.mark.parametrize("kind", ["silent", "garbage"])
def test_a_scheduler_that_does_not_speak_dask_is_exit_2_in_time(
        kind: str, request: pytest.FixtureRequest, tmp_path: Path) -> None:
    address = request.getfixturevalue(kind)
    code, err, took, _ = _umpc("simulate", EX1, "--runs", "10", "--steps", "3",
                               "--scheduler", address, "-o", tmp_path,
                               UMPC_CONNECT_TIMEOUT="2")
    assert code == 2 and address in err and "Traceback" not in err, err
    # the timeout, start-up and the design (wall: 3-4 s idle, 14 s at load 9), far below
    # dask's own 30 s connect timeout, which the old code waited for
    assert took < 2 + 20, took


@pytest.mark.parametrize("field", ["Q: {eye: 100000000, scale: 1}", "Q: {eye: 1001}"])
def test_a_matrix_shorthand_is_refused_before_it_is_expanded(field: str,
                                                             tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(EX1.read_text().replace("Q: {eye: 2, scale: 1}", field))
    code, err, _, cpu = _umpc("validate", spec, timeout=30)
    assert code == 2 and "cost.Q" in err and "at most 1000" in err, err
    assert cpu < 10


def test_workers_are_bounded_by_the_machine(tmp_path: Path) -> None:
    code, err, _, _ = _umpc("simulate", EX1, "--runs", "10", "--workers", "100000", "-o",
                            tmp_path, timeout=30)
    assert code == 2 and "--workers" in err and "cores" in err, err


def test_the_api_has_the_cli_size_budget() -> None:
    import umpc

    design = umpc.design(umpc.load_spec(EX1))
    t = time.process_time()
    with pytest.raises(umpc.errors.UmpcError, match="memory budget"):
        umpc.simulate(design, runs=10**12, steps=20)
    assert time.process_time() - t < 5


def test_any_yaml_under_the_size_limit_is_checked_in_seconds() -> None:
    from umpc_cli.errors import SpecError
    from umpc_cli.spec.yaml_io import MAX_BYTES, parse_yaml

    text = "version: 1\nname: x\nbig: [" + ",".join(["0"] * (MAX_BYTES // 2 - 100)) + "]\n"
    t = time.process_time()
    with pytest.raises(SpecError, match="too many YAML nodes"):
        parse_yaml(text)
    assert time.process_time() - t < 4  # CPU: about 1.5 s (40 s before)


def test_a_huge_x0_is_refused_at_once(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(EX1.read_text().replace("x0: [48.5, -8.4]", "x0: [1.0e308, -8.4]"))
    code, err, _, cpu = _umpc("simulate", spec, "--runs", "10", "--steps", "3", "-o",
                              tmp_path / "o", timeout=60)
    assert code == 2 and "simulation.x0" in err and "magnitude" in err, err
    assert cpu < 10  # was 19-74 s before a solver gave up (exit 1)


def _with_w(points: np.ndarray | None = None, **kind: object) -> dict:
    import yaml

    spec = yaml.safe_load(EX1.read_text())
    spec["disturbance"]["set"] = kind or {"vertices": points.tolist()}
    return spec


@pytest.mark.parametrize("kind", ["vertices", "polytope"])
def test_a_huge_vertex_or_facet_list_is_refused_in_seconds(kind: str) -> None:
    """A W of 20,000 vertices (all extreme, on a circle) ran for minutes (2,000 did not end
    in 120 s): refused at once, naming the field; one of 1000 passes the check."""
    import umpc

    th = np.linspace(0, 2 * np.pi, 20_000, endpoint=False)
    V = 0.1 * np.c_[np.cos(th), np.sin(th)]
    spec = (_with_w(V) if kind == "vertices" else
            _with_w(polytope={"A": np.c_[np.cos(th), np.sin(th)].tolist(),
                              "b": [0.1] * th.size}))
    t = time.process_time()
    with pytest.raises(umpc.errors.SpecError, match=f"disturbance.set.{kind}: 20000 ") as e:
        umpc.Spec.from_dict(spec)
    assert time.process_time() - t < 10, "refused, but not in time"
    assert "at most 1000" in str(e.value)
    umpc.Spec.from_dict(_with_w(V[::20]))  # 1000 vertices: a valid spec
