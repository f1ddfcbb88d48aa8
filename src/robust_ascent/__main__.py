"""``python -m robust_ascent`` is the ``ascent`` command (robust_ascent.entry)."""

import sys

from robust_ascent.entry import main

sys.exit(main())
