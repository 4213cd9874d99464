# Design-level failures: each spec is valid (exit 0 from `umpc validate`) but `umpc design`
# must refuse it with the exit code below, a message containing every fragment of
# `contains` (the failed check's name), and — where the check is about one spec field —
# that field path in brackets (`field`). No design.json may be written.
non_stabilizable.yaml:
  exit: 1
  contains: ["AssumptionError", "(A, B) is not stabilizable", "λ = 2", "uncontrollable"]
w_without_origin.yaml:
  exit: 1
  contains: ["AssumptionError", "0 ∈ int W (Assumption 3.1)", "-0.05"]
  field: disturbance.set
empty_tightened.yaml:
  exit: 1
  contains: ["AssumptionError", "X_O ⊆ int X_0 (3.16)", "2.974", "input[0]"]
  field: constraints
non_stabilizing_K.yaml:
  exit: 1
  contains: ["AssumptionError", "A_K Schur (Assumption 3.2)", "ρ = 1"]
  field: feedback.K
iteration_budget.yaml:
  exit: 3
  contains: ["NotConvergedError", "X_f", "within 1 iterations"]
