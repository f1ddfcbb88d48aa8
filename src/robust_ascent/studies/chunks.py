"""Finished chunks of a Monte Carlo run kept on disk, so that a run cut short (Ctrl-C, a
kill, a full disk) goes on from them: ``run.json`` names the run (everything that determines
its numbers), ``chunk-<first sample>.npz`` holds each chunk's plain arrays.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from robust_ascent.config import config_to_toml, parse_config
from robust_ascent.config.models import Config, Tolerances
from robust_ascent.data.aero_tables import AeroTable
from robust_ascent.errors import ConfigError, RobustAscentError
from robust_ascent.guidance import law_of
from robust_ascent.interrupts import sigint_deferred
from robust_ascent.simulate import GuidanceDiagnostics

RUN_FILE = "run.json"
"""The manifest of a folder of kept chunks: the run's identity and settings."""
CHUNK_FORMAT = 5  # 2: guidance diagnostics; 3: and the loads; 4: held cycles; 5: outputs
CHUNK_ARRAYS = ("final", "final_time", "status", "propellant_left_kg", "guidance", "loads",
                "derived")
"""The arrays of a kept chunk, in the order fly_samples returns them."""

Chunk = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
              np.ndarray]
"""Final states (n, 7), final times, status codes (the kernel's), propellant left, the guidance
diagnostics (n, 5: simulate.GuidanceDiagnostics.columns, zeros for an open-loop law), the
loads (n, 6: simulate.LoadDiagnostics.columns) and the derived outputs asked for (n, m:
robust_ascent.derived.columns; m = 0 for none) of n samples."""


class ChunkWriteError(RobustAscentError):
    """A finished chunk could not be stored (a full disk, a read-only folder): the chunks
    stored before it are kept, and the run can go on from them once the cause is gone."""

    def __init__(self, path: Path, reason: str, kept_samples: int, folder: Path) -> None:
        self.path, self.reason, self.kept_samples, self.folder = path, reason, kept_samples, folder
        super().__init__(f"cannot write {path} ({reason}): the {kept_samples} samples finished "
                         f"before it are kept in {folder}; free space, then run again with "
                         "the same folder to fly only the missing samples")


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _tool_version() -> str:
    try:
        return metadata.version("robust-ascent")
    except metadata.PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


def run_identity(config: Config, design: Sequence[float], aero_table: AeroTable, *,
                 samples: int, sampler: str, seed: int, chunk_size: int,
                 stop_ci_width_m: float | None, tolerances: Tolerances, probability: float,
                 payload_search: bool, outputs: Sequence[str] = ()) -> dict[str, Any]:
    """Everything that determines a run's numbers, as JSON data: two runs with the same
    identity fly the same chunks and summarise them the same way."""
    table = b"".join(np.ascontiguousarray(a, dtype=np.float64).tobytes()
                     for a in (aero_table.mach, aero_table.alpha_deg, aero_table.cd,
                               aero_table.cl))
    return {
        "tool": "robust-ascent", "tool_version": _tool_version(), "format": CHUNK_FORMAT,
        "config_sha256": _sha256(config.model_dump_json().encode()),
        "aero_table_sha256": _sha256(table),
        "method": config.numerics.method,
        "law": law_of(config).name, "design": [float(v) for v in design],
        "samples": samples, "sampler": sampler, "seed": seed, "chunk_size": chunk_size,
        "stop_ci_width_m": stop_ci_width_m, "tolerances": tolerances.model_dump(),
        "probability": probability, "payload_search": payload_search,
        "outputs": list(outputs),
    }


@dataclass(frozen=True)
class StoredRun:
    """The settings a folder of kept chunks records: ``run_montecarlo(config, **settings,
    keep=folder)`` goes on with that run."""

    config: Config
    settings: dict[str, Any]
    chunks: int  # chunk files found


def stored_run(folder: str | Path) -> StoredRun:
    """Read the run a folder of kept chunks belongs to (its run.json), to go on with it."""
    folder = Path(folder)
    path = folder / RUN_FILE
    try:
        data = json.loads(path.read_text())
        identity = data["identity"]
        config = parse_config(data["config_toml"], source=str(path))
        settings = {
            "design": tuple(float(v) for v in identity["design"]),
            "samples": int(identity["samples"]), "sampler": str(identity["sampler"]),
            "seed": int(identity["seed"]), "chunk_size": int(identity["chunk_size"]),
            "stop_ci_width_m": (None if identity["stop_ci_width_m"] is None
                                else float(identity["stop_ci_width_m"])),
            "tolerances": Tolerances(**identity["tolerances"]),
            "probability": float(identity["probability"]),
            "payload_search": bool(identity["payload_search"]),
            "outputs": tuple(str(name) for name in identity.get("outputs", ())),
        }
    except FileNotFoundError:
        raise ConfigError(f"{folder}: no {RUN_FILE} there: not a folder of kept Monte Carlo "
                          "chunks") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    except (ValueError, KeyError, TypeError, AttributeError, ValidationError):
        raise ConfigError(f"{path}: damaged, the run cannot go on from it: start it "
                          "again") from None
    return StoredRun(config, settings, len(list(folder.glob("chunk-*.npz"))))


