"""CLI tests through the real entry point ``umpc_cli.cli.app.main(argv) -> int``."""

from __future__ import annotations

import pytest

from umpc_cli.cli.app import main


def run(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str, str]:
    """``umpc ARGV`` in process: ``(exit code, stdout, stderr)``."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err
