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

from umpc import errors, sets
from umpc._compare import Comparison, compare
from umpc._design import Controller, Design, design, load_controller
from umpc._run import Simulation, report, simulate, verify_mwps
from umpc._spec import Spec, load_spec
from umpc_cli import __version__

__all__ = [
    "Comparison",
    "Controller",
    "Design",
    "Simulation",
    "Spec",
    "__version__",
    "compare",
    "design",
    "errors",
    "load_controller",
    "load_spec",
    "report",
    "sets",
    "simulate",
    "verify_mwps",
]
