"""umpc: design and verify model predictive control under uncertainty."""

__version__ = "0.1.0"
