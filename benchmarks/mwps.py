"""Benchmark: thesis §7.6 (smpc-mwps, Algorithm 2), 10⁵ missions end to end.

Runs the engine of ``verify-mwps`` (:func:`run_chunk`) on the §7.6 spec
(configs/thesis/ch7_mwps_double_integrator.yaml) with the default ``fixed`` sample pools (one
design-seeded pool per step for all missions: independent missions, valid certificate;
chunks of 10⁴ missions), then ``shared`` pools for comparison, then per-mission pools on a
few hundred missions (extrapolated), and reports
where the time goes: estimation of S_k (7.22), scenario sampling + tightening, QP (7.26)
solves (verified batch guesses vs proxsuite), and the rest
(simulation loop, disturbance draws). BLAS is limited to one thread (tiny matrices).

    python benchmarks/mwps.py [--missions 100000] [--per-mission 300]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.simulation.missions import run_chunk
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.core.verification.mwps import certificate, combine
from umpc_cli.core.verification.stats import clopper_pearson
from umpc_cli.spec import load_problem

SPEC = Path(__file__).resolve().parents[1] / "configs/thesis/ch7_mwps_double_integrator.yaml"


def run(pools: str, missions: int, chunk: int, seed: int = 0) -> dict:
    p = load_problem(SPEC)
    mission = {**p.options["mission"], "pools": pools}
    p = replace(p, options={**p.options, "mission": mission})
    t0 = time.perf_counter()
    d = design_function("smpc-mwps")(p)
    ctrl = build_controller(d)
    t1 = time.perf_counter()
    parts, chunk_times = [], []
    for i in range(-(-missions // chunk)):
        tc = time.perf_counter()
        parts.append(run_chunk(d, p.x0, index=i, chunk=chunk, missions=missions, length=11,
                               seed=seed, safe_set=p.X, controller=ctrl))
        chunk_times.append(time.perf_counter() - tc)
    total = time.perf_counter() - t1
    counts = combine(parts)
    qp = {k: sum(b.counts[k] for b in ctrl.batch.values())
          for k in ("unconstrained", "active_set_guess", "dense")}
    return {"pools": pools, "missions": missions, "design_s": t1 - t0, "total_s": total,
            "chunk_median_s": float(np.median(chunk_times)), "profile": dict(ctrl.profile),
            "qp": qp, "counts": counts}


def report(r: dict) -> None:
    c = r["counts"]
    iv = clopper_pearson(c.successes, c.missions, 0.99)
    prof = r["profile"]
    rest = r["total_s"] - sum(prof.values())
    print(f"\n== pools = {r['pools']}: {r['missions']} missions ==")
    print(f"  total {r['total_s']:.2f} s (design {r['design_s']:.2f} s), median chunk "
          f"{r['chunk_median_s']:.2f} s, {1e3 * r['total_s'] / r['missions']:.3f} ms/mission")
    for k, v in {**prof, "simulation loop + disturbances": rest}.items():
        print(f"  {k:<32} {v:8.2f} s  ({100 * v / r['total_s']:5.1f} %)")
    n_qp = sum(r["qp"].values())
    print(f"  QPs: {n_qp} = " + ", ".join(f"{k} {v} ({100 * v / n_qp:.2f} %)"
                                          for k, v in r["qp"].items()))
    print(f"  success {iv.estimate:.5f}, 99 % CI [{iv.lower:.5f}, {iv.upper:.5f}] "
          f"(thesis 0.99880; independent re-implementation 0.9985)")
    for thr in (0.8863, 0.9999):
        cert = certificate(c.successes, c.missions, 0.99, thr)
        print(f"  certificate ≥ {thr}: lower {cert.lower_bound:.5f} → {cert.certified}"
              + ("" if c.independent else " (missions dependent: not a valid certificate)"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--missions", type=int, default=100_000)
    ap.add_argument("--chunk", type=int, default=10_000)
    ap.add_argument("--per-mission", type=int, default=300)
    args = ap.parse_args()
    with threadpool_limits(1):
        report(run("fixed", args.missions, args.chunk))
        report(run("shared", args.missions, args.chunk))
        if args.per_mission:
            r = run("per-mission", args.per_mission, min(args.per_mission, 1000), seed=1)
            report(r)
            print(f"  → per-mission pools, 10⁵ missions extrapolated: "
                  f"{1e5 * r['total_s'] / r['missions'] / 60:.1f} min on one core")


if __name__ == "__main__":
    main()
