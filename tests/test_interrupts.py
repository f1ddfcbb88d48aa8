"""One Ctrl-C stops every executor within seconds, prints one line and leaves no process.

A terminal sends SIGINT to the whole foreground process group, so the tests start ``ascent``
in a group of its own and signal the group, as a terminal would. They are real processes
(no mocks): workers forked, a LocalCluster started, a run under way. A run is under way once
its first progress line is out (cli/progress.py): the tests wait for that line, never for a
time; ASCENT_PROGRESS_INTERVAL keeps it the only one.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest

# One flight takes ~0.1-0.2 ms per core, so this run lasts minutes: it is always interrupted.
LONG_RUN = ["montecarlo", "--samples", "2000000", "--chunk", "2000"]
STOP_WITHIN_S = 20  # seconds from Ctrl-C to exit; generous for a loaded 2-core CI machine
FLYING_WITHIN_S = 600  # bound on start-up, first compilation of the kernels included
FLYING = re.compile(r"progress: [\d,]+/2,000,000 trajectories \(")


ASCENT_SCRIPT = Path(sys.executable).parent / "ascent"
"""The installed command, as the README runs it (pip writes it beside this Python)."""


class Ascent:
    """``python -m robust_ascent ARGS`` in a process group of its own; stderr read as it
    comes, one progress line at most (the first: the run is flying)."""

    def __init__(self, argv: list[str], cwd: Path | None = None, script: bool = False) -> None:
        def own_group() -> None:
            signal.signal(signal.SIGINT, signal.SIG_DFL)  # pytest's children may inherit SIG_IGN
            os.setpgrp()

        env = {**os.environ, "ASCENT_PROGRESS_INTERVAL": "1e9"}
        command = [str(ASCENT_SCRIPT)] if script else [sys.executable, "-m", "robust_ascent"]
        self.process = subprocess.Popen([*command, *argv],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                        text=True, preexec_fn=own_group, cwd=cwd, env=env)
        self.pid = self.process.pid
        self.lines: list[str] = []
        self.flying = threading.Event()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.process.stderr is not None
        for line in self.process.stderr:
            self.lines.append(line.rstrip("\n"))
            if FLYING.match(line):
                self.flying.set()

    def interrupt(self) -> None:
        os.killpg(self.pid, signal.SIGINT)

    def wait(self, timeout_s: float) -> tuple[int, list[str]]:
        """Exit status and stderr lines; fails (killing the group) if it runs on."""
        try:
            code = self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(self.pid, signal.SIGKILL)
            self.process.wait()
            pytest.fail(f"still running {timeout_s} s after Ctrl-C; stderr: {self.lines}")
        self._reader.join(timeout=10)
        return code, self.lines


def _start(executor: str, progress: bool = False) -> Ascent:
    argv = [*LONG_RUN, "--executor", executor, *([] if progress else ["--no-progress"])]
    if executor != "threads":
        argv += ["--workers", "2"]
    return Ascent(argv)


def _wait_for_children(run: Ascent, count: int, timeout_s: float) -> list[psutil.Process]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        children = psutil.Process(run.pid).children(recursive=True)
        if len(children) >= count or run.process.poll() is not None:
            return children
        time.sleep(0.05)
    return psutil.Process(run.pid).children(recursive=True)


def _interrupt_and_check(run: Ascent, children: list[psutil.Process], before: int = 0) -> None:
    """Ctrl-C: exit status 130 and, after the ``before`` lines printed until now, exactly one
    line, ``interrupted``; no process left."""
    run.interrupt()
    begin = time.monotonic()
    code, lines = run.wait(STOP_WITHIN_S)
    took = time.monotonic() - begin
    assert code == 130, lines
    assert lines[before:] == ["interrupted"], lines
    _, alive = psutil.wait_procs(children, timeout=5)
    alive = [p for p in alive if p.status() != psutil.STATUS_ZOMBIE]
    for leftover in alive:
        leftover.kill()
    assert not alive, f"left running after {took:.1f} s: {[p.cmdline()[:3] for p in alive]}"


def _wait_until_flying(run: Ascent) -> None:
    """Until the first progress line: a chunk is done, the next ones are in flight."""
    if not run.flying.wait(FLYING_WITHIN_S):
        os.killpg(run.pid, signal.SIGKILL)
        pytest.fail(f"no progress line within {FLYING_WITHIN_S} s: {run.lines}")


@pytest.mark.parametrize("executor", ["threads", "processes", "dask"])
def test_ctrl_c_mid_run_stops_quietly(executor: str) -> None:
    run = _start(executor, progress=True)
    _wait_until_flying(run)
    # threads: none; processes: fork server, resource tracker, 2 workers; dask: also nannies
    children = psutil.Process(run.pid).children(recursive=True)
    assert len(children) >= {"threads": 0, "processes": 4, "dask": 4}[executor]
    assert len(run.lines) == 1 and FLYING.match(run.lines[0]), run.lines
    _interrupt_and_check(run, children, before=1)


@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_ctrl_c_while_workers_start_stops_quietly(executor: str) -> None:
    run = _start(executor)
    children = _wait_for_children(run, 1, timeout_s=60)  # the first helper process is up
    time.sleep(0.3)
    children = psutil.Process(run.pid).children(recursive=True) or children
    _interrupt_and_check(run, children)


def _interpreter_takes_sigint(pid: int, timeout_s: float = 60) -> None:
    """Until the interpreter catches SIGINT itself (its first act, before site and before
    any line of the program: SigCgt in /proc). Earlier, Ctrl-C ends a process by the signal
    whatever it runs; on a loaded machine that moment can be past 50 ms after the start."""
    mask = 1 << (signal.SIGINT - 1)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            status = Path(f"/proc/{pid}/status").read_text()
        except OSError:
            return
        caught = next(line for line in status.splitlines() if line.startswith("SigCgt:"))
        if int(caught.split()[1], 16) & mask:
            return
        time.sleep(0.0005)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc (Linux)")
@pytest.mark.skipif(not ASCENT_SCRIPT.exists(), reason="the ascent command is not installed")
@pytest.mark.parametrize("delay_s", [0.05, 0.2, 0.5, 1, 2])
def test_ctrl_c_at_start_up(delay_s: float, tmp_path: Path) -> None:
    """Ctrl-C while the interpreter loads its site, the command loads (numpy, numba, ...),
    the configuration is read or the kernels compile: wherever it lands, one line and 130,
    and nothing in --out or the working directory."""
    # chunks of 1e6 samples (50 s each here, seconds on many cores): none finishes in 2 s, so there
    # is nothing to keep for a resume and nothing may be left behind
    run = Ascent([*LONG_RUN, "--chunk", "1000000", "--no-progress", "--out", "out"],
                 cwd=tmp_path, script=True)
    _interpreter_takes_sigint(run.pid)  # the interpreter's own first instant is not ours
    time.sleep(delay_s)  # a start time, not a wait: where start-up is by then does not matter
    _interrupt_and_check(run, [])
    assert not any("Traceback" in line for line in run.lines)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_more_ctrl_c_while_it_stops_or_exits_change_nothing() -> None:
    """Ctrl-C after Ctrl-C, from mid-run until the process has gone (through the stopping,
    the interpreter's shut-down and its exit handlers): still one line and 130."""
    run = _start("threads", progress=True)
    _wait_until_flying(run)
    while run.process.poll() is None:
        try:
            run.interrupt()
        except ProcessLookupError:  # gone between the poll and the signal
            break
        time.sleep(0.002)  # a burst, not a wait for anything: how fast does not matter
    code, lines = run.wait(STOP_WITHIN_S)
    assert code == 130, lines
    assert lines[1:] == ["interrupted"], lines


def test_ctrl_c_inside_a_finalizer_is_taken_again_outside_it(monkeypatch) -> None:
    """A KeyboardInterrupt raised inside a ``__del__`` is printed and dropped by Python (seen
    once with dask's futures: the run went on after Ctrl-C). There the handler raises
    nothing and sends the Ctrl-C again, which then stops the command as usual."""
    from robust_ascent import entry

    monkeypatch.setattr(entry, "_stopping", False)
    again = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *_: again.set())
    raised: list[bool] = []

    class Collected:
        def __del__(self) -> None:
            try:
                entry._stop_command(signal.SIGINT, sys._getframe())
                raised.append(False)
            except KeyboardInterrupt:
                raised.append(True)

    try:
        Collected()  # collected at once: its __del__ runs here
        deadline = time.monotonic() + 30.0
        while not again.is_set() and time.monotonic() < deadline:
            time.sleep(0.01)  # the re-sent signal runs the handler between these
        assert raised == [False] and again.is_set()
        assert not entry._stopping  # the re-sent Ctrl-C is the one that stops
        with pytest.raises(KeyboardInterrupt):  # outside a finalizer: the usual stop
            entry._stop_command(signal.SIGINT, sys._getframe())
    finally:
        signal.signal(signal.SIGINT, previous)
