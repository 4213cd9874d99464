"""``umpc.method_names``: the methods, listed without importing any of them."""

from __future__ import annotations

from umpc_cli.core.synthesis.methods import method_names as _names


def method_names() -> list[str]:
    """The method names, sorted (``tube-tvcs``, ``smpc-ppi``, ...): fast, for ``--help``
    and shell completion; a method's module is imported on its first design only."""
    return _names()