class ChunkStore:
    """Finished chunks of one run in a folder: ``run.json`` (the run's identity and its
    configuration as TOML) and ``chunk-<first sample>.npz`` per chunk, plain arrays only
    (read with allow_pickle=False: loading one runs no code).

    Each file is written to a temporary name and renamed into place, so a file that exists
    is whole; a chunk whose file does not match the run (wrong size, another run's) is
    flown again.
    """

    def __init__(self, folder: str | Path, identity: dict[str, Any], config: Config) -> None:
        self.folder = Path(folder)
        self.identity = identity
        self.config = config
        self.key = _sha256(json.dumps(identity, sort_keys=True).encode())
        self.kept_samples = 0

    def open(self, spans: Sequence[tuple[int, int]]) -> dict[int, Chunk]:
        """Check (or record) the run's identity; the chunks already here, by first sample."""
        path = self.folder / RUN_FILE
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            if path.exists():
                self._check(path)
            else:
                self._write(path, lambda handle: handle.write(json.dumps(
                    {"identity": self.identity, "identity_sha256": self.key,
                     "config_toml": config_to_toml(self.config)}, indent=1).encode() + b"\n"))
        except OSError as exc:
            raise ChunkWriteError(Path(exc.filename or path), exc.strerror or str(exc),
                                  0, self.folder) from None
        for stray in self.folder.glob(".chunk-*"):  # a write cut short by a kill
            stray.unlink(missing_ok=True)
        found = {}
        for a, b in spans:
            chunk = self._load(a, b)
            if chunk is not None:
                found[a] = chunk
                self.kept_samples += b - a
        return found

    def _check(self, path: Path) -> None:
        try:
            theirs = json.loads(path.read_text())["identity"]
        except (OSError, ValueError, KeyError, TypeError):
            raise ConfigError(f"{path}: damaged: remove {self.folder} to start the run "
                              "afresh") from None
        if theirs == self.identity:
            return
        if not isinstance(theirs, dict):
            raise ConfigError(f"{path}: damaged: remove {self.folder} to start the run "
                              "afresh")
        key = next(k for k in sorted(set(theirs) | set(self.identity))
                   if theirs.get(k) != self.identity.get(k))
        raise ConfigError(f"{self.folder}: holds the chunks of another run ({key} "
                          f"{theirs.get(key)!r} there, {self.identity.get(key)!r} in this "
                          "one): go on with that run's own settings, or use another folder")

    def _name(self, a: int) -> Path:
        return self.folder / f"chunk-{a:09d}.npz"

    def _load(self, a: int, b: int) -> Chunk | None:
        try:
            with np.load(self._name(a), allow_pickle=False) as data:
                if str(data["run"]) != self.key:
                    return None
                chunk = tuple(np.array(data[name]) for name in CHUNK_ARRAYS)
        except (OSError, ValueError, KeyError, EOFError):
            return None  # missing or unreadable: fly it again
        final, final_time, status, left, guidance, loads, derived = chunk
        n = b - a
        if (final.shape != (n, 7) or any(x.shape != (n,) for x in (final_time, status, left))
                or guidance.shape != (n, len(GuidanceDiagnostics.NAMES))
                or loads.shape != (n, 6) or final.dtype.kind != "f"
                or status.dtype.kind not in "iu" or guidance.dtype.kind not in "iu"
                or loads.dtype.kind != "f" or derived.ndim != 2 or len(derived) != n
                or derived.dtype.kind != "f"):
            return None
        return final, final_time, status, left, guidance, loads, derived

    def save(self, a: int, chunk: Chunk) -> None:
        """Store the chunk that starts at sample ``a`` (whole, or not at all)."""
        path = self._name(a)
        arrays = {"run": np.array(self.key), **dict(zip(CHUNK_ARRAYS, chunk, strict=True))}
        try:
            self._write(path, lambda handle: np.savez(handle, **arrays))  # type: ignore[arg-type]
        except OSError as exc:
            raise ChunkWriteError(path, exc.strerror or str(exc), self.kept_samples,
                                  self.folder) from None
        self.kept_samples += len(chunk[2])

    def _write(self, path: Path, write: Callable[[Any], Any]) -> None:
        # a Ctrl-C waits until the file is whole and in place: the chunks reported kept are
        temporary = path.with_name(f".chunk-{os.getpid()}-{path.name}.partial")
        with sigint_deferred():
            try:
                with temporary.open("wb") as handle:
                    write(handle)
                    handle.flush()
                    os.fsync(handle.fileno())
                os.replace(temporary, path)
            finally:
                temporary.unlink(missing_ok=True)

    def remove(self) -> None:
        """Remove the folder and its chunks (once the run's results are written)."""
        shutil.rmtree(self.folder, ignore_errors=True)
