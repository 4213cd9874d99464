"""One error hierarchy, mapped to the exit codes of the contract.

=====  ==========================================================================
code   meaning
=====  ==========================================================================
0      success (for ``verify-mwps``: the certificate holds)
1      well-formed problem, negative answer (a failed assumption, infeasible
       design, x0 outside the feasible set, certificate refused)
2      bad input (unreadable file, invalid spec, bad option, corrupt artifact)
3      numerical failure (a solver failed, an iteration did not converge)
130    interrupted (finished work is kept; the run can be resumed)
=====  ==========================================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Any


class ExitCode(IntEnum):
    """Process exit codes fixed by the contract."""

    OK = 0
    NEGATIVE = 1
    BAD_INPUT = 2
    NUMERICAL = 3
    INTERRUPTED = 130


class UmpcError(Exception):
    """Base of every error umpc raises on purpose; carries its exit code."""

    exit_code: ExitCode = ExitCode.NUMERICAL

    def __init__(self, message: str, **context: Any) -> None:
        super().__init__(message)
        self.message = message
        self.context = context


# --- exit 2: bad input -------------------------------------------------------------------


@dataclass(frozen=True)
class SpecIssue:
    """One problem found in a spec: field path, position (1-based) and message."""

    path: str
    message: str
    line: int | None = None
    column: int | None = None

    def render(self) -> str:
        where = f" (line {self.line}, col {self.column})" if self.line is not None else ""
        return f"{self.path or '<root>'}{where}: {self.message}"


class BadInputError(UmpcError, ValueError):
    """Bad input: unreadable file, bad option, corrupt artifact."""

    exit_code = ExitCode.BAD_INPUT


class SpecError(BadInputError):
    """An invalid spec; holds every issue found, sorted by position."""

    def __init__(self, issues: list[SpecIssue], source: str = "spec") -> None:
        self.issues = sorted(issues, key=lambda i: (i.line or 0, i.column or 0, i.path))
        lines = "\n".join(f"  • {i.render()}" for i in self.issues)
        super().__init__(f"invalid {source}: {len(self.issues)} problem(s)\n{lines}")


class ArtifactError(BadInputError):
    """An artifact that cannot be read, is corrupt, or has the wrong kind."""


class PlantError(BadInputError):
    """A plant callable of the user's (``umpc.simulate(..., plant=f)``) that raised, or
    returned a next state of the wrong shape or with non-finite values; names the call,
    the step and the run."""


# --- exit 1: negative answers ------------------------------------------------------------


class NegativeResultError(UmpcError):
    """The problem is well-formed but the answer is negative."""

    exit_code = ExitCode.NEGATIVE


class AssumptionError(NegativeResultError):
    """An assumption of the method fails; ``check`` names it."""

    def __init__(self, message: str, check: str, **context: Any) -> None:
        super().__init__(message, check=check, **context)
        self.check = check


class EmptySetError(AssumptionError):
    """A set the method needs nonempty (a tightened set, a terminal set) is empty."""


class InfeasibleStateError(NegativeResultError):
    """The initial state is outside the feasible set of the online problem."""


# --- exit 3: numerical failures ----------------------------------------------------------


class NumericalError(UmpcError):
    """A solver failed or returned an answer that did not pass its checks."""

    exit_code = ExitCode.NUMERICAL


class SolverError(NumericalError):
    """An LP/QP solve that failed, named by operation, solver and status."""


class NotConvergedError(NumericalError):
    """An iteration did not converge within its budget (never returned as a result)."""


class TimeLimitError(NumericalError):
    """``--time-limit`` spent (or memory exhausted): names the stage and the budget."""


class UmpcWarning(UserWarning):
    """Something worth saying that does not stop the command (shown as one line)."""


class InterruptedRun(UmpcError):
    """Ctrl-C during a long run; finished chunks are kept and the run can be resumed."""

    exit_code = ExitCode.INTERRUPTED
