"""Mission-wide chance-constrained optimal control on a grid (thesis ch. 6, n ≤ 2).

``grid`` (cells), ``transitions`` (sparse kernels), ``evaluate`` (Lemma 6.1: MWPS and cost
of a policy), ``lagrangian`` (Proposition 6.1 with affine ζ, λ search, mixture),
``occupation_lp`` (the exact LP over safe occupation measures).
"""
