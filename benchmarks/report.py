"""Benchmark: ``umpc report`` build time for each thesis config (median of 3).

For every ``configs/thesis/*.yaml`` the artifacts are written once through the CLI
(design, simulate with the spec's run count unless ``--runs``; smpc-mwps capped at 200
runs; verify-mwps for smpc-mwps), then the report is built three times
(:func:`umpc_cli.report.html.build_report`: load + validate + figures + HTML + atomic
write). A config whose design or simulation exits non-zero is reported and skipped.

    python benchmarks/report.py [--runs N] [--keep DIR]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from umpc_cli.cli.app import main
from umpc_cli.report.html import build_report

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "thesis"
MWPS_RUNS = 200


def artifacts(spec: Path, folder: Path, runs: int | None) -> str | None:
    """Write the artifacts of ``spec``; an error string if a command failed."""
    method = spec.read_text()
    mwps = "smpc-mwps" in method
    cmds = [["design", str(spec), "-o", str(folder), "--quiet"]]
    sim = ["simulate", str(spec), "-o", str(folder), "--quiet"]
    if mwps or runs is not None:
        sim += ["--runs", str(MWPS_RUNS if mwps and runs is None else runs)]
    cmds.append(sim)
    if mwps:
        cmds.append(["verify-mwps", str(spec), "-o", str(folder), "--missions",
                     str(MWPS_RUNS), "--quiet"])
    for cmd in cmds:
        code = main(cmd)
        if code not in (0, 1) or not (folder / "design.json").exists():
            return f"{cmd[0]} exited {code}"
    return None


def main_(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=None, help="override the spec's run count")
    ap.add_argument("--keep", type=Path, default=None, help="keep the artifacts here")
    args = ap.parse_args(argv)
    root = args.keep or Path(tempfile.mkdtemp(prefix="umpc-report-bench-"))
    print(f"{'config':38s} {'sections':>8s} {'report KB':>9s} {'median [s]':>10s} "
          f"{'min':>6s} {'max':>6s}")
    for spec in sorted(CONFIGS.glob("*.yaml")):
        folder = root / spec.stem
        err = artifacts(spec, folder, args.runs)
        if err is not None:
            print(f"{spec.stem:38s} skipped: {err}")
            continue
        times, res = [], None
        for _ in range(3):
            t = time.perf_counter()
            res = build_report(folder)
            times.append(time.perf_counter() - t)
        size = res.path.stat().st_size / 1024
        print(f"{spec.stem:38s} {len(res.sections):8d} {size:9.0f} "
              f"{statistics.median(times):10.3f} {min(times):6.3f} {max(times):6.3f}")


if __name__ == "__main__":
    main_()
