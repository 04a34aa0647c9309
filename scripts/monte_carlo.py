"""Monte Carlo evaluation: many missions over tasks x strategies x seeds x parameter values.

``python scripts/monte_carlo.py ARGS`` is ``plumesim mc ARGS``: both call plumesim.commands.mc.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.mc import main

if __name__ == "__main__":
    sys.exit(main())
