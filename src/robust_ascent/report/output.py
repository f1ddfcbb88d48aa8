"""Result folders: checked before the work, written all-or-nothing, never mixed with others.

A run writes its files into a staging folder *inside* the destination (so the final rename
never crosses a file system, even when the destination is a mount point, and a run killed
mid-write leaves nothing outside it), then moves them into place. A folder that already holds
files is refused unless ``overwrite`` is given; the files an earlier run of this tool wrote
there (listed in MANIFEST) are then removed, so results of two runs are never mixed. Files
the tool did not write are never removed: a manifest entry counts only while the file still
has the size and modification time recorded, and a file of the user's that has the name of a
new result is kept, renamed ``NAME.before-overwrite``. The move into place holds a lock on the
folder and is not cut in two by Ctrl-C.

A long run may keep its finished parts in ``PARTIAL`` inside the destination while it works
(a Monte Carlo's chunks), so that an interrupted run can go on; that folder is the tool's own
bookkeeping, not a result. ``save_npz`` writes the same bytes for the same arrays (no time
stamps), and ``naming`` makes a write error name its file.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import socket
import tempfile
import zipfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from robust_ascent.errors import ConfigError
from robust_ascent.interrupts import sigint_deferred

MANIFEST = ".ascent-outputs.json"
LOCK = ".ascent-outputs.lock"
STAGING_PREFIX = ".ascent-staging-"
PARTIAL = ".ascent-partial"
"""The folder inside --out where a run keeps its finished parts until its results are in."""
NPZ_DATE_TIME = (1980, 1, 1, 0, 0, 0)
"""The time stamp of every member of an npz save_npz writes (zip's earliest): no clock in
the bytes."""
KEPT_SUFFIX = ".before-overwrite"
_HOST = "".join(c if c.isalnum() or c in "._" else "_" for c in socket.gethostname()) or "host"
SHOWN = 4  # names listed in a message before "and N more"


def listing(names: Iterable[str]) -> str:
    """'a, b, c, d and 3 more'."""
    names = list(names)
    shown = ", ".join(names[:SHOWN])
    return shown + (f" and {len(names) - SHOWN} more" if len(names) > SHOWN else "")


def _stale_staging(folder: Path) -> list[Path]:
    """Staging folders left by a run on this host that was killed (its process is gone);
    another host's (a shared file system) are never judged."""
    stale = []
    for entry in folder.iterdir():
        if not (entry.is_dir() and not entry.is_symlink()
                and entry.name.startswith(STAGING_PREFIX)):
            continue
        host, _, rest = entry.name[len(STAGING_PREFIX):].partition("-")
        pid_text = rest.partition("-")[0]
        if host != _HOST or not pid_text.isdigit():
            continue
        try:
            os.kill(int(pid_text), 0)
        except ProcessLookupError:
            stale.append(entry)
        except PermissionError:  # another user's live process
            pass
    return stale


def _stamp(path: Path) -> dict[str, int] | None:
    try:
        info = path.lstat()
    except OSError:
        return None
    if not path.is_file() or path.is_symlink():
        return None
    return {"size": info.st_size, "mtime_ns": info.st_mtime_ns}


def previous_outputs(folder: Path) -> list[str]:
    """Files the last run of this tool wrote into ``folder`` and that are still as it left
    them (same size and modification time): only these may be replaced or removed."""
    try:
        files = json.loads((folder / MANIFEST).read_text()).get("files", {})
    except (OSError, ValueError, AttributeError):
        return []
    if not isinstance(files, dict):
        return []
    return sorted(name for name, stamp in files.items()
                  if isinstance(name, str) and name and "/" not in name
                  and name not in (".", "..") and stamp == _stamp(folder / name))


def _held(folder: Path) -> list[str]:
    """What a folder holds, less this tool's own bookkeeping."""
    return sorted(e.name for e in folder.iterdir()
                  if e.name not in (MANIFEST, LOCK, PARTIAL)
                  and not e.name.startswith(STAGING_PREFIX))


def save_npz(path: Path, arrays: dict[str, Any], *, compressed: bool = True) -> None:
    """``numpy.savez(_compressed)`` whose bytes depend on the arrays alone.

    numpy 2.4 on CPython 3.11 already writes the same bytes (zipfile stamps a member opened
    for writing by name with 1980-01-01), but that is zipfile's default, not a promise;
    here every member carries NPZ_DATE_TIME explicitly, and the bytes are numpy's own
    (tests/test_resume.py compares them).
    """
    method = zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED
    with naming(path), zipfile.ZipFile(path, "w", compression=method, allowZip64=True) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(name + ".npy", date_time=NPZ_DATE_TIME)
            info.compress_type = method
            with zf.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


@contextlib.contextmanager
def naming(path: Path) -> Iterator[None]:
    """An OSError raised inside names ``path`` when it names no file (a write that fails
    for a full disk names none)."""
    try:
        yield
    except OSError as exc:
        if exc.filename is None:
            exc.filename = str(path)
        raise


def clear_previous_outputs(folder: Path) -> None:
    """Remove the files the last run of this tool wrote into ``folder`` (``overwrite``)."""
    for name in previous_outputs(folder):
        (folder / name).unlink(missing_ok=True)


def check_output_folder(destination: str | Path, *, overwrite: bool = False, label: str = "out",
                        overwrite_hint: str = "pass overwrite=True",
                        allow: Iterable[str] = ()) -> None:
    """Fail early, before any work, if ``destination`` cannot take this run's results.

    ``allow`` names files a run may find there (an optimisation's own checkpoint).
    """
    target = Path(destination)
    if any(len(part.encode()) > 255 for part in target.parts):
        raise ConfigError(f"{label}: a folder name is longer than 255 bytes; use a shorter one")
    if len(str(target).encode()) > 3800:
        raise ConfigError(f"{label}: the path is longer than 3800 bytes; use a shorter one")
    if target.exists() and not target.is_dir():
        raise ConfigError(f"{label} {target}: exists and is not a folder")
    _probe_writable(target, label)
    if not target.is_dir():
        return
    for stale in _stale_staging(target):
        shutil.rmtree(stale, ignore_errors=True)
    held = [name for name in _held(target) if name not in set(allow)]
    if held and not overwrite:
        raise ConfigError(f"{label} {target}: already holds {listing(held)}: choose a new or "
                          f"empty folder, or {overwrite_hint} to replace the results there")


def _probe_writable(target: Path, label: str) -> None:
    """Create ``target`` (and any missing parents) and a file in it, then remove all that was
    created: the only test that holds for root, read-only mounts and /proc alike."""
    missing = [p for p in [target, *target.parents] if not p.exists()]
    try:
        target.mkdir(parents=True, exist_ok=True)
        handle, probe = tempfile.mkstemp(prefix=STAGING_PREFIX + "probe-", dir=target)
        os.close(handle)
        Path(probe).unlink()
    except OSError as exc:
        raise ConfigError(f"{label} {target}: cannot write there "
                          f"({exc.strerror or type(exc).__name__})") from None
    finally:
        for created in missing:  # deepest first
            try:
                created.rmdir()
            except OSError:
                break


def record_outputs(folder: Path, written: Iterable[str], *, overwrite: bool) -> None:
    """After a run wrote ``written`` straight into ``folder``: with ``overwrite``, remove what
    an earlier run wrote there and this one did not; then list this run's files."""
    written = sorted(set(written))
    if overwrite:
        for name in previous_outputs(folder):
            if name not in written:
                (folder / name).unlink(missing_ok=True)
    stamps = {name: _stamp(folder / name) for name in written}
    partial = folder / (MANIFEST + ".partial")
    partial.write_text(json.dumps({"tool": "robust-ascent", "files": stamps}, indent=1) + "\n")
    os.replace(partial, folder / MANIFEST)


@contextlib.contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """An exclusive lock on the folder (POSIX advisory; a no-op where flock is missing)."""
    with (folder / LOCK).open("a") as handle:
        try:
            import fcntl  # POSIX only: where it is missing, no lock is taken

            fcntl.flock(handle, fcntl.LOCK_EX)
        except (ImportError, OSError):  # pragma: no cover - not POSIX, or no locks there
            pass
        yield


class OutputFolder:
    """``with OutputFolder(dest) as scratch:`` write into ``scratch``; on success the files
    move into ``dest``, ``written`` lists them and ``kept`` the user's files renamed out of
    their way. On an exception nothing moves, the scratch folder goes, and so do ``dest``
    and its parents where this run created them (only while empty)."""

    def __init__(self, destination: str | Path, *, overwrite: bool = False,
                 allow: Iterable[str] = ()) -> None:
        self.destination = Path(destination)
        self.overwrite = overwrite
        self.allow = frozenset(allow)  # files a run may find there (check_output_folder)
        self.written: list[str] = []
        self.kept: list[str] = []
        self._created: list[Path] = []
        self._scratch: Path | None = None

    def __enter__(self) -> Path:
        self._created = [p for p in [self.destination, *self.destination.parents]
                         if not p.exists()]
        self.destination.mkdir(parents=True, exist_ok=True)
        self._scratch = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{_HOST}-{os.getpid()}-",
                                              dir=self.destination))
        return self._scratch

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        assert self._scratch is not None
        keep_scratch = False
        try:
            if exc_type is None:
                with sigint_deferred(), _locked(self.destination):
                    keep_scratch = self._move_into_place()
        finally:
            if not keep_scratch:
                shutil.rmtree(self._scratch, ignore_errors=True)
            if exc_type is not None:
                for created in self._created:  # deepest first; only while empty
                    try:
                        created.rmdir()
                    except OSError:
                        break

    def _move_into_place(self) -> bool:
        """Move the staged files in (under the lock). True when they had to stay staged."""
        assert self._scratch is not None
        names = sorted(item.name for item in self._scratch.iterdir())
        ours = set(previous_outputs(self.destination))
        held = [name for name in _held(self.destination) if name not in self.allow]
        if held and not self.overwrite:
            # another run wrote here while this one worked: keep this run's files apart
            unsaved = self.destination / f"unsaved-run-{os.getpid()}"
            self._scratch.replace(unsaved)
            raise ConfigError(f"out {self.destination}: another run wrote {listing(held)} "
                              f"there meanwhile; this run's files are in {unsaved}")
        for name in names:
            target = self.destination / name
            if name in ours or not (target.exists() or target.is_symlink()):
                target.unlink(missing_ok=True)
            else:  # the user's: keep it, out of the way
                kept = target.with_name(name + KEPT_SUFFIX)
                if kept.exists() or kept.is_symlink():
                    kept = Path(tempfile.mkdtemp(prefix=name + KEPT_SUFFIX + "-",
                                                 dir=self.destination)) / name
                target.replace(kept)
                self.kept.append(str(kept.relative_to(self.destination)))
            (self._scratch / name).replace(target)
        self.written = names
        record_outputs(self.destination, names, overwrite=self.overwrite)
        return False


def output_folder(destination: str | Path, *, overwrite: bool = True) -> OutputFolder:
    """An OutputFolder (kept for callers that stage into a folder they own)."""
    return OutputFolder(destination, overwrite=overwrite)
