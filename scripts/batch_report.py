"""The report of one or more finished batches, without flying a mission.

``python scripts/batch_report.py ARGS`` is ``plumesim report ARGS``: both call plumesim.commands.report.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.report import main

if __name__ == "__main__":
    sys.exit(main())
