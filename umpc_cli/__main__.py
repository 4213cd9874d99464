"""`python -m umpc_cli` runs the command-line interface."""

from umpc_cli.cli.app import main

main()
