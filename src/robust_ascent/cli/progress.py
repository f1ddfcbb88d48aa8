"""Progress of the long commands on stderr: a rich bar on a terminal, plain lines otherwise.

A plain line, for a log or a pipe, reads::

    progress: 12,000/2,000,000 trajectories (0.6%), 4,010 trajectories/s, 8 min 15 s left

(``progress: STAGE: ...`` for a stage of ``ascent reproduce``; the rate and the time left
from the second line on, the rate measured since the first): at most one every
``progress_interval()`` seconds (5; the environment variable ASCENT_PROGRESS_INTERVAL sets
it, 0 prints one per update), and one when the work ends, ``... took 8 min 20 s``. None is
printed for work stopped by Ctrl-C or an error, so that the last line says why it ended.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from robust_ascent.errors import ConfigError

INTERVAL_VARIABLE = "ASCENT_PROGRESS_INTERVAL"
DEFAULT_INTERVAL_S = 5.0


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


def rich_progress(label: str, *extra: Any, transient: bool = True) -> Any:
    """A rich Progress on stderr: label, bar, done/total, ``extra`` columns, elapsed time."""
    return Progress(TextColumn(label), BarColumn(), MofNCompleteColumn(), *extra,
                    TimeElapsedColumn(), console=Console(stderr=True, highlight=False),
                    transient=transient)


class ProgressBar:
    """Progress of a batch of flights, ``update(done, total)``: a rich bar on a terminal,
    plain lines otherwise, nothing when not ``enabled``."""

    unit = "trajectories"

    def __init__(self, total: int | None, enabled: bool) -> None:
        self.total = total
        self.enabled = enabled
        self.terminal = sys.stderr.isatty()
        # read before the work starts: a bad setting is an input error, not a late failure
        self.interval_s = progress_interval() if enabled and not self.terminal else 0.0
        self._bar: Any = None
        self._lines: ProgressLines | None = None

    def __enter__(self) -> Any:
        if not self.enabled:
            return None
        if not self.terminal:
            self._lines = ProgressLines(self.unit, self.interval_s)
            return self._plain_update(self._lines)
        return self._bar_update()

    def _plain_update(self, lines: ProgressLines) -> Callable[..., None]:
        return lines.update

    def _bar_update(self) -> Callable[..., None]:
        self._bar = rich_progress("trajectories", TimeRemainingColumn())
        self._bar.start()
        task = self._bar.add_task("mc", total=self.total)

        def update(done: int, total: int) -> None:
            self._bar.update(task, completed=done, total=total)

        return update

    def __exit__(self, kind: type[BaseException] | None, *exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()
        if self._lines is not None and kind is None:
            self._lines.finish()


class GenerationProgressBar(ProgressBar):
    """Progress over generations, ``update(row)`` with an optimiser's history row: best
    objective, feasibility and trajectories per second."""

    unit = "generations"

    @staticmethod
    def _status(row: dict[str, Any]) -> str:
        return (f"best {row['best_objective']:.5g}, "
                f"{'feasible' if row['feasible'] else 'infeasible'}, "
                f"{row['trajectories_per_second']:,.0f} trajectories/s")

    def _plain_update(self, lines: ProgressLines) -> Callable[..., None]:
        def update(row: dict[str, Any]) -> None:
            lines.update(row["generation"], self.total, self._status(row))

        return update

    def _bar_update(self) -> Callable[..., None]:
        self._bar = rich_progress("generation", TextColumn("{task.fields[status]}"))
        self._bar.start()
        task = self._bar.add_task("opt", total=self.total, status="")

        def update(row: dict[str, Any]) -> None:
            self._bar.update(task, completed=row["generation"], status=self._status(row))

        return update


class StageProgress:
    """Progress of a study in stages (``ascent reproduce``): ``stage(name)`` as each starts,
    ``advance(name, done, total)`` as it goes; a rich bar per stage on a terminal, plain
    lines per stage otherwise (an optimisation's in generations, others' in trajectories)."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.terminal = sys.stderr.isatty()
        self.interval_s = progress_interval() if enabled and not self.terminal else 0.0
        self._bars: Any = None
        self._tasks: dict[str, Any] = {}
        self._lines: dict[str, ProgressLines] = {}
        self._current: str | None = None

    def __enter__(self) -> StageProgress:
        if self.enabled and self.terminal:
            self._bars = rich_progress("{task.description:<28}", transient=False)
            self._bars.start()
        return self

    def stage(self, name: str) -> None:
        self._finish_current()
        self._current = name
        if self._bars is not None:
            self._tasks[name] = self._bars.add_task(name, total=None)

    def advance(self, name: str, done: int, total: int) -> None:
        if self._bars is not None:
            self._bars.update(self._tasks[name], completed=done, total=total)
        elif self.enabled:
            unit = "generations" if "optimisation" in name else "trajectories"
            lines = self._lines.setdefault(name, ProgressLines(unit, self.interval_s, name))
            lines.update(done, total)

    def _finish_current(self) -> None:
        if self._current in self._lines:
            self._lines.pop(self._current).finish()

    def __exit__(self, kind: type[BaseException] | None, *exc: object) -> None:
        if self._bars is not None:
            self._bars.stop()
        if kind is None:
            self._finish_current()
