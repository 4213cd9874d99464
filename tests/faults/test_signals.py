"""Issue 23.7: SIGTERM and SIGHUP are handled like Ctrl-C (finished chunks kept, one line,
the JSON error document under --json), exit 143 / 129; Ctrl-C at any moment after start
is exit 130 with one line, never a traceback."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from . import EX1


def _start(out: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "umpc_cli", "simulate", str(EX1), "--runs",
                             "1000000", "--steps", "6", "-o", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "COLUMNS": "200"})


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_sigterm_and_sighup_are_like_ctrl_c(sig: signal.Signals, code: int,
                                            tmp_path: Path) -> None:
    out = tmp_path / "o"
    p = _start(out, "--json")
    chunks = out / ".chunks"
    deadline = time.monotonic() + 90
    while p.poll() is None and time.monotonic() < deadline:  # once a chunk is kept
        if chunks.exists() and any(chunks.rglob("chunk-*.npz")):
            break
        time.sleep(0.05)
    p.send_signal(sig)
    stdout, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    lines = [ln for ln in err.splitlines() if "error" in ln]
    assert len(lines) == 1 and "Interrupted" in lines[0] and "resume" in lines[0], err
    assert "Traceback" not in err
    assert "Traceback" not in err
    doc = json.loads(stdout.strip().splitlines()[-1])
    assert doc["exit_code"] == code and doc["error"]["type"].startswith("Interrupted")
    assert any(chunks.rglob("chunk-*.npz"))  # finished chunks kept for a resume


def _wait_for_handlers(p: subprocess.Popen[str], timeout: float = 30.0) -> None:
    """Until umpc has installed its handlers (SIGTERM caught, /proc/PID/status's SigCgt).

    Before that the signal meets CPython's start-up (site, the editable install's import
    hook), not umpc: at load 9 even ``python -c pass`` takes 0.18 s, and SIGTERM 0.15 s
    after the start killed the process (-15). "At any moment after start" is measured from
    here; without /proc, from the process's start."""
    status = Path(f"/proc/{p.pid}/status")
    deadline = time.monotonic() + timeout
    while status.exists() and p.poll() is None and time.monotonic() < deadline:
        caught = next((ln for ln in status.read_text().splitlines()
                       if ln.startswith("SigCgt:")), None)
        if caught is None or int(caught.split()[1], 16) >> (signal.SIGTERM - 1) & 1:
            return
        time.sleep(0.005)


@pytest.mark.parametrize("after_s", [0.0, 0.15, 0.3, 0.6, 1.2])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_early_signal_is_one_line_and_json(after_s: float, sig: signal.Signals,
                                              tmp_path: Path) -> None:
    p = _start(tmp_path / "o", "--json")
    _wait_for_handlers(p)
    time.sleep(after_s)
    p.send_signal(sig)
    stdout, err = p.communicate(timeout=60)
    assert p.returncode == 128 + sig, err
    assert "Traceback" not in err and len([ln for ln in err.splitlines() if "error" in ln]) == 1
    doc = json.loads(stdout.strip().splitlines()[-1])
    assert doc["exit_code"] == 128 + sig


_SWALLOWING = """
import os, signal, sys
from umpc_cli.distributed import tasks

compute = tasks.SimulationChunks.compute


def swallowing(self, index):  # a library that swallows the interrupt (a bare except:)
    if index == 2:
        try:
            os.kill(os.getpid(), signal.{sig})
            for _ in range(10 ** 6):  # the handler runs here, between bytecodes
                pass
        except KeyboardInterrupt:
            sys.stderr.write("swallowed\\n")
    return compute(self, index)


tasks.SimulationChunks.compute = swallowing
sys.argv = ["umpc", *sys.argv[1:]]
from umpc_cli.__main__ import run

run()
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_swallowed_signal_still_stops_the_run(sig: signal.Signals, tmp_path: Path) -> None:
    """The interrupt's exception is lost inside library code (chunk 2 catches it): the next
    progress step raises it again, so the run still stops (it would go on for 10⁶ runs)."""
    out = tmp_path / "o"
    p = subprocess.run([sys.executable, "-c", _SWALLOWING.format(sig=sig.name), "simulate",
                        str(EX1), "--runs", "1000000", "--steps", "6", "-o", str(out),
                        "--json"], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "COLUMNS": "200"})
    assert "swallowed" in p.stderr
    assert p.returncode == 128 + sig, p.stderr
    assert "Traceback" not in p.stderr
    assert len([ln for ln in p.stderr.splitlines() if "error" in ln]) == 1, p.stderr
    doc = json.loads(p.stdout.strip().splitlines()[-1])
    assert doc["exit_code"] == 128 + sig
    assert len(list(out.glob(".chunks/*/chunk-*.npz"))) <= 4  # stopped right after chunk 2


def test_a_signal_ignored_at_start_stays_ignored(tmp_path: Path) -> None:
    """``nohup umpc …``: SIGHUP ignored by the parent stays ignored (the run finishes)."""
    out = tmp_path / "o"
    p = subprocess.Popen([sys.executable, "-m", "umpc_cli", "simulate", str(EX1), "--runs",
                          "20000", "--steps", "6", "-o", str(out), "--json"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    deadline = time.monotonic() + 90
    while p.poll() is None and time.monotonic() < deadline:  # the run is under way
        if any(out.glob(".chunks/*/chunk-*.npz")):
            break
        time.sleep(0.02)
    p.send_signal(signal.SIGHUP)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert (out / "simulation.json").exists()


_IN_A_FINALIZER = """
import os, signal, sys
from umpc_cli.cli import signals

signals.install()


class Finalized:
    def __del__(self):  # the signal's exception raised where CPython cannot raise it
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10 ** 6):
            pass
        sys.stderr.write("finalizer done\\n")


Finalized()
sys.argv = ["umpc", *sys.argv[1:]]
from umpc_cli.__main__ import run

run()
"""


def test_an_interrupt_lost_in_a_finalizer_is_exit_130_without_a_traceback(
        tmp_path: Path) -> None:
    """CPython prints "Exception ignored in: …" and a traceback for an exception raised in
    a finalizer (seen: importlib's module-lock callback) and goes on: umpc prints neither,
    and stops once its imports are done, before any work."""
    p = subprocess.run([sys.executable, "-c", _IN_A_FINALIZER, "simulate", str(EX1),
                        "--runs", "1000000", "--steps", "6", "-o", str(tmp_path / "o"),
                        "--json"], capture_output=True, text=True, timeout=120)
    assert "finalizer done" not in p.stderr  # the handler did raise inside __del__
    assert "Traceback" not in p.stderr and "Exception ignored" not in p.stderr, p.stderr
    assert p.returncode == 130, p.stderr
    assert [ln for ln in p.stderr.splitlines() if "error" in ln] == [
        "error (Interrupted): interrupted (SIGINT) while starting; nothing was done"]
    assert json.loads(p.stdout.strip().splitlines()[-1])["exit_code"] == 130
    assert not (tmp_path / "o").exists()
