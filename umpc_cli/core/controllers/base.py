"""The controller registry (methods by name) over the interface of :mod:`.protocol`, which
it re-exports; used by closed-loop simulation, vectorized across runs."""

from __future__ import annotations

from collections.abc import Callable

from umpc_cli.core.controllers.protocol import (  # noqa: F401 - re-exported
    INPUT_ROUNDING,
    Controller,
    StepResult,
    applied_input,
    input_box,
)
from umpc_cli.core.synthesis.registry import Design, load_method, package_methods

ControllerFactory = Callable[[Design], Controller]
_CONTROLLERS: dict[str, ControllerFactory] = {}


def register_controller(name: str) -> Callable[[ControllerFactory], ControllerFactory]:
    """Decorator: register the controller factory of method ``name``."""

    def deco(fn: ControllerFactory) -> ControllerFactory:
        if name in _CONTROLLERS:
            raise ValueError(f"controller {name!r} registered twice")
        _CONTROLLERS[name] = fn
        return fn

    return deco


def build_controller(design: Design) -> Controller:
    """The controller of ``design.method`` (imports that method's module on first use)."""
    if design.method not in _CONTROLLERS:
        load_method(_METHODS_PACKAGE, design.method)
    try:
        ctrl = _CONTROLLERS[design.method](design)
    except KeyError:
        raise KeyError(f"no controller registered for {design.method!r}") from None
    if getattr(design.problem, "rate", None) is not None:  # ξ = (x, u_{k−1}), u_{k−1} kept
        from umpc_cli.core.controllers.rate import rate_controller

        return rate_controller(design, ctrl)
    if getattr(design.problem, "output_feedback", None) is not None:  # reads y, keeps x̂
        from umpc_cli.core.controllers.output_feedback import output_feedback_controller

        return output_feedback_controller(design, ctrl)
    return ctrl


def registered_controllers() -> list[str]:
    """Names of all methods with a controller (imports every controller module)."""
    _load()
    return sorted(_CONTROLLERS)


_METHODS_PACKAGE = "umpc_cli.core.controllers.methods"


def _load() -> None:
    for name in package_methods(_METHODS_PACKAGE):  # by name: no import of methods/ here
        load_method(_METHODS_PACKAGE, name)
