"""Methods registered by name: one small module per method and layer, no if/elif chain.

A method module calls :func:`register` with its design function; controllers register
in :mod:`umpc_cli.core.controllers.base` under the same name. Method ``tube-tvcs`` lives
in module ``methods.tube_tvcs`` (:func:`method_module`), which is imported on the first
lookup of that name only: a command imports the method its spec names, not all of them
(scipy.stats alone costs ~0.7 s). ``tests/`` checks that both registries name the same
methods and that each module registers exactly the method of its name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.verification.checks import Check


@dataclass(frozen=True, eq=False)
class Design:
    """The offline ingredients of one method for one problem (what ``design.json`` holds).

    ``sets`` map thesis names (``X_f``, ``X_O``, ``S``, ``Z_f``, ...) to H-polytopes;
    ``tightening`` the constants the online problem uses (``f``: horizon × rows, ``g``);
    ``data`` anything else the controller needs (not all of it is exported).
    """

    method: str
    problem: Problem
    K: np.ndarray | None
    P: np.ndarray | None
    K_f: np.ndarray | None = None
    sets: dict[str, HPolytope] = field(default_factory=dict)
    tightening: dict[str, np.ndarray] = field(default_factory=dict)
    checks: list[Check] = field(default_factory=list)
    qp_size: dict[str, int] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)
    sets_info: dict[str, dict[str, Any]] = field(default_factory=dict)  # facets, margins, ε
    info: dict[str, Any] = field(default_factory=dict)  # exported scalars (s, α, iterations)
    data: dict[str, Any] = field(default_factory=dict)  # controller-only ingredients

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)


DesignFn = Callable[[Problem], Design]

_DESIGNS: dict[str, DesignFn] = {}


def register(name: str) -> Callable[[DesignFn], DesignFn]:
    """Decorator: register ``fn`` as the offline design of method ``name``."""

    def deco(fn: DesignFn) -> DesignFn:
        if name in _DESIGNS:
            raise ValueError(f"method {name!r} registered twice")
        _DESIGNS[name] = fn
        return fn

    return deco


def method_module(package: str, name: str) -> str:
    """The module of method ``name`` in ``package`` (``tube-tvcs`` → ``package.tube_tvcs``)."""
    return f"{package}.{name.replace('-', '_')}"


def package_methods(package: str) -> list[str]:
    """The method names of the modules in ``package``, ``_`` read as ``-``, sorted.

    The package is imported by name: a registry finds its method modules, it does not
    depend on them (they import :func:`register`; the dependency runs that way only)."""
    import importlib
    import pkgutil

    pkg = importlib.import_module(package)
    return sorted(m.name.replace("_", "-") for m in pkgutil.iter_modules(pkg.__path__))


def load_method(package: str, name: str) -> None:
    """Import the module of method ``name`` in ``package`` if there is one (it registers)."""
    import importlib

    if name.replace("_", "-") in package_methods(package):
        importlib.import_module(method_module(package, name))


def design_function(name: str) -> DesignFn:
    """The design function of method ``name`` (imports that method's module on first use)."""
    if name not in _DESIGNS:
        load_method(_METHODS_PACKAGE, name)
    try:
        return _DESIGNS[name]
    except KeyError:
        known = ", ".join(package_methods(_METHODS_PACKAGE))
        raise KeyError(f"unknown method {name!r}; known: {known}") from None


def registered_methods() -> list[str]:
    """Names of all methods with a design function (imports every method module)."""
    _load_methods()
    return sorted(_DESIGNS)


_METHODS_PACKAGE = "umpc_cli.core.synthesis.methods"


def _load_methods() -> None:
    """Import every method module (for :func:`registered_methods` and the tests only)."""
    for name in package_methods(_METHODS_PACKAGE):
        load_method(_METHODS_PACKAGE, name)
