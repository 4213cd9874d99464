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

from . import cart3_artifacts, ch7_certificate, cli, ex1_artifacts, ex1_comparison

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
    for name in ("design.json", "manifest.json"):
        shutil.copy(full / name, design_only / name)
    cert = ch7_certificate(tmp_path_factory.mktemp("ch7"))
    cart3 = cart3_artifacts(tmp_path_factory.mktemp("cart3"))
    for folder in (full, design_only, cert, cart3):
        assert cli("report", folder, "--quiet") == 0
    return {"full": full / "report.html", "design-only": design_only / "report.html",
            "certificate": cert / "report.html", "cart3": cart3 / "report.html"}


def _run(chromium: str, tmp: Path, *args: str) -> subprocess.CompletedProcess:
    profile = tmp / "profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run([chromium, *FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, text=True, timeout=120, check=False)


SECTIONS = {"full": ["overview", "summary", "checks", "sets", "trajectories", "tube",
                     "domains", "violations", "value", "solver"],
            "design-only": ["overview", "summary", "checks", "sets", "solver"],
            "certificate": ["overview", "summary", "certificate"],
            "cart3": ["overview", "summary", "checks", "sets", "trajectories", "tube",
                      "violations", "value", "solver"]}


@pytest.fixture(scope="module")
def rendered(chromium: str, reports: dict[str, Path],
             tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[str, str, Path]]:
    """Each report opened once: (its DOM, the browser's log, a screenshot); both tests below
    read these, so the browser starts twice per report, not four times."""
    tmp = tmp_path_factory.mktemp("chromium")
    out = {}
    for name, path in reports.items():
        dom = _run(chromium, tmp, "--dump-dom", "--enable-logging=stderr", "--v=0",
                   path.as_uri())
        assert dom.returncode == 0, dom.stderr[-2000:]
        shot = tmp / f"{name}.png"
        res = _run(chromium, tmp, f"--screenshot={shot}", "--window-size=1280,2000",
                   path.as_uri())
        assert res.returncode == 0, res.stderr[-2000:]
        keep = os.environ.get("UMPC_KEEP_SCREENSHOTS")
        if keep:
            shutil.copy(shot, Path(keep) / shot.name)
        out[name] = (dom.stdout, dom.stderr, shot)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SECTIONS))
def test_report_renders_in_chromium(rendered: dict[str, tuple[str, str, Path]],
                                    name: str) -> None:
    dom, log, shot = rendered[name]
    console = [line for line in log.splitlines()  # the page has no script: any
               if re.search(r":CONSOLE|Uncaught|net::ERR_", line)]  # message is a fault
    assert not console, "\n".join(console)
    assert re.findall(r'<section id="([a-z-]+)"', dom) == SECTIONS[name]
    figures = re.findall(r'<figure id="fig-[^"]+".*?</figure>', dom, flags=re.S)
    assert figures, "no figure in the rendered DOM"
    for fig in figures:
        assert "<svg" in fig and 'id="axes_1"' in fig
    assert shot.exists() and shot.stat().st_size > 20_000  # a rendered page, not a blank one


def _section(dom: str, key: str) -> str:
    m = re.search(rf'<section id="{key}".*?</section>', dom, flags=re.S)
    assert m, f"no section {key}"
    return m.group(0)


def _figure(dom: str, key: str) -> str:
    m = re.search(rf'<figure id="fig-{key}".*?</figure>', dom, flags=re.S)
    assert m, f"no figure {key}"
    return m.group(0)


def _texts(svg: str) -> list[str]:
    """The text matplotlib drew (it keeps each string as a comment beside its glyph paths)."""
    return [t.strip() for t in re.findall(r"<!-- (.*?) -->", svg, flags=re.S)]


@pytest.mark.slow
def test_report_reads_for_a_manager(rendered: dict[str, tuple[str, str, Path]]) -> None:
    """What issue #15 asked of the rendered page, checked in the browser's DOM (screenshots
    of each page: the fixture, kept with UMPC_KEEP_SCREENSHOTS=DIR)."""
    doms = {}
    for name, (dom, _, _) in rendered.items():
        doms[name] = dom
        # a summary first: the verdict and prose, then the key numbers
        first = re.findall(r'<section id="([a-z-]+)"', dom)[0]
        assert first == "overview"
        over = _section(dom, "overview")
        assert re.search(r'class="verdict (pass|fail)"', over)
        assert over.count('class="lead"') >= 1
        # no raw field names anywhere on the page
        text = re.sub(r"<(svg|style).*?</\1>", "", dom, flags=re.S)
        for raw in ("boole_mwps", "boole mwps", "timings_s", "stagewise_level", "solve_time_s"):
            assert raw not in text, raw
    full, cert, cart = doms["full"], doms["certificate"], doms["cart3"]
    assert "Designed:" in full and "Simulated:" in full and "common closed-loop cost" in full
    cover = _section(cert, "overview")
    assert "mission-wide probability of safety" in cover and "at least" in cover
    assert "the decision is: certified" in cover
    # violation plot: the Clopper–Pearson upper bound as a line, the legend below the axes
    viol = _texts(_figure(full, "violations"))
    assert any("Clopper–Pearson upper bound" in t for t in viol)
    # (that the legend sits outside the axes: tests/report/test_figures.py)
    # the two averaged-value-function plots say from which x₀
    for key in ("value", "value-compare"):
        assert any("x₀ = (" in t for t in _texts(_figure(full, key))), key
    # Ex. 3.1's tightened sets: a zoom panel where the tightening is visible
    assert "zoom" in _texts(_figure(full, "tightened"))
    # timings that add up: the steps, what no step covers, and what the total holds
    solver = _section(full, "solver")
    assert "other (not in the steps above)" in solver and "total: wall time" in solver
    # n = 3: names, units, time in seconds, projections of the sets and of the tube
    labels = _texts(_figure(cart, "sets-projections"))
    assert {"p [m]", "v [m/s]", "F [N]"} <= set(labels)
    assert "time t [s]" in _texts(_figure(cart, "states"))
    assert "projected" in _section(cart, "tube")
    assert "p = 0.6 m" in _section(cart, "overview")
