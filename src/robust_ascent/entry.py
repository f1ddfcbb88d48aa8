"""The ``ascent`` command's first instructions: Ctrl-C is taken before anything heavy loads.

Loading the command (numpy, scipy, numba, pydantic, rich) takes a second or more, and a
Ctrl-C meanwhile, or while the interpreter shuts down, would print Python's traceback and end
the process by the signal. From here on every Ctrl-C ends in one line, ``interrupted``, on
stderr and exit status 130:

- while the command loads, or once it has returned: at once (os._exit), since nothing is
  under way then that needs stopping, and the interpreter's own shut-down cannot print a
  traceback on top of the line;
- while it runs: as KeyboardInterrupt, which stops the executors and removes what is staged
  (robust_ascent.cli turns it into the line); a further Ctrl-C while it stops is ignored, so
  that this clean-up is never cut in two.

This module imports only what the interpreter has loaded already (not even ``signal``, whose
enum costs 10 ms), so that it takes effect within a millisecond of the interpreter's start-up.
"""

from __future__ import annotations

import _signal as signal  # the interpreter's own, loaded already (signal loads enum: 10 ms)
import _thread
import atexit
import os
import sys
import time

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing (mypy reads the name)
if TYPE_CHECKING:
    from types import FrameType
    from typing import NoReturn

EXIT_INTERRUPTED = 130

_said = False  # "interrupted" is on stderr already
_stopping = False  # a Ctrl-C is being handled by the running command
_exit_code: int | None = None  # what main returned: the process's status at exit


def _say_interrupted() -> None:
    global _said
    if not _said:
        _said = True
        try:  # noqa: SIM105 - contextlib is not loaded yet, and costs milliseconds
            sys.stdout.flush()  # what a finished command printed stays printed
        except (OSError, ValueError, RuntimeError):  # closed pipe, closed file, mid-write
            pass
        try:  # noqa: SIM105
            os.write(2, b"interrupted\n")  # no buffer to be caught half-way through
        except OSError:
            pass


def _exit_now(signum: int = 0, frame: FrameType | None = None) -> NoReturn:
    """Ctrl-C while nothing is under way: the line, and exit status 130 at once."""
    _say_interrupted()
    os._exit(EXIT_INTERRUPTED)


def _in_finalizer(frame: FrameType | None) -> bool:
    """Whether the interrupted code runs inside a ``__del__``, where an exception is printed
    ("Exception ignored in") and dropped: a library's object collected mid-run (dask's
    futures are)."""
    while frame is not None:
        if frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def _interrupt_later(delay_s: float) -> None:
    """Send this process a Ctrl-C after ``delay_s`` (from a thread of its own)."""
    time.sleep(delay_s)
    os.kill(os.getpid(), signal.SIGINT)


def _stop_command(signum: int, frame: FrameType | None) -> None:
    """Ctrl-C while a command runs: the first stops it; more are ignored while it stops.
    Caught inside a finalizer, the KeyboardInterrupt would be lost and the run go on: the
    Ctrl-C is then taken again 50 ms later, from a timer, outside it."""
    global _stopping
    if _stopping:
        return
    if _in_finalizer(frame):
        _thread.start_new_thread(_interrupt_later, (0.05,))
        return
    _stopping = True
    raise KeyboardInterrupt


def _exit_as_returned() -> None:
    """The last exit handler (the first registered): the interpreter's remaining shut-down
    frees memory only, so end here, where a Ctrl-C still finds ``_exit_now``."""
    if _exit_code is None:  # main did not return (an uncaught exception): Python's own exit
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        return
    for stream in (sys.stdout, sys.stderr):
        try:  # noqa: SIM105
            stream.flush()
        except (OSError, ValueError):  # a reader that went away: nothing more to tell it
            pass
    os._exit(_exit_code)


def main(argv: list[str] | None = None) -> int:
    """The ``ascent`` command (argv: its arguments; default sys.argv[1:]) -> exit status.

    It owns the process's Ctrl-C and its exit: call it as a program's entry point only.
    """
    global _exit_code, _said
    signal.signal(signal.SIGINT, _exit_now)
    atexit.register(_exit_as_returned)  # before any library registers: so it runs last
    try:
        # deferred: the command loads numpy, scipy and numba, after Ctrl-C is handled
        from robust_ascent.cli import main as run_command
    except KeyboardInterrupt:  # one that came before the handler above was set
        _exit_now()
    try:
        signal.signal(signal.SIGINT, _stop_command)
        code = run_command(argv)
    except KeyboardInterrupt:  # one that came outside the command's own handling
        _say_interrupted()
        code = EXIT_INTERRUPTED
    finally:
        signal.signal(signal.SIGINT, _exit_now)
    if code == EXIT_INTERRUPTED:  # the command has said so itself
        _said = True
    _exit_code = code
    return code
