"""The demonstration that ``make demo`` runs.

``python scripts/demo.py ARGS`` is ``plumesim demo ARGS``: both call plumesim.commands.demo.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.demo import main

if __name__ == "__main__":
    sys.exit(main())
