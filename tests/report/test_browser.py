"""Headless Chromium opens each report: no console errors, the sections and figures are in
the DOM, and a screenshot is taken (kept in ``tmp_path``).

Needs ``/usr/bin/chromium`` (Debian package ``chromium``); with ``UMPC_INSTALL_CHROMIUM=1``
the fixture installs it with apt-get, otherwise the tests are skipped.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from . import ch7_certificate, cli, ex1_artifacts, ex1_comparison

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-extensions", "--hide-scrollbars")


def _find() -> str | None:
    for name in ("/usr/bin/chromium", "chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.fixture(scope="session")
def chromium() -> str:
    path = _find()
    if path is None and os.environ.get("UMPC_INSTALL_CHROMIUM") == "1":
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        subprocess.run(["apt-get", "install", "-y", "--no-install-recommends", "chromium"],
                       env=env, check=False, capture_output=True, timeout=900)
        path = _find()
    if path is None:
        pytest.skip("headless browser test needs /usr/bin/chromium (Debian package chromium); "
                    "install it or set UMPC_INSTALL_CHROMIUM=1 to let this fixture install it")
    return path


@pytest.fixture(scope="module")
def reports(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    full = ex1_comparison(ex1_artifacts(tmp_path_factory.mktemp("full")))
    design_only = tmp_path_factory.mktemp("design")
    shutil.copy(full / "design.json", design_only / "design.json")
    cert = ch7_certificate(tmp_path_factory.mktemp("ch7"))
    for folder in (full, design_only, cert):
        assert cli("report", folder, "--quiet") == 0
    return {"full": full / "report.html", "design-only": design_only / "report.html",
            "certificate": cert / "report.html"}


def _run(chromium: str, tmp: Path, *args: str) -> subprocess.CompletedProcess:
    profile = tmp / "profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run([chromium, *FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, text=True, timeout=120, check=False)


SECTIONS = {"full": ["summary", "checks", "sets", "trajectories", "tube", "domains",
                     "violations", "value", "solver"],
            "design-only": ["summary", "checks", "sets", "solver"],
            "certificate": ["summary", "certificate"]}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SECTIONS))
def test_report_renders_in_chromium(chromium: str, reports: dict[str, Path], name: str,
                                    tmp_path: Path) -> None:
    url = reports[name].as_uri()
    dom = _run(chromium, tmp_path, "--dump-dom", "--enable-logging=stderr", "--v=0", url)
    assert dom.returncode == 0, dom.stderr[-2000:]
    console = [line for line in dom.stderr.splitlines()  # the page has no script: any
               if re.search(r":CONSOLE|Uncaught|net::ERR_", line)]  # message is a fault
    assert not console, "\n".join(console)
    assert re.findall(r'<section id="([a-z-]+)"', dom.stdout) == SECTIONS[name]
    figures = re.findall(r'<figure id="fig-[^"]+".*?</figure>', dom.stdout, flags=re.S)
    assert figures, "no figure in the rendered DOM"
    for fig in figures:
        assert "<svg" in fig and 'id="axes_1"' in fig
    shot = tmp_path / f"{name}.png"
    res = _run(chromium, tmp_path, f"--screenshot={shot}", "--window-size=1280,2000", url)
    assert res.returncode == 0, res.stderr[-2000:]
    assert shot.exists() and shot.stat().st_size > 20_000  # a rendered page, not a blank one
    keep = os.environ.get("UMPC_KEEP_SCREENSHOTS")
    if keep:
        shutil.copy(shot, Path(keep) / shot.name)
