# Each bad spec: the exit code the CLI must give and fragments its message must contain.
malformed.yaml: {exit: 2, contains: ["line 5, col 3", "YAML syntax error", "expected ',' or ']'"]}
unknown_key.yaml: {exit: 2, contains: ["horizn (line 9, col 9)", "unknown key 'horizn'", "did you mean 'horizon'"]}
ragged_matrix.yaml: {exit: 2, contains: ["system.A (line 4, col 6)", "row 2 has 3 entries, row 1 has 2"]}
wrong_b_shape.yaml: {exit: 2, contains: ["system.B (line 5, col 6)", "expected 2 rows", "got 3"]}
nan.yaml: {exit: 2, contains: ["cost.R (line 10, col 6)", "NaN"]}
duplicate_key.yaml: {exit: 2, contains: ["system.A (line 6, col 3)", "duplicate key 'system.A' (lines 4 and 6)"]}
bad_version.yaml: {exit: 2, contains: ["version (line 1, col 10)", "spec version 3 is not supported"]}
bad_method.yaml: {exit: 2, contains: ["controller.method (line 11, col 11)", "did you mean 'tube-tvcs'"]}
missing_section.yaml: {exit: 2, contains: ["cost (line 1, col 1)", "required key is missing"]}
box_lower_gt_upper.yaml: {exit: 2, contains: ["constraints.state.box.lower[1] (line 9, col 19)", "lower[1] = 3 > upper[1] = 2"]}
yes_as_number.yaml: {exit: 2, contains: ["horizon (line 9, col 10)", "expected an integer, got string 'yes'"]}
three_problems.yaml: {exit: 2, contains: ["3 problem(s)", "name (line 2, col 7)", "cost.R (line 8, col 24)", "horizon (line 9, col 10)"]}
alias.yaml: {exit: 2, contains: ["line 8, col 11", "aliases"]}
empty.yaml: {exit: 2, contains: ["the spec is empty"]}
not_utf8.yaml: {exit: 2, contains: ["not UTF-8", "byte 20"]}
origin_outside.yaml: {exit: 2, contains: ["constraints.mixed.b[1] (line 11, col 12)", "row 1 has b = -2", "strictly inside"]}
nonpolytopic_constraint.yaml: {exit: 2, contains: ["constraints.state.ellipsoid (line 7, col 22)", "not polytopic"]}
uniform_without_set.yaml: {exit: 2, contains: ["disturbance.distribution.type (line 9, col 24)", "needs disturbance.set"]}
asymmetric_q.yaml: {exit: 2, contains: ["cost.Q (line 9, col 6)", "must be symmetric", "‖Q − Qᵀ‖_F = 0.707"]}
bad_distribution_type.yaml: {exit: 2, contains: ["disturbance.distribution.type (line 10, col 24)", "did you mean 'gaussian'"]}
missing_samples_file.yaml: {exit: 2, contains: ["disturbance.distribution.file (line 9, col 39)", "does not exist"]}
disturbance_input_rows.yaml: {exit: 2, contains: ["disturbance.input (line 7, col 10)", "expected 2 rows (E is n×q, n = 2), got 1"]}
disturbance_input_set_dim.yaml: {exit: 2, contains: ["disturbance.set.box.lower (line 8, col 22)", "expected 1 entries (q = 1), got 2"]}
names_length.yaml: {exit: 2, contains: ["names.states (line 9, col 17)", "expected 2 entries (n = 2), got 1", "units.inputs (line 10, col 35)"]}
ppi_singular_cov.yaml: {exit: 2, contains: ["disturbance.distribution.cov (line 10, col 61)", "smpc-ppi needs a positive definite covariance", "disturbance.input"]}
huge_integer.yaml: {exit: 2, contains: ["system.A (line 4, col 6)", "too large for a float"]}
large_entry.yaml: {exit: 2, contains: ["system.A (line 4, col 6)", "entries must be at most 1e+10 in magnitude", "1e+300 at [0][0]"]}
zoh_overflow.yaml: {exit: 2, contains: ["system.dt (line 6, col 7)", "non-finite sampled A or B"]}
horizon_too_long.yaml: {exit: 2, contains: ["horizon (line 11, col 10)", "1.49e+04 GiB", "budget of 4 GiB"]}
grid_too_large.yaml: {exit: 2, contains: ["controller.grid.states (line 18, col 18)", "2.31e+03 GiB", "budget of 4 GiB"]}
normals_too_many.yaml: {exit: 2, contains: ["controller.normals (line 15, col 41)", "at most 100000 are allowed"]}
estimate_samples_too_many.yaml: {exit: 2, contains: ["controller.mission.estimate_samples (line 19, col 31)", "246 GiB", "budget of 4 GiB"]}
