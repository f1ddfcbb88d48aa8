"""Ctrl-C held back while something must not be cut in two (a checkpoint being written,
worker processes being started)."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def sigint_deferred() -> Iterator[None]:
    """Run the block whole; a Ctrl-C that arrives meanwhile is handed, when it ends (also in
    an error), to the handler that was there before (Python's raises KeyboardInterrupt).
    Outside the main thread (where Python cannot take signals) a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous if previous is not None else signal.SIG_DFL)
        if caught:  # the user's Ctrl-C wins over whatever else ended the block
            if callable(previous):
                previous(signal.SIGINT, None)
            else:
                raise KeyboardInterrupt
