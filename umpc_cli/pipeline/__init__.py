"""The application layer: spec → problem → design → runs → certificate → artifact set.

What both the public API (:mod:`umpc`) and the command line (:mod:`umpc_cli.cli`) call:
Monte Carlo runs in resumable chunks, the time budget and progress (as callbacks), the
certificate and the artifact sets (docs/architecture.md). Nothing here prints or parses
options; it imports the layers below (distributed, spec, report, artifacts, core, errors)
and never :mod:`umpc` or :mod:`umpc_cli.cli`.
"""
