"""Run one plume-tracing mission of the REMUS 100 in the dm_control environment.

``python scripts/run_mission.py ARGS`` is ``plumesim mission ARGS``: both call plumesim.commands.mission.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.mission import main

if __name__ == "__main__":
    sys.exit(main())
