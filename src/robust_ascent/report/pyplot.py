"""matplotlib's pyplot, loaded where a figure is drawn and not before (it takes about a
second to import), on the non-interactive Agg backend: figures are written to files, and a
command run without a display must not look for one."""

from __future__ import annotations

import sys
from typing import Any


def pyplot() -> Any:
    """``matplotlib.pyplot`` with the Agg backend selected (in a Jupyter kernel, its own
    inline backend is kept, so that the figures the API returns show in the notebook)."""
    import matplotlib  # deferred: matplotlib is slow to import

    if not in_notebook():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: as above

    return plt


def in_notebook() -> bool:
    """Whether this runs in a Jupyter kernel (IPython's ZMQ shell, already loaded there)."""
    ipython = sys.modules.get("IPython")
    get = getattr(ipython, "get_ipython", None)
    shell = get() if get is not None else None
    # Colab's shell is a subclass of ipykernel's
    return shell is not None and any(kind.__name__ == "ZMQInteractiveShell"
                                     for kind in type(shell).__mro__)
