"""The exceptions of :mod:`umpc`: the same hierarchy (and exit codes) as the command line.

``UmpcError`` is the base; each class carries the ``exit_code`` the CLI exits with:
``BadInputError``/``SpecError``/``ArtifactError``/``PlantError`` (2), ``NegativeResultError``/
``AssumptionError``/``EmptySetError``/``InfeasibleStateError`` (1), ``NumericalError``/
``SolverError``/``NotConvergedError``/``TimeLimitError`` (3), ``InterruptedRun`` (130).
"""

from __future__ import annotations

from umpc_cli.errors import (
    ArtifactError,
    AssumptionError,
    BadInputError,
    EmptySetError,
    ExitCode,
    InfeasibleStateError,
    InterruptedRun,
    NegativeResultError,
    NotConvergedError,
    NumericalError,
    PlantError,
    SolverError,
    SpecError,
    SpecIssue,
    TimeLimitError,
    UmpcError,
)

__all__ = [
    "ArtifactError",
    "AssumptionError",
    "BadInputError",
    "EmptySetError",
    "ExitCode",
    "InfeasibleStateError",
    "InterruptedRun",
    "NegativeResultError",
    "NotConvergedError",
    "NumericalError",
    "PlantError",
    "SolverError",
    "SpecError",
    "SpecIssue",
    "TimeLimitError",
    "UmpcError",
]
