"""``python -m sunsim``: the command line (same as the ``sunsim`` script)."""

from sunsim.cli import main

main()
