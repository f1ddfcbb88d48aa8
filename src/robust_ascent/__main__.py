"""``python -m robust_ascent`` is the ``ascent`` command (robust_ascent.entry)."""

import os
import sys

try:
    from robust_ascent.entry import main
except KeyboardInterrupt:  # before the entry point could take Ctrl-C: its line and status
    os.write(2, b"interrupted\n")
    os._exit(130)

sys.exit(main())
