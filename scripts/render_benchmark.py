"""Frames per second of the mission videos.

``python scripts/render_benchmark.py ARGS`` is ``plumesim render-bench ARGS``: both call plumesim.commands.render_bench.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.render_bench import main

if __name__ == "__main__":
    sys.exit(main())
