"""Render a plume-tracing mission of the REMUS 100 to an H.264 video, off-screen.

``python scripts/render_video.py ARGS`` is ``plumesim video ARGS``: both call plumesim.commands.video.main,
whose docstring (and ``--help``) gives the options, the outputs and the exit codes.
"""

import sys

from plumesim.commands.video import main

if __name__ == "__main__":
    sys.exit(main())
