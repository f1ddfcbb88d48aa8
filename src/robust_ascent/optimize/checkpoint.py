"""The optimiser's checkpoint, data only: ``checkpoint.json`` (the configuration as TOML,
the study, the mode and algorithm, the history, the generation reached, the state of the
algorithm's random generator) and ``checkpoint.npz`` (every evaluation the algorithm asked
for: the population in, X, and what the problem gave back, F, G and the violation), read
with allow_pickle=False: loading one runs no code.

pymoo's algorithm object is not rebuilt from fields: a resume re-creates it from the study
and seed, as the run did, and replays the stored generations (``ReplayedProblem``, ``replay``):
the algorithm draws the same numbers, asks for the same X (checked, bit for bit) and receives
the stored outputs instead of flying them; its random generator's state is then checked
against the stored one. A checkpoint.pkl of an earlier version (a pickle) is refused, never
loaded.
"""

from __future__ import annotations

import json
import math
import os
from collections import deque
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from robust_ascent.config import config_to_toml, parse_config
from robust_ascent.errors import ConfigError, RobustAscentError
from robust_ascent.guidance import law_of
from robust_ascent.interrupts import sigint_deferred
from robust_ascent.optimize.algorithms import ALGORITHMS, make_algorithm
from robust_ascent.optimize.problems import MODES, AscentProblem, DesignEvaluator
from robust_ascent.optimize.study import Study, study_bounds

CHECKPOINT = "checkpoint.json"
CHECKPOINT_ARRAYS = "checkpoint.npz"
OLD_CHECKPOINT = "checkpoint.pkl"
"""The pickled checkpoint of versions before 3: refused, never loaded."""
CHECKPOINT_VERSION = 3  # 3: data only (JSON + npz), resumed by replay
_STATE_KEYS = ("version", "mode", "algorithm_name", "config_toml", "study", "history",
               "elapsed_s", "polish", "generations", "n_iter", "calls", "trajectories",
               "random_state")
OUTPUT_KEYS = ("F", "G", "violation")
"""What AscentProblem._evaluate gives back, stored per evaluation."""


class CheckpointWriteError(RobustAscentError):
    """A checkpoint could not be written (a full disk, a read-only folder): the last one
    written is kept, and the run can go on from it once the cause is gone."""

    def __init__(self, path: Path, reason: str, kept_generation: int) -> None:
        self.path, self.reason, self.kept_generation = path, reason, kept_generation
        kept = (f"the checkpoint of generation {kept_generation} is kept in {path.parent}; "
                "free space, then resume the run from there" if kept_generation else
                "no checkpoint was kept (this was the first): free space, then start again")
        super().__init__(f"cannot write {path} ({reason}): {kept}")


class ReplayedProblem(AscentProblem):
    """An AscentProblem that records every evaluation (X in, outputs out) for the checkpoint
    and, on resume, answers the first ones from the stored record instead of flying: the
    algorithm, re-created from the seed, asks for the same X in the same order."""

    def __init__(self, evaluator: DesignEvaluator, decoder: Any,
                 replay: list[dict[str, np.ndarray]]) -> None:
        super().__init__(evaluator, decoder)
        self.calls: list[dict[str, np.ndarray]] = []
        self._replay = deque(replay)

    @property
    def replaying(self) -> bool:
        return bool(self._replay)

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        if self._replay:
            stored = self._replay.popleft()
            if not (stored["X"].shape == np.shape(x) and np.array_equal(stored["X"], x)):
                raise ReplayMismatchError(len(self.calls))
            for key in OUTPUT_KEYS:
                if key in stored:
                    out[key] = stored[key].copy()
        else:
            super()._evaluate(x, out, *args, **kwargs)
        self.calls.append({"X": np.array(x), **{k: np.array(out[k]) for k in OUTPUT_KEYS
                                                if out.get(k) is not None}})


class ReplayMismatchError(Exception):
    """The re-created algorithm asked for another X than the stored evaluation's."""


