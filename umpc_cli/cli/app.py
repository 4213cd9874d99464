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
                                       metavar="", help="Print the version and exit."),
          allow_outside: bool = typer.Option(
              False, "--allow-outside-files",
              help="Let the spec read files outside its own folder (refused by default; "
                   "may also follow the command).")) -> None:
    """Design and verify model predictive control under uncertainty."""
    if allow_outside:
        from umpc_cli.spec.files import _allow_outside

        _allow_outside.set(True)  # until main() leaves this run


def _fail(code: int, kind: str, message: str, as_json: bool) -> int:
    from rich.console import Console
    from rich.markup import escape

    from umpc_cli.cli import signals

    code = signals.exit_code(code)  # 130 after SIGTERM / SIGHUP is 143 / 129

    Console(stderr=True, highlight=False, soft_wrap=True).print(
        f"[bold red]error[/bold red] ({kind}): {escape(message)}", markup=True)
    if as_json:
        error_json(code, kind, message)
    return code


INTERNAL_MESSAGE_CHARS = 600  # an unexpected exception's text on the one error line

INTERRUPTED = ("interrupted: nothing half-written was published — the output folder keeps its "
               "previous complete artifacts and every finished Monte Carlo chunk; run the same "
               "command again to resume")


def _show_warnings(quiet: bool) -> None:
    """umpc's warnings as one line each on stderr (``warning: ...``), none with --quiet."""
    import warnings

    from umpc_cli.errors import UmpcWarning

    def show(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
        if not issubclass(category, UmpcWarning):
            return original(message, category, filename, lineno, file, line)
        if not quiet:
            sys.stderr.write(f"warning: {message}\n")
        return None

    original = warnings.showwarning
    warnings.showwarning = show
    warnings.simplefilter("always", UmpcWarning)


def _help_json(args: list[str]) -> int:
    """``--help --json``: the help text as one JSON document on stdout."""
    import contextlib
    import io
    import json

    buf = io.StringIO()
    code = 0
    with contextlib.redirect_stdout(buf):
        try:
            app(args=[a for a in args if a != "--json"], prog_name="umpc", standalone_mode=False)
        except typer.Exit as exc:
            code = int(exc.exit_code)
        except click_exc.ClickException as exc:
            code = int(ExitCode.BAD_INPUT)
            buf.write(exc.format_message())
    sys.stdout.write(json.dumps({"exit_code": code, "help": buf.getvalue()}) + "\n")
    return code


def main(argv: list[str] | None = None) -> int:
    """Console entry point; returns (and exits with) the contract's exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug, as_json = "--debug" in args, "--json" in args
    if "--allow-outside-files" in args:  # a root option, accepted after the command too
        args = ["--allow-outside-files", *(a for a in args if a != "--allow-outside-files")]
    _show_warnings("--quiet" in args or "-q" in args)
    from umpc._guard import PASS_THROUGH

    guard = PASS_THROUGH.set(True)  # a bug inside a command's umpc.* call stays exit 3
    try:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1):
            if as_json and "--help" in args:
                ret = _help_json(args)
            elif "--allow-outside-files" in args:
                from umpc_cli.spec.files import allow_outside_files

                with allow_outside_files(False):  # the option holds for this run only
                    ret = app(args=args, prog_name="umpc", standalone_mode=False)
            else:
                ret = app(args=args, prog_name="umpc", standalone_mode=False)
        code = ret if isinstance(ret, int) else 0  # typer.Exit(n) comes back as n
        if code == ExitCode.INTERRUPTED:  # typer turned Ctrl-C into a silent Exit(130)
            code = _fail(code, "Interrupted", INTERRUPTED, as_json)
    except UmpcError as exc:
        if debug:
            traceback.print_exc()
        code = _fail(int(exc.exit_code), type(exc).__name__, exc.message, as_json)
    except typer.Exit as exc:
        code = int(exc.exit_code)
    except typer.Abort as exc:  # ... and an EOFError (end of input: bad input) into Abort
        if isinstance(exc.__cause__, EOFError):
            code = _fail(int(ExitCode.BAD_INPUT), "BadInputError",
                         f"unexpected end of input ({exc.__cause__ or 'EOFError'})", as_json)
        else:
            code = _fail(int(ExitCode.INTERRUPTED), "Interrupted", INTERRUPTED, as_json)
    except KeyboardInterrupt:
        code = _fail(int(ExitCode.INTERRUPTED), "Interrupted", INTERRUPTED, as_json)
    except EOFError as exc:
        code = _fail(int(ExitCode.BAD_INPUT), "BadInputError",
                     f"unexpected end of input ({exc or 'EOFError'})", as_json)
    except click_exc.NoArgsIsHelpError as exc:
        exc.show()
        code = int(ExitCode.BAD_INPUT)
    except click_exc.ClickException as exc:
        hint = exc.ctx.get_usage() + "\n" if getattr(exc, "ctx", None) is not None else ""
        code = _fail(int(ExitCode.BAD_INPUT), "UsageError", hint + exc.format_message(), as_json)
    except Exception as exc:  # noqa: BLE001 - the top-level boundary: never a bare traceback
        if debug:
            traceback.print_exc()
        text = str(exc)
        if len(text) > INTERNAL_MESSAGE_CHARS:  # e.g. a repr of a whole design: its head
            text = text[:INTERNAL_MESSAGE_CHARS] + f" … ({len(text)} characters in all)"
        code = _fail(int(ExitCode.NUMERICAL), "InternalError",
                     f"{type(exc).__name__}: {text} (re-run with --debug for a traceback)",
                     as_json)
    PASS_THROUGH.reset(guard)
    from umpc_cli.cli import signals

    code = signals.exit_code(code)  # SIGTERM / SIGHUP: 143 / 129, handled as Ctrl-C
    if argv is None:
        sys.exit(code)
    return code
