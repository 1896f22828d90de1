"""``python -m lira_cli``: the same as the ``lira`` command."""

from .cli import main

main()
