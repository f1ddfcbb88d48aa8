"""matplotlib's pyplot, loaded where a figure is drawn and not before (it takes about a
second to import), on the non-interactive Agg backend: figures are written to files, and a
command run without a display must not look for one."""

from __future__ import annotations

from typing import Any


def pyplot() -> Any:
    """``matplotlib.pyplot`` with the Agg backend selected."""
    import matplotlib  # deferred: matplotlib is slow to import

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: as above

    return plt
