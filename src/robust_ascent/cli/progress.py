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

import sys
from collections.abc import Callable
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from robust_ascent.api.progress import (  # the lines are the API's own
    ProgressLines,
    progress_interval,
)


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
