"""``umpc.compare``: one problem under several methods, the same disturbance samples, as
``umpc compare`` computes it (same seeds, the same ``comparison.json``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from umpc._context import OnStage, running
from umpc._guard import public, public_class
from umpc._spec import Spec
from umpc_cli.artifacts.atomic import to_jsonable
from umpc_cli.artifacts.lock import folder_lock
from umpc_cli.errors import BadInputError
from umpc_cli.pipeline.budget import Progress
from umpc_cli.pipeline.comparison import run_comparison, write_comparison


@public_class
@dataclass(frozen=True, eq=False)
class Comparison:
    """The result of :func:`compare`: ``document`` is ``comparison.json``; ``path`` where it
    was written (``None`` without ``out``)."""

    document: dict[str, Any]
    path: Path | None = None

    @property
    def verdict(self) -> dict[str, Any]:
        """``{ok, reasons: [{claim, detail}], notes, cases}``: ok only when every method was
        designed and ran without breaking a claim (``umpc compare``'s exit 0)."""
        return self.document["verdict"]

    @property
    def methods(self) -> dict[str, dict[str, Any]]:
        """Per method, in the order asked: ``status`` (``"ok" | "refused" | "failed"``),
        ``reason``, ``domain``, ``mean_cost_per_step``, ``closed_loop_cost``, ``qp_size``,
        ``solve_time_s``, ..."""
        return self.document["methods"]

    @property
    def status(self) -> dict[str, str]:
        """``{method: "ok" | "refused" | "failed"}``."""
        return {name: e["status"] for name, e in self.methods.items()}

    @property
    def reason(self) -> dict[str, str]:
        """``{method: why it was refused or failed}`` (``""`` when ok)."""
        return {name: e["reason"] for name, e in self.methods.items()}

    def save(self, folder: str | Path) -> Path:
        """Write ``folder/comparison.json`` as a complete artifact set; returns its path."""
        with folder_lock(folder):
            return write_comparison(Path(folder), self.document)

    def __repr__(self) -> str:
        return f"Comparison({self.status}, ok={self.verdict['ok']})"


def _spec_file(spec: Spec | str | Path) -> Path:
    if isinstance(spec, Spec):
        if spec.path is None:
            raise BadInputError("compare: needs a spec read from a file (umpc.load_spec or a "
                                "path): each method re-reads it with its own overrides")
        return spec.path
    if isinstance(spec, str | Path):
        return Path(spec)
    raise BadInputError(f"compare: expected a spec path or umpc.Spec, got {type(spec).__name__}")


def _methods(methods: Sequence[str]) -> list[str]:
    if isinstance(methods, str) or not isinstance(methods, Sequence) or \
            not all(isinstance(m, str) for m in methods):
        raise BadInputError(f"methods: expected a list of method names, got {methods!r}")
    if not methods:
        raise BadInputError("methods: give at least one method")
    return list(methods)


def _option(value: int | None, name: str, minimum: int) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise BadInputError(f"{name}: expected an integer ≥ {minimum}, got {value!r}")
    return int(value)


def _x0(x0: Any) -> list[float] | None:  # noqa: ANN401 - any array-like
    if x0 is None:
        return None
    try:
        x = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        raise BadInputError(f"x0: expected a list of numbers, got {x0!r}") from None
    if x.ndim != 1:
        raise BadInputError(f"x0: expected one state (a list of numbers), got shape {x.shape}")
    return x.tolist()


@public
def compare(spec: Spec | str | Path, methods: Sequence[str], runs: int | None = None,
            steps: int | None = None, seed: int | None = None, *, x0: Any = None,  # noqa: ANN401
            out: str | Path | bool | None = None, workers: int | None = None,
            scheduler: str | None = None, time_limit: float | None = None,
            on_stage: OnStage | None = None, progress: Progress | None = None,
            notice: Callable[[str], None] | None = None, redesign: bool = False,
            reference: str | None = None) -> Comparison:
    """The problem of ``spec`` under each of ``methods`` from a common x₀ (``x0``, else
    the spec's ``simulation.x0``), every method drawing the same disturbances (run i from
    ``SeedSequence(seed, spawn_key=(i, 0))``): effective domains, the common closed-loop
    cost and each method's own value per step, QP sizes and solve times. The same
    ``comparison.json`` as ``umpc compare SPEC --methods ...`` with the same options.

    A method that cannot be designed or run from x₀ is a result, not an exception: its
    ``status`` is ``"refused"`` (or ``"failed"`` when its runs break a claim) with its
    ``reason``, and the ``verdict`` is negative.

    ``out``: write ``comparison.json`` (and keep finished chunks, so an interrupted call
    resumes) in that folder; ``True``: in ``./umpc-out/<spec name>/`` as the command does;
    ``None``: write nothing (:meth:`Comparison.save` later). ``workers``, ``scheduler``,
    ``time_limit``, ``on_stage`` and ``progress``: as for every long call
    (``docs/api.md``, "Long calls"). With ``out``, each method's design kept there by an
    earlier call or command for the same spec, method, options and umpc version is reused
    (authenticated, as ``umpc compare``); ``redesign=True`` designs afresh. ``reference``
    (``--reference R|STEP:R;...``) overrides the spec's setpoint schedule; ``notice``: as
    for every long call.

    Raises
    ------
    umpc.errors.BadInputError
        An unknown method, a bad option, a spec without a file.
    umpc.errors.SpecError
        An invalid spec.
    """
    path = _spec_file(spec)
    names = _methods(methods)
    runs, steps = _option(runs, "runs", 1), _option(steps, "steps", 1)
    seed = _option(seed, "seed", 0)
    write = out is not None and out is not False
    folder = None if out is True or not write else Path(out)  # type: ignore[arg-type]
    with running(time_limit, on_stage, workers, scheduler) as executor:
        run = run_comparison(path, folder, methods=names, runs=runs, steps=steps, seed=seed,
                             x0=_x0(x0), progress=progress, executor=executor, write=write,
                             notice=notice, redesign=redesign, reference=reference)
    return Comparison(to_jsonable(run.document), run.path)
