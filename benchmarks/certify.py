"""Benchmark: the sequential MWPS certificate of ``verify-mwps --missions auto``.

Simulates mission outcomes as Bernoulli draws directly (no controller), checked after every
chunk of :func:`check_size` missions exactly as the CLI does, and reports

1. the **false certification rate** at a true MWPS equal to the threshold (target ≤ α),
   over ``--reps`` repetitions, each followed for ``--horizon`` × n* missions (n* below;
   Ville's inequality bounds the rate over an unbounded horizon, so cutting it only lowers
   the measured rate, and almost all false certifications happen early);
2. the **missions needed** at a true MWPS halfway between the threshold and 1, against n* =
   the fixed-n Clopper–Pearson count an oracle knowing the MWPS would pick (the smallest n
   whose bound at the expected successes clears the threshold; target: mean ≤ 2 n*).

    python benchmarks/certify.py [--reps 20000] [--confidence 0.99] [--horizon 50]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from umpc_cli.core.verification.mwps import missions_needed
from umpc_cli.core.verification.sequential import check_size, prior_for, rejects


def first_decision(p: float, q: float, alpha: float, reps: int, checks: int, chunk: int,
                   rng: np.random.Generator, block: int = 250
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Per repetition: the check index of the first decision (−1 if none within
    ``checks`` checks) and whether it was "certified". Blocks of checks keep memory small."""
    a, b = prior_for(q)
    first = np.full(reps, -1)
    cert = np.zeros(reps, dtype=bool)
    failures = np.zeros(reps, dtype=np.int64)
    for start in range(0, checks, block):
        k = min(block, checks - start)
        live = first < 0
        if not live.any():
            break
        f = failures[live, None] + rng.binomial(chunk, 1.0 - p, size=(int(live.sum()), k)
                                                ).cumsum(axis=1)
        n = chunk * np.arange(start + 1, start + k + 1)
        c, r = rejects(n - f, f, q, alpha, a, b)
        hit = c | r
        any_hit = hit.any(axis=1)
        idx = np.flatnonzero(live)
        at = hit.argmax(axis=1)
        first[idx[any_hit]] = start + at[any_hit]
        cert[idx[any_hit]] = c[any_hit, at[any_hit]]
        failures[live] = f[:, -1]
    return first, cert


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=20_000)
    ap.add_argument("--confidence", type=float, default=0.99)
    ap.add_argument("--horizon", type=float, default=50.0,
                    help="false-certification runs are followed for horizon × n* missions")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    alpha = 1.0 - args.confidence
    rng = np.random.default_rng(args.seed)
    print(f"α = {alpha:g}, {args.reps} repetitions per row (Bernoulli draws, checks after "
          "every chunk of ⌈1/(2(1−q))⌉ missions)")
    print(f"{'threshold':>9} {'chunk':>6} {'false cert':>11} {'(95% upper)':>11} "
          f"{'n* (oracle CP)':>14} {'mean n':>9} {'median n':>9} {'mean/n*':>8} "
          f"{'certified':>9} {'time s':>7}")
    for q in (0.9, 0.99, 0.999):
        t0 = time.perf_counter()
        chunk = check_size(q)
        halfway = (1.0 + q) / 2.0
        n_star = missions_needed(halfway, q, args.confidence)
        checks = int(np.ceil(args.horizon * n_star / chunk))
        first, cert = first_decision(q, q, alpha, args.reps, checks, chunk, rng)
        false_cert = cert.mean()
        k = int(cert.sum())
        from scipy import stats  # exact one-sided 95 % upper bound of the rate
        upper = 1.0 if k == args.reps else float(stats.beta.ppf(0.95, k + 1, args.reps - k))
        first_h, cert_h = first_decision(halfway, q, alpha, args.reps, checks, chunk, rng)
        n = chunk * (np.where(first_h >= 0, first_h, checks - 1) + 1)
        dt = time.perf_counter() - t0
        print(f"{q:>9g} {chunk:>6d} {false_cert:>11.5f} {upper:>11.5f} {n_star:>14d} "
              f"{n.mean():>9.0f} {np.median(n):>9.0f} {n.mean() / n_star:>8.2f} "
              f"{cert_h.mean():>9.4f} {dt:>7.1f}")


if __name__ == "__main__":
    main()
