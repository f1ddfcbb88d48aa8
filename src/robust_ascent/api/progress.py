"""Progress of the Python API's long work: a line that updates itself in a Jupyter notebook,
plain lines on stderr elsewhere, a callable of the user's own, or nothing.

The API's ``progress`` argument takes ``True`` (the default: shown), ``False`` or ``None``
(silent), or a callable. A Monte Carlo run and a sensitivity study call it as
``progress(done, total)`` in trajectories, an optimisation as ``progress(row)`` with the
generation's history row (``generation``, ``best_objective``, ``feasible``,
``trajectories_per_second``, ...), a reproduction as ``progress(stage, done, total)``, an
optimal-control solve as ``progress(message)`` with each mesh's line.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

from robust_ascent.errors import ConfigError
from robust_ascent.report.pyplot import in_notebook  # the figures ask the same

INTERVAL_VARIABLE = "ASCENT_PROGRESS_INTERVAL"
DEFAULT_INTERVAL_S = 5.0
NOTEBOOK_INTERVAL_S = 0.5
"""Seconds between updates of a notebook's progress line (it replaces itself)."""

Progress = bool | Callable[..., Any] | None
"""What the API's ``progress`` argument takes (the module's docstring)."""


def progress_interval() -> float:
    """Seconds between plain progress lines: ASCENT_PROGRESS_INTERVAL, else 5."""
    text = os.environ.get(INTERVAL_VARIABLE, "").strip()
    if not text:
        return DEFAULT_INTERVAL_S
    try:
        seconds = float(text)
    except ValueError:
        seconds = math.nan
    if not (math.isfinite(seconds) and seconds >= 0):
        raise ConfigError(f"{INTERVAL_VARIABLE}={text[:40]!r}: give the seconds between "
                          "progress lines, a number >= 0")
    return seconds


def duration(seconds: float) -> str:
    """'42 s', '8 min 15 s', '2 h 05 min' (seconds: a time span, s)."""
    whole = round(seconds)
    if whole < 60:
        return f"{max(whole, 0)} s"
    if whole < 3600:
        return f"{whole // 60} min {whole % 60:02d} s"
    return f"{whole // 3600} h {whole % 3600 // 60:02d} min"


def _rate(per_s: float) -> str:
    return f"{per_s:,.0f}" if per_s >= 100 else f"{per_s:.3g}"


class ProgressLines:
    """Plain progress lines of one piece of work counted in ``unit`` (e.g. 'trajectories'):
    at most one per ``interval_s`` seconds, the first at the first update, and one at
    ``finish()``. The rate is measured from the first update on, so that compiling the
    kernels, before it, does not count: the first line has none."""

    def __init__(self, unit: str, interval_s: float, label: str = "",
                 stream: TextIO | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.unit = unit
        self.interval_s = interval_s
        self.prefix = f"progress: {label}: " if label else "progress: "
        self.stream = stream
        self.clock = clock
        self.start = clock()
        self.done = 0
        self.total: int | None = None
        self.note = ""
        self._first: tuple[float, int] | None = None
        self._printed: float | None = None

    def update(self, done: int, total: int | None, note: str = "") -> None:
        """``done`` of ``total`` units are done; ``note`` ends the line."""
        now = self.clock()
        self.done, self.total, self.note = done, total, note
        if self._first is None:
            self._first = (now, done)
        elif self._printed is not None and now - self._printed < self.interval_s:
            return
        self._printed = now
        self._print(self._line(now, finished=False))

    def finish(self) -> None:
        """The end line (when anything was done)."""
        if self._first is not None:
            self._print(self._line(self.clock(), finished=True))

    def _per_s(self, now: float) -> float | None:
        """Units per second since the first update (None before a second one)."""
        assert self._first is not None
        since, at = self._first
        return (self.done - at) / (now - since) if now > since and self.done > at else None

    def _line(self, now: float, finished: bool) -> str:
        count = f"{self.done:,}"
        if self.total:
            count += f"/{self.total:,} {self.unit} ({self.done / self.total:.1%})"
        else:
            count += f" {self.unit}"
        per_s = self._per_s(now)
        parts = [f"{self.prefix}{count}"]
        if per_s is not None:
            parts.append(f"{_rate(per_s)} {self.unit}/s")
        if finished:
            parts.append(f"took {duration(now - self.start)}")
        elif self.total and per_s:
            parts.append(f"{duration((self.total - self.done) / per_s)} left")
        return ", ".join(parts) + (f"; {self.note}" if self.note else "")

    def _print(self, line: str) -> None:
        print(line, file=self.stream or sys.stderr, flush=True)


class NotebookLine:
    """A stream whose every line replaces the last in one notebook output (IPython's
    display handle), so that progress reads as one line that counts up."""

    def __init__(self) -> None:
        self._handle: Any = None

    def write(self, text: str) -> None:
        if not text.strip():
            return
        shown = {"text/plain": text.strip()}  # raw: the text itself, not its repr
        if self._handle is None:  # made at the first line: an early error leaves none
            from IPython.display import display  # deferred: present only in a notebook

            self._handle = display(shown, raw=True, display_id=True)
        else:
            self._handle.update(shown, raw=True)

    def flush(self) -> None:
        pass


class Reporter:
    """The API's progress for one piece of work (a context manager): ``update`` is what the
    study calls, shaped for it, or None when silent. ``unit`` counts the work:
    'trajectories' (``update(done, total)``), 'generations' (``update(row)``) or 'stages'
    (``update(stage, done, total)``)."""

    def __init__(self, progress: Progress, unit: str, label: str,
                 total: int | None = None) -> None:
        self.unit = unit
        self.total = total
        self._custom = progress if callable(progress) else None
        self._lines: dict[str, ProgressLines] = {}
        self._stream: TextIO | NotebookLine | None = None
        self._label = label
        self._shown = bool(progress) and self._custom is None
        self._interval = 0.0
        if self._shown:
            self._interval = NOTEBOOK_INTERVAL_S if in_notebook() else progress_interval()

    def __enter__(self) -> Callable[..., Any] | None:
        if self._custom is not None:
            return self._custom
        if not self._shown:
            return None
        if in_notebook():
            self._stream = NotebookLine()
        if self.unit == "generations":
            return self._generation
        if self.unit == "stages":
            return self._stage
        if self.unit == "messages":
            return self._message
        return self._count

    def _message(self, message: str) -> None:
        print(message, file=self._stream or sys.stderr, flush=True)

    def _line(self, name: str, unit: str) -> ProgressLines:
        if name not in self._lines:
            for other in [k for k in self._lines if k != name]:
                self._lines.pop(other).finish()
            self._lines[name] = ProgressLines(unit, self._interval, name,
                                              stream=self._stream)  # type: ignore[arg-type]
        return self._lines[name]

    def _count(self, done: int, total: int | None) -> None:
        self._line(self._label, self.unit).update(done, total)

    def _generation(self, row: dict[str, Any]) -> None:
        note = (f"best {row['best_objective']:.5g}, "
                f"{'feasible' if row['feasible'] else 'infeasible'}, "
                f"{row['trajectories_per_second']:,.0f} trajectories/s")
        self._line(self._label, "generations").update(row["generation"], self.total, note)

    def _stage(self, stage: str, done: int, total: int) -> None:
        unit = "generations" if "optimisation" in stage else "trajectories"
        self._line(stage, unit).update(done, total)

    def __exit__(self, kind: type[BaseException] | None, *exc: object) -> None:
        if kind is None:
            for lines in self._lines.values():
                lines.finish()
        self._lines.clear()
