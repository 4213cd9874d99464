"""What each spec field means, its default and its unit: the descriptions of ``umpc schema``.

One entry per ``Model.field`` of :mod:`umpc_cli.spec.models`; :func:`describe_fields` puts
them into the generated JSON Schema (editors show them on hover). ``tests/spec/
test_schema_docs.py`` keeps the table complete: every property described, every optional
one with its default, every scalar number with its unit.
"""

from __future__ import annotations

from typing import Any

_RISK = "Unit: none (a probability)."
_HARD = "Default: absent, the constraints of that group are hard (hold for every w ∈ W)."

FIELD_DOCS: dict[str, str] = {
    # --- root
    "Spec.version": "Spec format version; must be 1. Unit: none.",
    "Spec.name": "Name of the problem ([a-z0-9._-]+, not starting with a dot); names the "
                 "output folder ./umpc-out/<name>/.",
    "Spec.system": "The linear system: discrete {A, B} (x⁺ = Ax + Bu + w) or continuous "
                   "{Ac, Bc, dt, discretization}, sampled with period dt.",
    "Spec.constraints": "State, input and mixed constraint sets (at least one group).",
    "Spec.disturbance": "The disturbance w: its bounded set and/or its law. Default: absent, "
                        "no disturbance (w = 0).",
    "Spec.cost": "Stage cost (x − x_ref)ᵀQ(x − x_ref) + uᵀRu and terminal weight P.",
    "Spec.feedback": "Tube feedback K (u = v + K(x − z)) and terminal feedback K_f. Default: "
                     "both LQR of (A, B, Q, R).",
    "Spec.horizon": "Prediction horizon N of the online problem. Unit: steps.",
    "Spec.controller": "The method (thesis chapter) and its options.",
    "Spec.simulation": "Closed-loop Monte Carlo settings (x0, steps, runs, seed). Default: "
                       "steps 20, runs 100, seed 0, no x0.",
    "Spec.names": "Names of the states and inputs, shown in every output. Default: x1…xn, "
                  "u1…um.",
    "Spec.units": "Units of the states and inputs, shown in every output. Default: none.",
    # --- systems
    "DiscreteSystem.A": "State matrix A (n × n) of x⁺ = Ax + Bu + w.",
    "DiscreteSystem.B": "Input matrix B (n × m) of x⁺ = Ax + Bu + w.",
    "ContinuousSystem.Ac": "State matrix Ac (n × n) of ẋ = Ac x + Bc u.",
    "ContinuousSystem.Bc": "Input matrix Bc (n × m) of ẋ = Ac x + Bc u.",
    "ContinuousSystem.dt": "Sampling period; u (and d, with disturbance.input_c) is held over "
                           "each period. Unit: s.",
    "ContinuousSystem.discretization": "How the system is sampled: zoh (exact zero-order "
                                       "hold, expm) or euler (A = I + dt·Ac, B = dt·Bc).",
    # --- sets
    "SetSpec.box": "An axis-aligned box {x : lower ≤ x ≤ upper}.",
    "SetSpec.ball": "A norm ball {x : ‖x − center‖_norm ≤ radius}.",
    "SetSpec.ellipsoid": "An ellipsoid {x : (x − c)ᵀ shape⁻¹ (x − c) ≤ radius²}.",
    "SetSpec.polytope": "A polytope in H-representation {x : A x ≤ b}.",
    "SetSpec.vertices": "A polytope in V-representation: its vertices, one per row.",
    "BoxSet.lower": "Lower bounds, one per coordinate (-.inf allowed in constraint sets). "
                    "Unit: that of each coordinate.",
    "BoxSet.upper": "Upper bounds, one per coordinate (.inf allowed in constraint sets). "
                    "Unit: that of each coordinate.",
    "BallSet.norm": "Which norm: 1, 2 or inf (1 and inf are polytopes). Unit: none.",
    "BallSet.radius": "Radius of the ball (> 0). Unit: that of the coordinates.",
    "BallSet.center": "Center of the ball. Default: the origin.",
    "EllipsoidSet.shape": "Shape matrix (symmetric positive definite).",
    "EllipsoidSet.center": "Center c of the ellipsoid. Default: the origin.",
    "EllipsoidSet.radius": "Radius r (the set is (x − c)ᵀ shape⁻¹ (x − c) ≤ r²). Default: 1. "
                           "Unit: none (scales the shape).",
    "PolytopeSet.A": "Rows of the inequalities A x ≤ b.",
    "PolytopeSet.b": "Right-hand sides of A x ≤ b (for a constraint set: all > 0, the "
                     "origin inside).",
    # --- distributions
    "Uniform.type": "uniform: w drawn uniformly on disturbance.set.",
    "GaussianDist.type": "gaussian: w ~ N(mean, cov), unbounded.",
    "GaussianDist.mean": "Mean of w.",
    "GaussianDist.cov": "Covariance of w (symmetric positive semidefinite).",
    "TruncatedGaussianDist.type": "truncated_gaussian: N(mean, cov) conditioned on "
                                  "disturbance.set; its mean and covariance are computed.",
    "TruncatedGaussianDist.mean": "Mean of the Gaussian before truncation.",
    "TruncatedGaussianDist.cov": "Covariance of the Gaussian before truncation.",
    "MomentsDist.type": "moments: only the mean and covariance are known to the design.",
    "MomentsDist.mean": "Mean of w.",
    "MomentsDist.cov": "Covariance of w.",
    "MomentsDist.sample_as": "The law simulation draws w from. Default: the Gaussian with "
                             "these moments (required when disturbance.set is given).",
    "VerticesDist.type": "vertices: w uniform over the vertices of disturbance.set (the "
                         "worst case for robust checks).",
    "SamplesDist.type": "samples: rows of a .npy file drawn i.i.d. with replacement.",
    "SamplesDist.file": "Path of the .npy file (samples × dimension), relative to the "
                        "spec's folder.",
    "Disturbance.input": "Discrete-time disturbance input E (n × q): w = E d, and set and "
                         "distribution then describe d. Default: absent, w = d.",
    "Disturbance.input_c": "Continuous-time disturbance input Ec (n × q) of ẋ = Ac x + Bc u "
                           "+ Ec d, sampled with the system (Ac/Bc systems only; not with "
                           "input). Default: absent.",
    "Disturbance.set": "The bounded set W that w (or d) never leaves. Default: absent (no "
                       "bounded support).",
    "Disturbance.distribution": "How w (or d) is drawn. Default: uniform on the set.",
    "Disturbance.set_probability": "Declares set a confidence region of a law of unbounded "
                                   "support: P[w ∈ W] per step, in (0, 1). Tube methods only: "
                                   "their guarantees then hold with probability ≥ p^T over "
                                   f"T steps. Default: absent (the law must live in W). {_RISK}",
    # --- constraints, cost, feedback
    "Constraints.state": "The state constraint set X (polytopic, origin inside). Default: "
                         "absent, no state constraints.",
    "Constraints.input": "The input constraint set U (polytopic, origin inside). Default: "
                         "absent, no input constraints.",
    "Constraints.output": "A set on the outputs y = C x + D u (box/polytope/vertices/ball of "
                          "norm 1 or inf, origin inside), lowered to the stage rows "
                          "H_y C x + H_y D u ≤ h; taken by the tube methods, nominal and "
                          "smpc-mwps (rows of (7.26)). "
                          "Default: absent, no output constraints.",
    "Constraints.mixed": "Rows of C x + D u ≤ b. Default: absent, no mixed constraints.",
    "Constraints.input_rate": "A set Δ on the input rate Δu_k = u_k − u_{k−1} (polytopic, "
                              "0 strictly inside); the state is augmented to ξ = (x, u_{k−1}) "
                              "with input Δu, so every set and certificate of the method is "
                              "of ξ (tube methods and nominal). Needs cost.R_delta. Default: "
                              "absent, no rate limit. Unit: that of each input per step.",
    "MixedConstraints.C": "State coefficients C (rows × n).",
    "MixedConstraints.D": "Input coefficients D (rows × m).",
    "MixedConstraints.b": "Right-hand sides (all > 0: the origin inside).",
    "Cost.Q": "State weight Q (n × n, symmetric positive semidefinite).",
    "Cost.R": "Input weight R (m × m, symmetric positive definite).",
    "Cost.P": "Terminal weight P (n × n), or lqr: the Riccati solution of (A, B, Q, R). "
              "Default: lqr.",
    "Cost.R_delta": "Weight R_Δ (m × m, symmetric positive definite) of Δu_k = u_k − u_{k−1} "
                    "in the stage cost xᵀQx + uᵀRu + ΔuᵀR_Δ Δu (augments the state to "
                    "ξ = (x, u_{k−1})). Default: absent, no rate penalty (required with "
                    "constraints.input_rate).",
    "Cost.x_ref": "Target state of the stage cost. Default: the origin.",
    "Feedback.K": "Tube feedback K (m × n), or lqr. Default: lqr.",
    "Feedback.K_f": "Terminal feedback K_f (m × n), or lqr, where the method has one. "
                    "Default: lqr.",
    "Feedback.L": "Observer gain L (n × p) of x̂⁺ = A x̂ + B u + L (y − C x̂), with "
                  "measurement only; A − LC must be Schur. Or {poles: [...]}: L placing the "
                  "eigenvalues of A − LC. Default: the steady-state Kalman gain from the "
                  "covariances of w and v.",
    "Feedback.offset_free": "Offset-free tracking (nominal with reference): the estimator "
                            "carries integrating disturbances d⁺ = d and the target "
                            "calculation uses their estimate d̂; with measurement the "
                            "estimator of (x, d) reads y = C x + v. Default: absent, no "
                            "integral action.",
    "OffsetFree.disturbance_model": "input (B_d = B, C_d = 0: a constant input "
                                    "disturbance), output (B_d = 0, C_d = I: a constant "
                                    "output bias) or {Bd, Cd}; rank [[A − I, B_d], [C, C_d]] "
                                    "must be n + n_d.",
    "DisturbanceMatrices.Bd": "B_d (n × n_d): how d enters x⁺ = A x + B u + B_d d.",
    "DisturbanceMatrices.Cd": "C_d (p × n_d): how d enters y = C x + C_d d (p = n: the "
                              "state is measured).",
    "ObserverPoles.poles": "The eigenvalues of A − LC, real and inside the unit disc, one "
                           "per state. Unit: none.",
    # --- controller
    "Controller.method": "The method: nominal, tube-* (ch. 3), smpc-ppi (ch. 4), smpc-prs "
                         "(ch. 5), smpc-mwps (ch. 7), mwcc-dp (ch. 6).",
    "Controller.chance": "Risk levels of the chance constraints (smpc-ppi, smpc-prs). "
                         "Default: state_risk 0.2, inputs hard.",
    "Controller.normals": "Number of fixed template normals of the Trodden LP (4.23) "
                          "(smpc-ppi). Default: 66 for n = 2, adaptive normals otherwise. "
                          "Unit: count.",
    "Controller.mission": "Mission-wide safety settings (smpc-mwps, mwcc-dp). Default: "
                          "absent — smpc-mwps then uses length = horizon and the defaults "
                          "below; mwcc-dp needs its risk.",
    "Controller.grid": "Dynamic-programming grid (mwcc-dp). Default: 201 states for n = 1, "
                       "51 per axis for n = 2, 21 inputs per axis.",
    "Controller.mrpi_epsilon": "Accuracy ε of the outer approximation of the minimal RPI set "
                               "(ch. 3). Default: 1e-4. Unit: that of the states.",
    "Controller.max_iterations": "Budget of the invariant-set iterations (exit 3 when spent). "
                                 "Default: 200. Unit: iterations.",
    "Controller.options": "Settings shared by methods (max_facets). Default: absent, the "
                          "defaults below.",
    "ChanceOptions.state_risk": "ε_x: Pr(state constraint violated at a step) ≤ ε_x. "
                                f"Default: 0.2 (thesis §4.5). {_RISK}",
    "ChanceOptions.input_risk": "ε_u: Pr(input constraint violated at a step) ≤ ε_u "
                                f"(smpc-ppi). {_HARD} {_RISK}",
    "GeneralOptions.max_facets": "Facet budget of template sets (rigid S, n ≥ 3; at least "
                                 "2n). Default: 100. Unit: count.",
    "MissionOptions.length": "Mission length N̄ (steps x_1..x_N̄ that must stay safe). "
                             "Unit: steps.",
    "MissionOptions.S0": "S₀ of the MWPS schedule S = S₀·Πγ_k (7.16) (smpc-mwps). Default: "
                         f"0.98. {_RISK}",
    "MissionOptions.gamma": "γ_k of the schedule (7.16) (smpc-mwps). Default: 0.99. "
                            f"{_RISK}",
    "MissionOptions.beta": "Confidence parameter β of the scenario sample sizes (7.25) "
                           f"(smpc-mwps). Default: 1e-6. {_RISK}",
    "MissionOptions.risk": "ε of MWPS ≥ 1 − ε (mwcc-dp; required there). Default: absent. "
                           f"{_RISK}",
    "MissionOptions.sample_bound": "Scenario sample-size bound: thesis (7.25) or "
                                   "campi-garatti. Default: thesis.",
    "MissionOptions.d_k": "What d_k counts in (7.25): inputs or states-and-inputs. Default: "
                          "inputs.",
    "MissionOptions.estimate_samples": "Monte Carlo rollouts per estimate of S_k (7.22). "
                                       "Default: 1000. Unit: count.",
    "MissionOptions.pools": "Scenario pools: fixed, per-mission or shared. Default: fixed.",
    "MissionOptions.pool_batch": "Missions per shared pool. Default: 1000. Unit: missions.",
    "MissionOptions.max_samples": "Cap on the scenario count N_k. Default: 100000. "
                                  "Unit: count.",
    "GridOptions.states": "Grid points per state axis (one number, or one per axis). "
                          "Unit: count.",
    "GridOptions.inputs": "Grid points per input axis. Unit: count.",
    "GridOptions.margin": "Margin of the grid beyond the safe set, per axis. Default: one "
                          "step's reach (drift of A, max |Bu|, 6σ). Unit: that of the states.",
    "GridOptions.refine": "Refinement factor of the discretization check (0 = off). Default: "
                          "3 for n = 1, 2 for n = 2. Unit: none.",
    "GridOptions.lp": "Occupation-measure LP: auto, always or never. Default: auto.",
    "GridOptions.lp_max_variables": "Largest LP solved under auto. Default: 40000. "
                                    "Unit: variables.",
    "GridOptions.max_leak": "Largest probability mass allowed to leave the grid. Default: "
                            f"1e-3. {_RISK}",
    "GridOptions.max_error": "Largest discretization error of the MWPS allowed. Default: "
                             f"max(ε/10, 1e-4). {_RISK}",
    # --- simulation
    "Simulation.x0": "Initial state: a point (n numbers), or a law {uniform: SET} / "
                     "{samples: {file}} that each run draws from. Default: absent (what "
                     "needs an x₀ says so).",
    "Simulation.steps": "Steps per closed-loop run. Default: 20. Unit: steps.",
    "Simulation.reference": "Setpoint schedule, piecewise constant: [{step, r}, ...] with "
                            "steps strictly increasing in 0..steps−1; r holds from its step "
                            "on (smpc-mwps, mwcc-dp: one piece per mission). Default: "
                            "reference.r throughout.",
    "ReferenceStep.step": "First step at which this setpoint holds. Unit: steps.",
    "ReferenceStep.r": "The setpoint from this step on (one entry per tracked output).",
    "Spec.reference": "Setpoint of the tracked outputs: umpc steers to the admissible steady "
                      "state closest to r (Limon et al.'s MPC for tracking; tube-rigid, "
                      "tube-mayne-langson, "
                      "nominal). Default: absent, regulation to the origin.",
    "Reference.r": "The setpoint: one entry per tracked output.",
    "Reference.outputs": "The tracked outputs, by name or 0-based index (y = x without "
                         "outputs: the state names). Default: all outputs.",
    "Simulation.u_prev": "The input before the run, u_{−1} (m numbers, in constraints.input): "
                         "the first rate is Δu_0 = u_0 − u_prev. With constraints.input_rate "
                         "or cost.R_delta only. Default: 0. Unit: that of each input.",
    "Simulation.runs": "Monte Carlo runs. Default: 100. Unit: runs.",
    "Simulation.seed": "Seed of the disturbance streams (same seed, same artifacts). "
                       "Default: 0. Unit: none.",
    "InitialStateLaw.uniform": "x₀ uniform on a polytopic set (box, polytope, vertices, "
                               "1-/inf-ball). Exactly one of uniform, samples.",
    "InitialStateLaw.samples": "x₀ drawn from the rows of a .npy file. Exactly one of "
                               "uniform, samples.",
    "InitialStateSamples.file": "Path of the .npy file (k × n), relative to the spec's "
                                "folder.",
    # --- labels
    "Spec.measurement": "What the controller measures: y = C x + v (output feedback: the "
                        "state is estimated). Default: absent, the controller reads x.",
    "Measurement.C": "Measurement matrix C (p × n) of y = C x + v.",
    "Measurement.noise": "The measurement noise v: its bounded set and/or its law, as for "
                         "the disturbance. Default: absent, v = 0.",
    "Noise.input": "Noise input F (p × q): v = F η, and set and distribution then describe "
                   "η. Default: absent, v = η.",
    "Noise.set": "The bounded set V that v (or η) never leaves; must contain 0. Default: "
                 "absent (no bounded support).",
    "Noise.distribution": "How v (or η) is drawn. Default: uniform on the set.",
    "Spec.outputs": "The outputs y = C x + D u with their names and units (what "
                    "constraints.output constrains). Default: absent, y = x.",
    "Outputs.C": "Output matrix C (p × n).",
    "Outputs.D": "Feedthrough D (p × m). Default: zero.",
    "Outputs.names": "One name per output. Default: y1…yp.",
    "Outputs.units": "One unit per output. Default: none.",
    "Names.states": "One name per state. Default: x1…xn.",
    "Names.inputs": "One name per input. Default: u1…um.",
    "Units.states": "One unit per state (e.g. m, m/s). Default: none.",
    "Units.inputs": "One unit per input (e.g. N). Default: none.",
}


_ONE_OF = " Exactly one of box, ball, ellipsoid, polytope, vertices."
for _kind in ("box", "ball", "ellipsoid", "polytope", "vertices"):
    FIELD_DOCS[f"SetSpec.{_kind}"] += _ONE_OF


def describe_fields(schema: dict[str, Any]) -> dict[str, Any]:
    """The schema with every property's ``description`` from :data:`FIELD_DOCS` (a shape
    hint the property already has, e.g. the matrix shorthands, is kept after it)."""
    models = {"Spec": schema, **schema.get("$defs", {})}
    for model, sub in models.items():
        for field, prop in sub.get("properties", {}).items():
            doc = FIELD_DOCS.get(f"{model}.{field}")
            if doc is None:
                continue
            hint = prop.get("description")
            prop["description"] = doc if not hint else f"{doc} ({hint})"
    return schema
