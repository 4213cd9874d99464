"""Closed-loop simulation: samplers, per-run seeding, Monte Carlo across runs."""
