"""Run one manoeuvring trial of the MuJoCo REMUS 100 and print its figures.

``python scripts/maneuver.py ARGS`` is ``plumesim maneuver ARGS``: both call plumesim.commands.maneuver.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.maneuver import main

if __name__ == "__main__":
    sys.exit(main())
