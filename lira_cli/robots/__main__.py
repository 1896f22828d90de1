"""``python -m lira_cli.robots``: the simulated robot served until Ctrl-C."""

from .serve import main

main()
