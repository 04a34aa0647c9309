"""Print the benchmark figures as one JSON object.

``python scripts/benchmark.py ARGS`` is ``plumesim bench ARGS``: both call plumesim.commands.bench.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.bench import main

if __name__ == "__main__":
    sys.exit(main())
