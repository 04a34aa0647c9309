"""``python -m plumesim COMMAND ...``: the ``plumesim`` command (plumesim.commands)."""

import sys

from plumesim.commands import main

if __name__ == "__main__":
    sys.exit(main())
