"""``python -m asgen``: the command line."""

from asgen.cli import main

main()
