"""Verification: assumption checks, MWPS estimates, confidence bounds, DP evaluation."""
