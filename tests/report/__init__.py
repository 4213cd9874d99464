"""Tests of the report layer: artifact schemas, the HTML report, a headless browser.

Helpers shared by the test modules write real artifacts through the CLI.
"""

from __future__ import annotations

from pathlib import Path

from umpc_cli.cli.app import main

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "thesis"
EX1 = CONFIGS / "ch3_ex1_double_integrator.yaml"
CH7 = CONFIGS / "ch7_mwps_double_integrator.yaml"
CART3 = CONFIGS.parent / "examples" / "cart3.yaml"


def cli(*args: str | Path) -> int:
    """Run ``umpc ARGS`` in-process; the exit code."""
    return main([str(a) for a in args])


def ex1_artifacts(folder: Path, runs: int = 50) -> Path:
    """design.json, simulation.json and trajectories.npz of thesis Example 3.1."""
    assert cli("design", EX1, "-o", folder, "--quiet") == 0
    assert cli("simulate", EX1, "-o", folder, "--runs", runs, "--quiet") == 0
    return folder


def ex1_comparison(folder: Path, runs: int = 10) -> Path:
    """comparison.json of Example 3.1 under the four chapter-3 tube methods (from the
    spec's x₀ = [48.5, −8.4], outside the domains of the rigid tubes: those two are
    refused, the command exits 1 and comparison.json holds all four)."""
    assert cli("compare", EX1, "--methods",
               "tube-tvcs,tube-chisci,tube-mayne-langson,tube-rigid",
               "-o", folder, "--runs", runs, "--quiet") == 1
    return folder


def ch7_certificate(folder: Path, missions: int = 200) -> Path:
    """certificate.json of the chapter-7 double integrator."""
    assert cli("verify-mwps", CH7, "-o", folder, "--missions", missions, "--quiet") == 0
    return folder


def cart3_artifacts(folder: Path, runs: int = 30, steps: int = 40) -> Path:
    """design.json, simulation.json and trajectories.npz of the 3-state cart (names, units,
    dt = 0.05 s)."""
    assert cli("design", CART3, "-o", folder, "--quiet") == 0
    assert cli("simulate", CART3, "-o", folder, "--runs", runs, "--steps", steps,
               "--quiet") == 0
    return folder


def reseal(folder: Path) -> Path:
    """Re-hash the files of ``folder``'s manifest as they are now: an edited artifact that
    still looks like a complete set, to test what the report checks beyond the manifest."""
    import json

    from umpc_cli.artifacts.publish import MANIFEST, file_sha256

    path = folder / MANIFEST
    doc = json.loads(path.read_text())
    for s in doc["sets"].values():
        s["files"] = {f: file_sha256(folder / f) for f in s["files"] if (folder / f).exists()}
    path.write_text(json.dumps(doc))
    return folder
