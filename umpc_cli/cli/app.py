"""``umpc``: the typer application and the one place errors become exit codes.

Every command takes ``--json`` (one JSON document on stdout, nothing else), ``--quiet``
and ``--debug`` (a traceback instead of the one-line message). Exit codes: see
:mod:`umpc_cli.errors`.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # before numpy/proxsuite load OpenMP/BLAS

import sys  # noqa: E402
import traceback  # noqa: E402

import typer  # noqa: E402
from typer._click import exceptions as click_exc  # noqa: E402 - typer vendors click

from umpc_cli.cli.commands import register_all  # noqa: E402
from umpc_cli.cli.console import error_json  # noqa: E402
from umpc_cli.errors import ExitCode, UmpcError  # noqa: E402

app = typer.Typer(
    name="umpc",
    help="Design and verify model predictive control under uncertainty "
    "(robust tube MPC, stochastic MPC, mission-wide safety).",
    add_completion=True,
    pretty_exceptions_enable=False,
    no_args_is_help=True,
)
register_all(app)


def _version(value: bool) -> None:
    if value:
        from umpc_cli import __version__

        sys.stdout.write(f"umpc {__version__}\n")
        raise typer.Exit(0)


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       metavar="", help="Print the version and exit.")) -> None:
    """Design and verify model predictive control under uncertainty."""


def _fail(code: int, kind: str, message: str, as_json: bool) -> int:
    from rich.console import Console
    from rich.markup import escape

    Console(stderr=True, highlight=False, soft_wrap=True).print(
        f"[bold red]error[/bold red] ({kind}): {escape(message)}", markup=True)
    if as_json:
        error_json(code, kind, message)
    return code


def main(argv: list[str] | None = None) -> int:
    """Console entry point; returns (and exits with) the contract's exit code."""
    from threadpoolctl import threadpool_limits

    args = list(sys.argv[1:] if argv is None else argv)
    debug, as_json = "--debug" in args, "--json" in args
    try:
        with threadpool_limits(limits=1):
            ret = app(args=args, prog_name="umpc", standalone_mode=False)
        code = ret if isinstance(ret, int) else 0  # typer.Exit(n) comes back as n
    except UmpcError as exc:
        if debug:
            traceback.print_exc()
        code = _fail(int(exc.exit_code), type(exc).__name__, exc.message, as_json)
    except typer.Exit as exc:
        code = int(exc.exit_code)
    except (typer.Abort, KeyboardInterrupt):
        code = _fail(int(ExitCode.INTERRUPTED), "Interrupted", "interrupted", as_json)
    except click_exc.NoArgsIsHelpError as exc:
        exc.show()
        code = int(ExitCode.BAD_INPUT)
    except click_exc.ClickException as exc:
        hint = exc.ctx.get_usage() + "\n" if getattr(exc, "ctx", None) is not None else ""
        code = _fail(int(ExitCode.BAD_INPUT), "UsageError", hint + exc.format_message(), as_json)
    except Exception as exc:  # noqa: BLE001 - the top-level boundary: never a bare traceback
        if debug:
            traceback.print_exc()
        code = _fail(int(ExitCode.NUMERICAL), "InternalError",
                     f"{type(exc).__name__}: {exc} (re-run with --debug for a traceback)",
                     as_json)
    if argv is None:
        sys.exit(code)
    return code
