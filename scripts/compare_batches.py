"""Compare two Monte Carlo batches' results files: the same missions with the same rows, wall times apart.

``python scripts/compare_batches.py ARGS`` is ``plumesim compare ARGS``: both call plumesim.commands.compare.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.compare import main

if __name__ == "__main__":
    sys.exit(main())
