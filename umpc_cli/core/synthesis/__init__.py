"""Offline synthesis: gains, tightenings, terminal ingredients, one module per method."""
