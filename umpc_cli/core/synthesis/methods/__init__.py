"""One module per method; each registers its design function by name on import.

A module ``tube_tvcs`` registers method ``tube-tvcs``: :func:`method_names` lists the
methods without importing them (for ``--help`` and shell completion, which must start
fast); ``tests/`` checks it equals :func:`~umpc_cli.core.synthesis.registry.registered_methods`.
"""

from __future__ import annotations

import pkgutil


def method_names() -> list[str]:
    """The names of the method modules in this package, ``_`` read as ``-``, sorted."""
    return sorted(m.name.replace("_", "-") for m in pkgutil.iter_modules(__path__))
