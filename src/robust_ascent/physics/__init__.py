"""Pure compiled kernels in SI units (radians inside): no config objects, files or printing.

Import rule, checked by tests/test_layers.py: a module here imports only other physics
modules (and numpy, numba, the standard library), never the model, config or study layers.

numba's on-disk cache keys each compiled function on its own source file only, so a kernel
that inlines a function from another module (eom.derivatives inlines the aerodynamics and
atmosphere look-ups) would keep running the old code after that other module changes.
``_invalidate_stale_kernel_cache`` drops this folder's cached kernels whenever any source file
here differs from the one they were compiled from.
"""

from __future__ import annotations

import hashlib
from pathlib import Path


def _invalidate_stale_kernel_cache() -> None:
    folder = Path(__file__).parent
    digest = hashlib.sha256()
    for source in sorted(folder.glob("*.py")):
        digest.update(source.name.encode())
        digest.update(source.read_bytes())
    cache = folder / "__pycache__"
    stamp = cache / "kernels.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for stale in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            stale.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        pass  # a read-only install: numba then compiles in memory (or uses its own cache dir)


_invalidate_stale_kernel_cache()