def replay(algo: Any, problem: ReplayedProblem, state: dict[str, Any], folder: Path) -> None:
    """Bring a re-created algorithm to the stored generation by replaying the stored
    evaluations; check that it is then where the run was (its random generator's state)."""
    damaged = (f"resume folder {folder}: {CHECKPOINT} cannot be replayed to generation "
               f"{state['generations']} here (made by robust-ascent {state.get('tool_version')} "
               f"with pymoo {state.get('pymoo_version')}, this is {versions()[0]} with pymoo "
               f"{versions()[1]}): start the run again")
    try:
        for _ in range(state["generations"]):
            if not algo.has_next():
                break
            algo.next()
    except ReplayMismatchError:
        raise ConfigError(damaged) from None
    if (problem.replaying or algo.n_iter != state["n_iter"]
            or random_state(algo) != state["random_state"]):
        raise ConfigError(damaged)
    problem.evaluator.trajectories = state["trajectories"]


def versions() -> tuple[str, str]:
    """(robust-ascent, pymoo) versions, recorded in a checkpoint."""

    def version(name: str) -> str:
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return "unknown"

    return version("robust-ascent"), version("pymoo")


def random_state(algo: Any) -> Any:
    """The algorithm's numpy Generator state as JSON data (pymoo seeds it in setup)."""
    return json.loads(json.dumps(algo.random_state.bit_generator.state))


def save_checkpoint(folder: Path, state: dict[str, Any], algo: Any,
                     problem: ReplayedProblem) -> None:
    """Write checkpoint.npz, then checkpoint.json, each atomically (a temporary file renamed
    into place): a crash at any moment leaves a JSON whose evaluations are all in the npz
    beside it (the npz may hold one generation more, which a resume does not use). A Ctrl-C
    waits until both are in place, so the generation reported is the one stored."""
    tool, pymoo = versions()
    data = {
        "version": CHECKPOINT_VERSION, "tool_version": tool, "pymoo_version": pymoo,
        "mode": state["mode"], "algorithm_name": state["algorithm_name"],
        "config_toml": config_to_toml(state["config"]),
        "study": state["study"].model_dump(mode="json"),
        "history": state["history"], "elapsed_s": state["elapsed_s"],
        "polish": state["polish"], "generations": len(state["history"]),
        "n_iter": int(algo.n_iter),
        "calls": len(problem.calls), "trajectories": int(problem.evaluator.trajectories),
        "random_state": random_state(algo),
    }
    arrays = {f"{key}_{i}": value for i, call in enumerate(problem.calls)
              for key, value in call.items()}
    with sigint_deferred():
        atomic_write(folder / CHECKPOINT_ARRAYS, lambda handle: np.savez(handle, **arrays),  # type: ignore[arg-type]
                len(state["history"]) - 1)
        atomic_write(folder / CHECKPOINT, lambda handle: handle.write(
            (json.dumps(data, indent=1) + "\n").encode()), len(state["history"]) - 1)


def atomic_write(path: Path, write: Callable[[Any], Any], kept_generation: int) -> None:
    partial = path.with_name(path.name + ".partial")
    try:
        with partial.open("wb") as handle:
            write(handle)
        os.replace(partial, path)
    except OSError as exc:
        raise CheckpointWriteError(path, exc.strerror or str(exc), kept_generation) from None
    finally:
        partial.unlink(missing_ok=True)


