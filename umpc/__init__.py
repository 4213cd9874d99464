"""umpc: model predictive control under uncertainty, designed and verified.

The Python API of the ``umpc`` command line, with the same results::

    import umpc
    spec = umpc.load_spec("spec.yaml")          # or umpc.Spec.from_dict({...})
    design = umpc.design(spec)                  # .K .P .sets .checks .ok .save(dir)
    ctrl = design.controller(); ctrl.reset(x0); u = ctrl(x)
    sim = umpc.simulate(design, runs=1000, steps=20, seed=0)
    cert = umpc.verify_mwps(design, missions=10_000, confidence=0.99, threshold=0.99)
    cmp = umpc.compare("spec.yaml", methods=["tube-tvcs", "tube-rigid"], runs=100)
    umpc.report("umpc-out/my-system")
    design.export("out", format="c")            # controller.json, umpc_controller.h/.c

Errors are :mod:`umpc.errors` (one hierarchy, the CLI's exit codes); the set library is
:mod:`umpc.sets`. See ``docs/api.md``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from umpc_cli import __version__

if TYPE_CHECKING:  # loaded on first use (``umpc --help`` and ``import umpc`` stay fast)
    from umpc import errors, sets
    from umpc._compare import Comparison, compare
    from umpc._design import Controller, Design, design, load_controller
    from umpc._export import Export, export
    from umpc._run import Certificate, Simulation, report, simulate, verify_mwps
    from umpc._spec import Spec, load_spec

_WHERE = {
    "errors": "umpc.errors", "sets": "umpc.sets",
    "Comparison": "umpc._compare", "compare": "umpc._compare",
    "Controller": "umpc._design", "Design": "umpc._design", "design": "umpc._design",
    "load_controller": "umpc._design",
    "Export": "umpc._export", "export": "umpc._export",
    "Certificate": "umpc._run", "Simulation": "umpc._run", "report": "umpc._run",
    "simulate": "umpc._run", "verify_mwps": "umpc._run",
    "Spec": "umpc._spec", "load_spec": "umpc._spec",
    "method_names": "umpc._methods",
}


def __getattr__(name: str) -> Any:  # noqa: ANN401 - PEP 562: a public name on first use
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module 'umpc' has no attribute {name!r}")
    module = importlib.import_module(where)
    value = module if where == f"umpc.{name}" else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "Certificate",
    "Comparison",
    "Controller",
    "Design",
    "Export",
    "Simulation",
    "Spec",
    "__version__",
    "compare",
    "design",
    "errors",
    "export",
    "load_controller",
    "load_spec",
    "method_names",
    "report",
    "sets",
    "simulate",
    "verify_mwps",
]
