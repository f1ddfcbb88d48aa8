"""Result folders, run files, checkpoints and first use: one test per defect a newcomer found.

Every test runs the real command (``main(argv)``) or the real library call; none mocks the
behaviour it checks.
"""

from __future__ import annotations

import csv
import errno
import json
import os
import signal
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import robust_ascent.optimize.checkpoint as checkpoint_module
from robust_ascent.cli import main
from robust_ascent.config import load_config
from robust_ascent.errors import ConfigError
from robust_ascent.optimize import Study, optimize
from robust_ascent.optimize.checkpoint import CHECKPOINT, CHECKPOINT_VERSION
from robust_ascent.optimize.study import Algorithm, Robust
from robust_ascent.optimize.template import study_template_text
from robust_ascent.report.output import LOCK, MANIFEST, STAGING_PREFIX

from conftest import one_error_line as _one_error_line

TINY_OPTIMIZE = ["optimize", "--generations", "2", "--population", "4", "--no-progress"]


# --- --out: refuse to mix runs, replace on --overwrite, say what was written --------------

def test_a_second_command_into_a_used_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "wrote 3 files to" in err and "history.csv" in err
    assert main(["montecarlo", "--samples", "20", "--no-progress", "--out", str(out)]) == 2
    _one_error_line(capsys, "already holds", "history.csv", "--overwrite")
    assert sorted(p.name for p in out.iterdir() if p.name != LOCK) == [
        MANIFEST, "history.csv", "history.png", "summary.json"]


def test_overwrite_replaces_the_earlier_runs_files_and_keeps_others(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--out", str(out)]) == 0
    (out / "my-notes.txt").write_text("mine")
    assert main(["montecarlo", "--samples", "20", "--no-progress", "--out", str(out),
                 "--overwrite"]) == 0
    names = {p.name for p in out.iterdir()}
    assert "history.csv" not in names and "summary.json" in names  # montecarlo's summary
    assert "my-notes.txt" in names  # not written by the tool: left alone
    manifest = json.loads((out / MANIFEST).read_text())
    assert "history.csv" not in manifest["files"] and "samples.npz" in manifest["files"]


def test_out_on_a_mount_point_works(tmp_path, capsys):
    mount = tmp_path / "mnt"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "none", str(mount)], capture_output=True)
    if done.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root): "
                    + done.stderr.decode(errors="replace").strip())
    try:
        assert main(["simulate", "--out", str(mount)]) == 0
        assert (mount / "history.csv").is_file()
        assert sorted(p.name for p in tmp_path.iterdir()) == ["mnt"]
    finally:
        unmounted = subprocess.run(["umount", str(mount)], capture_output=True)
        if unmounted.returncode != 0:
            subprocess.run(["umount", "-l", str(mount)], check=False)
    assert unmounted.returncode == 0, "a file in --out was left open (the mount is busy)"


def test_kill_9_while_writing_leaves_nothing_outside_out(tmp_path, capsys):
    out = tmp_path / "run"
    code = ("import os, sys; from robust_ascent.report.output import OutputFolder\n"
            f"folder = OutputFolder({str(out)!r}).__enter__()\n"
            "(folder / 'half.csv').write_text('1,2')\n"
            "os.kill(os.getpid(), 9)\n")
    killed = subprocess.run([sys.executable, "-c", code], capture_output=True)
    assert killed.returncode == -signal.SIGKILL
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # nothing beside --out
    assert all(p.name.startswith(STAGING_PREFIX) for p in out.iterdir())
    # the next run into the folder clears the dead run's staging and is not refused
    assert main(["simulate", "--out", str(out)]) == 0
    assert not [p for p in out.iterdir() if p.name.startswith(STAGING_PREFIX)]