def load_checkpoint(folder: Path) -> tuple[dict[str, Any], list[dict[str, np.ndarray]]]:
    """The stored state (configuration and study validated as on the command line) and the
    stored evaluations to replay. Nothing here runs code from the folder."""
    path = folder / CHECKPOINT
    if not path.is_file() and (folder / OLD_CHECKPOINT).exists():
        raise ConfigError(old_checkpoint_message(folder))
    try:
        state = json.loads(path.read_text())
    except OSError as exc:
        raise ConfigError(f"resume folder {folder}: cannot read {path.name} ({exc.strerror})") \
            from None
    except ValueError:
        raise ConfigError(f"resume folder {folder}: {path.name} is not a usable checkpoint "
                          "(not JSON)") from None
    if not isinstance(state, dict) or any(k not in state for k in _STATE_KEYS):
        raise ConfigError(f"resume folder {folder}: {path.name} is not a checkpoint of this tool")
    if state["version"] != CHECKPOINT_VERSION:
        raise ConfigError(f"resume folder {folder}: checkpoint from another version of the tool")
    wrong = wrongly_typed(state)
    if wrong is None:
        try:
            state["config"] = parse_config(state["config_toml"], source=str(path))
        except (ConfigError, ValueError, TypeError):
            wrong = "config_toml"
    if wrong is None:
        try:
            state["study"] = Study.model_validate(state["study"], strict=False)
        except (ValidationError, ValueError, TypeError):
            wrong = "study"
    if wrong is None:
        try:
            make_algorithm(state["algorithm_name"], state["study"], state["mode"],
                           *study_bounds(state["study"], law_of(state["config"])))
        except ConfigError:
            wrong = "mode"  # e.g. a GA checkpoint said to be of a Pareto run
    if wrong:
        raise ConfigError(f"resume folder {folder}: {path.name} is damaged ({wrong} has the wrong "
                          "type): start the run again")
    return state, stored_calls(folder, state["calls"])


def stored_calls(folder: Path, count: int) -> list[dict[str, np.ndarray]]:
    """The first ``count`` evaluations of checkpoint.npz (plain arrays only)."""
    path = folder / CHECKPOINT_ARRAYS
    damaged = (f"resume folder {folder}: {path.name} is missing or damaged (it holds the "
               "evaluations to replay): start the run again")
    try:
        with np.load(path, allow_pickle=False) as data:
            calls = []
            for i in range(count):
                call = {key: np.array(data[f"{key}_{i}"]) for key in ("X", *OUTPUT_KEYS)
                        if f"{key}_{i}" in data.files}
                if "X" not in call or "F" not in call or any(
                        v.dtype.kind not in "biuf" for v in call.values()):
                    raise ConfigError(damaged)
                calls.append(call)
    except (OSError, ValueError, KeyError, EOFError):
        raise ConfigError(damaged) from None
    return calls


def old_checkpoint_message(folder: Path) -> str:
    """Why an old pickled checkpoint is not resumed, and what to do."""
    return (f"resume folder {folder}: {OLD_CHECKPOINT} comes from an older version of "
            "robust-ascent, whose checkpoints were pickles that could run code when loaded: "
            "it is not loaded; start the run again (in a new folder, or with --overwrite)")


def wrongly_typed(state: dict[str, Any]) -> str | None:
    """The first entry of a loaded checkpoint whose type is not what a run stores."""

    def count(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool) and v >= 0

    checks = {
        "mode": lambda v: v in MODES,
        "algorithm_name": lambda v: v in ALGORITHMS,
        "config_toml": lambda v: isinstance(v, str),
        "study": lambda v: isinstance(v, dict),
        "history": lambda v: isinstance(v, list) and all(history_row_ok(r) for r in v),
        "elapsed_s": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)
        and math.isfinite(v) and v >= 0,
        "polish": lambda v: isinstance(v, bool),
        "generations": lambda v: count(v) and v >= 1,
        "n_iter": count,
        "calls": count,
        "trajectories": count,
        "random_state": lambda v: isinstance(v, dict),
    }
    wrong = next((key for key, ok in checks.items() if not ok(state.get(key))), None)
    if wrong is None and state["generations"] != len(state["history"]):
        return "generations"
    return wrong


def history_row_ok(row: Any) -> bool:
    """A history row as _history_row writes it: every column, finite numbers."""
    if not isinstance(row, dict):
        return False
    numbers = ("generation", "evaluations", "best_objective", "best_violation",
               "trajectories_per_second")
    return (all(isinstance(row.get(k), (int, float)) and not isinstance(row.get(k), bool)
                and math.isfinite(row[k]) for k in numbers)
            and isinstance(row.get("feasible"), bool))
