"""QP/LP adapters sharing one status vocabulary; every answer is re-checked."""
