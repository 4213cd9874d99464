"""``python -m umpc_cli`` and the ``umpc`` console script.

Ctrl-C while umpc is still importing (before :func:`umpc_cli.cli.app.main` can handle it)
is exit 130 with one line, not a traceback.
"""

import sys


def run() -> None:
    """Import the CLI and run it."""
    try:
        from umpc_cli.cli.app import main
    except KeyboardInterrupt:
        sys.stderr.write("error (Interrupted): interrupted while starting; nothing was done\n")
        sys.exit(130)
    main()


if __name__ == "__main__":
    run()
