"""The design margin ε′ < ε of mwcc-dp: the grid policy must meet 1 − ε in continuous state.

The occupation LP meets ``MWPS ≥ 1 − ε′`` exactly on the *grid chain*; the continuous
system differs by the discretization error. The margin is ``ε − ε′ = loss + headroom``:

* ``loss`` — how much the policy designed at ε loses from the grid to a ×r finer grid
  (``MWPS_grid − MWPS_refined``, ≥ 0), a measured stand-in for the continuous system;
* ``headroom = 2 z_c √(ε(1 − ε)/M)`` (``z_c`` the one-sided normal quantile at the check's
  confidence): enough that a Monte Carlo check of M missions, whose exact one-sided lower
  bound lies ≈ z_c standard deviations below the true MWPS, clears 1 − ε when the true
  MWPS exceeds 1 − ε by the same amount again.

The policy designed at ε′ then has to pass two checks in continuous terms, the refined
grid (MWPS ≥ 1 − ε) and the Monte Carlo lower bound (≥ 1 − ε at the stated confidence);
either failing is a failed check, never a silent pass.
"""

from __future__ import annotations

import math

import numpy as np


def headroom(eps: float, missions: int, confidence: float) -> float:
    """``2 z_c √(ε(1 − ε)/M)``: room for the Monte Carlo check's one-sided bound."""
    from scipy.special import ndtri  # = scipy.stats.norm.ppf, without scipy.stats' import

    z = float(ndtri(confidence))
    return 2.0 * z * math.sqrt(max(eps * (1.0 - eps), 1.0 / missions) / missions)


def design_risk(eps: float, loss: float, room: float) -> float:
    """``ε′ = ε − max(loss, 0) − room`` (may be ≤ 0: then no margin fits, a failed check)."""
    return float(eps - max(loss, 0.0) - room)


def check_seed(seed: int) -> int:
    """The seed of the design's Monte Carlo check: a stream apart from every mission's
    (``verify-mwps`` certifies on missions the design never saw)."""
    return int(np.random.SeedSequence([int(seed), 0x6D776363]).generate_state(1)[0])
