"""``python -m umpc_cli`` and the ``umpc`` console script.

SIGTERM and SIGHUP are handled like Ctrl-C from here on (:mod:`umpc_cli.cli.signals`).
An interrupt while umpc is still importing (before :func:`umpc_cli.cli.app.main` can
handle it), or while it is printing its last message, is still one line (and, with
``--json``, the JSON error document) and exit 130 / 143 / 129, never a traceback.
"""

import json
import signal
import sys


def _forget_interrupt() -> None:
    """Clear CPython's "unhandled KeyboardInterrupt" flag, so the exit code stands.

    An interrupt that lands in code run by ``exec`` of a string (``dataclasses`` and
    ``namedtuple`` build methods so, on import) sets that flag even when the exception is
    caught later, and ``python -m`` then ends by re-raising SIGINT (exit -2) instead of our
    130. The next ``exec`` of a string resets it (``run_eval_code_obj`` in pythonrun.c).
    """
    exec("pass")  # noqa: S102 - a constant: only for its side effect on the flag


def _interrupted(exc: KeyboardInterrupt, when: str = "while starting; nothing was done"
                 ) -> None:
    signum = getattr(exc, "signum", signal.SIGINT)
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_IGN)
    code = 128 + int(signum)
    message = f"interrupted ({signal.Signals(signum).name}) {when}"
    sys.stderr.write(f"error (Interrupted): {message}\n")
    if "--json" in sys.argv[1:]:
        sys.stdout.write(json.dumps({"exit_code": code, "error": {
            "type": "Interrupted", "message": message}}) + "\n")
    sys.stdout.flush()
    _forget_interrupt()
    sys.exit(code)


def run() -> None:
    """Import the CLI and run it."""
    try:
        from umpc_cli.cli import signals

        signals.install()
        from umpc_cli.cli.app import main

        signals.check()  # an interrupt an import swallowed (a finalizer): stop here
    except KeyboardInterrupt as exc:
        _interrupted(exc)
    try:
        main()
    except KeyboardInterrupt as exc:  # during main's own last words
        _interrupted(exc, "while finishing; run the same command again to resume")
    except SystemExit:
        signals.quiet()
        _forget_interrupt()
        raise


if __name__ == "__main__":
    run()
