"""Fly one plume-tracing mission in MuJoCo's interactive (passive) viewer.

``python scripts/view.py ARGS`` is ``plumesim view ARGS``: both call plumesim.commands.view.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.view import main

if __name__ == "__main__":
    sys.exit(main())