def test_overwrite_never_removes_a_file_the_tool_did_not_write(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--out", str(out)]) == 0
    (out / "history.csv").write_text("edited by hand\n")  # no longer what the tool wrote
    assert main(["simulate", "--out", str(out), "--overwrite"]) == 0
    err = capsys.readouterr().err
    assert "kept as history.csv.before-overwrite" in err
    assert (out / "history.csv.before-overwrite").read_text() == "edited by hand\n"
    # a manifest cannot make the tool delete a file it lists but did not write
    (out / "thesis.tex").write_text("mine")
    manifest = json.loads((out / MANIFEST).read_text())
    manifest["files"]["thesis.tex"] = {"size": 1, "mtime_ns": 1}
    (out / MANIFEST).write_text(json.dumps(manifest))
    assert main(["montecarlo", "--samples", "20", "--no-progress", "--out", str(out),
                 "--overwrite"]) == 0
    assert (out / "thesis.tex").read_text() == "mine"
    assert not (out / "history.png").exists()  # the earlier run's, unchanged: removed


def test_a_run_that_finds_the_folder_taken_meanwhile_keeps_its_files_apart(tmp_path):
    from robust_ascent.report.output import OutputFolder

    out = tmp_path / "run"
    with pytest.raises(ConfigError, match="another run wrote"), OutputFolder(out) as scratch:
        (scratch / "mine.csv").write_text("1")
        (out / "theirs.csv").write_text("2")  # a concurrent run got there first
    unsaved = [p for p in out.iterdir() if p.name.startswith("unsaved-run-")]
    assert len(unsaved) == 1 and (unsaved[0] / "mine.csv").read_text() == "1"
    assert (out / "theirs.csv").read_text() == "2"


def test_staging_of_another_host_or_a_live_run_is_left_alone(tmp_path, capsys):
    from robust_ascent.report.output import _HOST

    out = tmp_path / "run"
    out.mkdir()
    other_host = out / f"{STAGING_PREFIX}otherhost-1-abc"
    live = out / f"{STAGING_PREFIX}{_HOST}-{os.getpid()}-abc"
    dead = out / f"{STAGING_PREFIX}{_HOST}-999999999-abc"
    for folder in (other_host, live, dead):
        folder.mkdir()
    assert main(["simulate", "--out", str(out)]) == 0
    assert other_host.is_dir() and live.is_dir() and not dead.exists()


def test_a_failed_run_leaves_no_folder_it_created(tmp_path, capsys):
    out = tmp_path / "new" / "deeper"
    assert main(["simulate", "--design", "1,2,3", "--out", str(out)]) == 2
    capsys.readouterr()
    assert not (tmp_path / "new").exists()


def test_config_check_of_a_fifo_or_a_device_does_not_block(tmp_path, capsys):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    for path in (str(fifo), "/dev/zero"):
        assert main(["config", "check", path]) == 2
        _one_error_line(capsys, "not a regular file")


def test_overwrite_without_out_is_refused(capsys):
    assert main(["simulate", "--overwrite"]) == 2
    _one_error_line(capsys, "--overwrite", "--out")


def test_the_repeat_command_of_a_run_written_to_the_current_folder(tmp_path):
    from robust_ascent.report.prose import repeat_command
    from robust_ascent.studies.reproduce import Reproduction

    rep = Reproduction.__new__(Reproduction)
    rep.command_line = ("ascent", "reproduce", "--out", ".")
    assert repeat_command(rep, ".").endswith("--from run.toml --out repeat")


@pytest.mark.parametrize("argv", [
    ["simulate", "--out", "/proc/no-such/out"],
    [*TINY_OPTIMIZE, "--out", "/proc/no-such/out"],
    ["simulate", "--out", "x" * 256],
    [*TINY_OPTIMIZE, "--resume", "y" * 256],
    ["config", "check", "z" * 256],
])
def test_unusable_paths_are_one_line(argv, capsys):
    assert main(argv) == 2
    _one_error_line(capsys)


# --- optimize: checkpoints, resume, output -----------------------------------------------

@pytest.fixture(scope="module")
def config():
    return load_config(None)


def _tiny_study(generations: int = 3) -> Study:
    return Study(algorithm=Algorithm(population=4, generations=generations),
                 robust=Robust(samples=3))


def test_ctrl_c_during_a_checkpoint_write_keeps_the_generation_it_reports(config, tmp_path,
                                                                          monkeypatch):
    real_atomic = checkpoint_module.atomic_write
    calls = []

    def atomic_hit_by_ctrl_c(path, write, kept):
        calls.append(path.name)
        if len(calls) == 3:  # Ctrl-C arrives while generation 2's arrays are being written
            os.kill(os.getpid(), signal.SIGINT)
        real_atomic(path, write, kept)

    monkeypatch.setattr(checkpoint_module, "atomic_write", atomic_hit_by_ctrl_c)
    result = optimize(config, _tiny_study(), "deterministic", "ga", out=tmp_path)
    assert result.interrupted and len(result.history) == 2
    stored = json.loads((tmp_path / CHECKPOINT).read_text())
    assert len(stored["history"]) == 2 and stored["generations"] == 2
    assert not list(tmp_path.glob("*.partial"))


@pytest.mark.parametrize(("key", "value"), [
    ("history", "not a list"), ("elapsed_s", "soon"), ("polish", 3), ("mode", "fast"),
    ("algorithm_name", {"not": "pymoo"}), ("history", [{}]),
    ("history", [{"generation": 1, "evaluations": 4, "best_objective": -1.0,
                  "best_violation": "x", "feasible": False, "trajectories_per_second": 1.0}]),
    ("mode", "pareto"),  # a GA checkpoint of a deterministic run
    ("config_toml", "[vehicle]\nnot = 'a vehicle'\n"), ("study", {"seed": "one"}),
    ("generations", 7),
])
def test_a_checkpoint_with_wrong_types_is_one_line(config, tmp_path, capsys, key, value):
    optimize(config, _tiny_study(1), "deterministic", "ga", out=tmp_path)
    state = json.loads((tmp_path / CHECKPOINT).read_text())
    assert state["version"] == CHECKPOINT_VERSION
    state[key] = value
    (tmp_path / CHECKPOINT).write_text(json.dumps(state))
    assert main(["optimize", "--resume", str(tmp_path), "--no-progress"]) == 2
    _one_error_line(capsys, "damaged", key)


def test_a_checkpoint_that_does_not_replay_is_one_line(config, tmp_path, capsys):
    """Stored evaluations that are not the ones the seed's algorithm asks for (another
    version's, or edited): refused, not resumed into a different run."""
    optimize(config, _tiny_study(3), "deterministic", "ga", out=tmp_path, stop_after=2)
    with np.load(tmp_path / "checkpoint.npz") as data:
        arrays = {k: data[k] for k in data.files}
    arrays["X_1"] = ~arrays["X_1"]
    np.savez(tmp_path / "checkpoint.npz", **arrays)
    assert main(["optimize", "--resume", str(tmp_path), "--no-progress"]) == 2
    _one_error_line(capsys, "cannot be replayed to generation 2", "start the run again")
    (tmp_path / "checkpoint.npz").write_bytes(b"not an npz")
    assert main(["optimize", "--resume", str(tmp_path), "--no-progress"]) == 2
    _one_error_line(capsys, "checkpoint.npz is missing or damaged")


def test_a_full_disk_during_optimize_names_the_file_and_the_way_on(config, tmp_path,
                                                                   monkeypatch, capsys):
    """ENOSPC simulated at generation 3's checkpoint: generation 2's is kept and resumes to
    the uninterrupted result; at the results, the checkpoint is kept and resume writes them."""
    real_atomic = checkpoint_module.atomic_write
    calls = []

    def full_disk(path, write, kept):
        calls.append(1)
        if len(calls) == 5:  # generation 3's npz
            def failing(handle):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            write = failing
        real_atomic(path, write, kept)

    monkeypatch.setattr(checkpoint_module, "atomic_write", full_disk)
    out = tmp_path / "run"
    argv = [*TINY_OPTIMIZE[:2], "4", *TINY_OPTIMIZE[3:], "--out", str(out), "--json"]
    assert main(argv) == 2
    _one_error_line(capsys, f"cannot write {out / 'checkpoint.npz'} (No space left on device)",
                    "the checkpoint of generation 2 is kept",
                    f"free space, then: ascent optimize --resume {out}")
    assert json.loads((out / CHECKPOINT).read_text())["generations"] == 2
    assert not list(out.glob("*.partial"))
    monkeypatch.setattr(checkpoint_module, "atomic_write", real_atomic)
    assert main(["optimize", "--resume", str(out), "--no-progress", "--json"]) == 0
    resumed = json.loads(capsys.readouterr().out)
    assert main([*argv[:-3], "--json"]) == 0
    whole = json.loads(capsys.readouterr().out)
    assert resumed["best"] == whole["best"]

    real_write_text = Path.write_text

    def results_full(self, text, *args, **kwargs):
        if self.name == "convergence.csv.partial":  # a write error names no file
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write_text(self, text, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", results_full)
    assert main(["optimize", "--resume", str(out), "--no-progress"]) == 2
    _one_error_line(capsys, "cannot write convergence.csv (No space left on device)",
                    "the checkpoint of generation 4 is kept there",
                    f"ascent optimize --resume {out}")
    assert not list(out.glob("*.partial"))
    monkeypatch.setattr(Path, "write_text", real_write_text)
    assert main(["optimize", "--resume", str(out), "--no-progress"]) == 0
    assert (out / "convergence.csv").is_file()


def test_resume_of_a_finished_run_says_so(tmp_path, capsys):
    assert main([*TINY_OPTIMIZE, "--out", str(tmp_path / "run")]) == 0
    capsys.readouterr()
    assert main(["optimize", "--resume", str(tmp_path / "run"), "--no-progress"]) == 0
    assert "had already finished" in capsys.readouterr().err


def test_without_out_the_user_is_told_nothing_was_saved(tmp_path, capsys):
    assert main(TINY_OPTIMIZE) == 0
    assert "nothing was saved: give --out DIR" in capsys.readouterr().err
    assert main([*TINY_OPTIMIZE, "--out", str(tmp_path / "run")]) == 0
    err = capsys.readouterr().err
    assert "wrote" in err and "nothing was saved" not in err  # it was, and said so


def test_penalty_history_reports_true_feasibility(tmp_path, capsys):
    # the paper's law cannot reach the target on this model: every design is infeasible,
    # and under penalty handling (pymoo sees no constraints) the history must still say so
    out = tmp_path / "run"
    assert main([*TINY_OPTIMIZE, "--constraints", "penalty", "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["best"]["feasible"] is False and result["best"]["violation"] > 0
    rows = list(csv.DictReader((out / "convergence.csv").open()))
    assert rows and all(r["feasible"] == "False" and float(r["best_violation"]) > 0
                        for r in rows)


def test_pareto_front_csv_has_violation_and_the_starred_design(tmp_path, capsys):
    out = tmp_path / "front"
    assert main(["optimize", "--mode", "pareto", "--generations", "2", "--population", "6",
                 "--samples", "3", "--no-progress", "--constraints", "penalty",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Pareto front:" in printed and "*" in printed
    rows = list(csv.DictReader((out / "front.csv").open()))
    assert {"violation", "feasible", "weighted_sum_best"} <= set(rows[0])
    assert sum(r["weighted_sum_best"] == "True" for r in rows) == 1


def test_objective_is_printed_with_what_it_is(capsys):
    """The objective reads as what it is, a positive mass (the optimiser minimises -m_f)."""
    assert main(TINY_OPTIMIZE) == 0
    out = capsys.readouterr().out
    assert "objective: final mass (t), maximised" in out and "-157.5" not in out


# --- reproduce --from: as strict as a config file ----------------------------------------

def _run_file(tmp_path, **reproduce) -> str:
    from robust_ascent.studies.reproduce import Settings, run_file_text

    text = run_file_text(load_config(None), Study(), Settings(samples=20, seed=0))
    data = tomllib.loads(text)
    data["reproduce"].update(reproduce)
    import tomli_w

    path = tmp_path / "run.toml"
    path.write_text(tomli_w.dumps(data))
    return str(path)


@pytest.mark.parametrize(("edit", "needle"), [
    ({"samples": float("inf")}, "inf"),
    ({"quick": "no"}, "quick"),
    ({"samples": 20.9}, "samples"),
    ({"samples": "100"}, "samples"),
    ({"seed": -1}, "seed"),
    ({"samples": 10**12}, "samples"),
])
def test_run_file_values_are_validated(tmp_path, capsys, edit, needle):
    assert main(["reproduce", "--from", _run_file(tmp_path, **edit), "--out",
                 str(tmp_path / "out"), "--no-progress"]) == 2
    _one_error_line(capsys, needle)


def test_run_file_config_values_are_strict(tmp_path, capsys):
    path = _run_file(tmp_path)
    file = tmp_path / "run.toml"
    text = file.read_text().replace("engine_count = 7", 'engine_count = "7"')
    assert 'engine_count = "7"' in text
    file.write_text(text)
    assert main(["reproduce", "--from", path, "--out", str(tmp_path / "o")]) == 2
    _one_error_line(capsys, "engine_count")


@pytest.mark.parametrize("flag", [["--samples", "50"], ["--seed", "3"], ["--quick"]])
def test_flags_given_with_from_are_refused_not_ignored(tmp_path, capsys, flag):
    assert main(["reproduce", "--from", _run_file(tmp_path), *flag, "--out",
                 str(tmp_path / "o")]) == 2
    _one_error_line(capsys, flag[0], "drop")


def test_quick_with_samples_runs_and_records_those_samples(tmp_path, capsys, monkeypatch):
    import robust_ascent.cli.reproduce as command
    import robust_ascent.studies.reproduce as reproduce

    seen = []

    def capture(config, study, settings, **kwargs):
        seen.append(settings)
        raise ConfigError("stopped by the test after reading the settings")

    monkeypatch.setattr(command, "run_reproduction", capture)  # where the command calls it
    assert main(["reproduce", "--quick", "--samples", "500", "--out",
                 str(tmp_path / "o")]) == 2
    capsys.readouterr()
    assert seen[0].samples == 500 and seen[0].quick
    assert main(["reproduce", "--quick", "--out", str(tmp_path / "o")]) == 2
    capsys.readouterr()
    assert seen[1].samples == reproduce.QUICK_MC_SAMPLES


# --- first use -----------------------------------------------------------------------------

def test_study_show_loads_back_to_the_defaults(tmp_path, capsys):
    assert main(["study", "show"]) == 0
    text = capsys.readouterr().out
    assert Study.model_validate(tomllib.loads(text)) == Study()
    path = tmp_path / "study.toml"
    path.write_text(text)
    for argv in (["study", "check", str(path)], ["config", "check", str(path)]):
        assert main(argv) == 0
        assert "valid study file" in capsys.readouterr().out
    assert study_template_text() == text


def test_study_check_names_a_bad_field_and_a_config_given_as_study(tmp_path, capsys):
    path = tmp_path / "study.toml"
    path.write_text("[algorithm]\npopulation = 2\n")
    assert main(["study", "check", str(path)]) == 2
    _one_error_line(capsys, "algorithm.population")
    assert main(["config", "show"]) == 0
    path.write_text(capsys.readouterr().out)
    assert main(["study", "check", str(path)]) == 2
    _one_error_line(capsys, "belongs in a configuration file")


def test_a_config_may_give_only_what_it_changes_over_a_packaged_base(tmp_path, capsys):
    partial = tmp_path / "partial.toml"
    partial.write_text('base = "paper-slv"\n[mission.target]\naltitude_m = 250000.0\n')
    full = tmp_path / "full.toml"
    from robust_ascent.config import default_config_text

    full.write_text(default_config_text().replace("altitude_m = 200000.0",
                                                  "altitude_m = 250000.0", 1))
    assert "altitude_m = 250000.0" in full.read_text()
    assert load_config(partial) == load_config(full)
    partial.write_text('[mission.target]\naltitude_m = 250000.0\n')
    assert main(["config", "check", str(partial)]) == 2
    _one_error_line(capsys, "vehicle: required", 'base = "paper-slv"')
    partial.write_text('base = "saturn-v"\n')
    assert main(["config", "check", str(partial)]) == 2
    _one_error_line(capsys, "base: give a packaged vehicle")


@pytest.mark.parametrize(("changes", "expected"), [
    ('[mission.target.orbit]\nperigee_altitude_m = 200e3\napogee_altitude_m = 300e3\n',
     lambda c: c.mission.target.orbit.apogee_altitude_m == 300e3),
    ('[mission.target.orbit]\nperigee_altitude_m = 200e3\napogee_altitude_m = 200e3\n'
     'inclination_deg = 40.0\n', lambda c: c.mission.target.orbit.inclination_deg == 40.0),
])
def test_a_partial_config_can_change_the_kind_of_target(tmp_path, changes, expected):
    partial = tmp_path / "partial.toml"
    partial.write_text('base = "paper-slv"\n' + changes)
    assert expected(load_config(partial))
    partial.write_text('base = "delta-iii"\n[mission.target]\naltitude_m = 250e3\n'
                       "speed_mps = 7700.0\nflight_path_angle_deg = 0.0\n")
    assert load_config(partial).mission.target.orbit is None


def test_study_files_point_to_the_study_template(tmp_path, capsys):
    path = tmp_path / "study.toml"
    path.write_text("[robst]\nsamples = 3\n")
    assert main(["study", "check", str(path)]) == 2
    _one_error_line(capsys, "ascent study show")
    path.write_text("seed = 1\n[robst]\nsamples = 3\n")
    assert main(["config", "check", str(path)]) == 2  # judged as the study file it is
    _one_error_line(capsys, "robst", "ascent study show")


def test_unknown_arguments_name_the_subcommands_help(capsys):
    assert main(["simulate", "--bogus"]) == 2
    _one_error_line(capsys, "--bogus", "ascent simulate --help")


def test_every_subcommand_help_has_a_description(capsys):
    for command in ("config", "study", "simulate", "montecarlo", "sensitivity", "optimize",
                    "reproduce"):
        assert main([command, "--help"]) == 0
        lines = capsys.readouterr().out.splitlines()
        body = [line for line in lines[1:] if line and not line.startswith(" ")]
        assert body and not body[0].startswith(("positional", "options")), command
