"""Monte Carlo runs that keep their finished chunks: killed, interrupted or out of disk space,
they go on with --resume DIR and end with the files of an uninterrupted run, byte for byte."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import robust_ascent
from robust_ascent.cli import main
from robust_ascent.errors import ConfigError
from robust_ascent.report import output
from robust_ascent.report.output import PARTIAL, save_npz
from robust_ascent.studies import chunks, montecarlo
from robust_ascent.studies.chunks import RUN_FILE
from robust_ascent.studies.montecarlo import run_montecarlo

from conftest import one_error_line as _one_error_line

SOURCE = str(Path(robust_ascent.__file__).parents[1])
CHUNKS = 16
RUN = ["montecarlo", "--samples", str(CHUNKS * 800), "--chunk", "800", "--seed", "5",
       "--workers", "1", "--no-progress", "--json"]
"""16 chunks: large enough that waiting for half of them is easy to see, small enough to fly
in seconds."""


def _chunk_files(out: Path) -> list[Path]:
    return sorted((out / PARTIAL).glob("chunk-*.npz"))


def _start(out: Path) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": SOURCE + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.Popen([sys.executable, "-m", "robust_ascent", *RUN, "--out", str(out)],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _wait_for_chunks(process: subprocess.Popen[bytes], out: Path, count: int) -> None:
    """Poll (no fixed sleep) until ``count`` chunk files exist; fail if the run ends first."""
    while len(_chunk_files(out)) < count:
        assert process.poll() is None, process.stderr.read() if process.stderr else ""
        time.sleep(0.005)


@pytest.fixture(scope="module")
def whole(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The uninterrupted run."""
    out = tmp_path_factory.mktemp("whole") / "run"
    assert main([*RUN, "--out", str(out)]) == 0
    assert not (out / PARTIAL).exists()
    return out


def _same_results(a: Path, b: Path) -> None:
    assert (a / "samples.npz").read_bytes() == (b / "samples.npz").read_bytes()
    timing = ("wall_time_s", "executor", "workers")
    sa, sb = (json.loads((f / "summary.json").read_text()) for f in (a, b))
    assert {k: v for k, v in sa.items() if k not in timing} == {
        k: v for k, v in sb.items() if k not in timing}


def test_a_killed_run_resumes_to_the_same_bytes(whole, tmp_path, monkeypatch, capsys):
    out = tmp_path / "killed"
    process = _start(out)
    _wait_for_chunks(process, out, CHUNKS // 2)
    process.kill()  # SIGKILL: no handler runs, nothing is tidied
    process.wait()
    # a kill that came late would leave more: keep the first half, as a kill at 50 % does
    for late in _chunk_files(out)[CHUNKS // 2:]:
        late.unlink()
    flown = []
    real = montecarlo.fly_samples

    def counting(config, design, factors, *args, **kwargs):
        flown.append(len(factors))
        return real(config, design, factors, *args, **kwargs)

    monkeypatch.setattr(montecarlo, "fly_samples", counting)
    capsys.readouterr()
    assert main(["montecarlo", "--resume", str(out), "--workers", "1", "--no-progress",
                 "--json"]) == 0
    assert flown == [800] * (CHUNKS // 2)  # only the missing chunks flew
    assert not (out / PARTIAL).exists()
    _same_results(whole, out)


def test_ctrl_c_keeps_the_finished_chunks_and_says_how_to_go_on(whole, tmp_path):
    out = tmp_path / "stopped"
    process = _start(out)
    _wait_for_chunks(process, out, 2)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate()
    assert process.returncode == 130, err
    message = err.decode().strip().splitlines()
    assert len(message) == 1 and "finished chunks kept in" in message[0], err
    assert f"ascent montecarlo --resume {out}" in message[0]
    assert (out / PARTIAL / RUN_FILE).is_file() and len(_chunk_files(out)) >= 2
    assert not list((out / PARTIAL).glob(".chunk-*"))  # no half-written chunk
    assert main(["montecarlo", "--resume", str(out), "--executor", "processes", "--workers",
                 "2", "--no-progress", "--json"]) == 0
    _same_results(whole, out)


def test_a_full_disk_loses_one_chunk_at_most_and_names_the_file(whole, tmp_path,
                                                                 monkeypatch, capsys):
    """ENOSPC simulated in-process: the writer of the fourth chunk fails as a full disk
    fails (a real tmpfs run is described in docs/model.md)."""
    out = tmp_path / "full"
    real = np.savez
    calls = []

    def full_disk(handle, **arrays):
        calls.append(1)
        if len(calls) == 4:
            handle.write(b"PK partial")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(handle, **arrays)

    monkeypatch.setattr(chunks.np, "savez", full_disk)
    capsys.readouterr()
    assert main([*RUN, "--out", str(out)]) == 2
    line = _one_error_line(capsys, "No space left on device", "chunk-000002400.npz",
                           "2400 samples finished before it are kept in",
                           f"free space, then continue with: ascent montecarlo --resume {out}")
    assert str(out / PARTIAL) in line
    assert [p.name for p in _chunk_files(out)] == [
        f"chunk-{a:09d}.npz" for a in (0, 800, 1600)]
    assert not list((out / PARTIAL).glob(".chunk-*"))
    monkeypatch.setattr(chunks.np, "savez", real)
    assert main(["montecarlo", "--resume", str(out), "--no-progress", "--json"]) == 0
    _same_results(whole, out)


def test_a_full_disk_at_the_results_keeps_every_chunk(whole, tmp_path, monkeypatch, capsys):
    out = tmp_path / "full-at-end"
    class FullDisk:  # the zipfile module as report.output sees it, on a full disk
        ZIP_DEFLATED, ZIP_STORED, ZipInfo = zipfile.ZIP_DEFLATED, zipfile.ZIP_STORED, None

        @staticmethod
        def ZipFile(*args, **kwargs):  # noqa: N802 - the name it stands in for
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(output, "zipfile", FullDisk)
    capsys.readouterr()
    assert main([*RUN, "--out", str(out)]) == 2
    _one_error_line(capsys, "cannot write samples.npz (No space left on device)",
                    "no result was written", f"kept in {out / PARTIAL}",
                    f"ascent montecarlo --resume {out}")
    assert len(_chunk_files(out)) == CHUNKS
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".ascent-out")) == [
        PARTIAL]
    monkeypatch.setattr(output, "zipfile", zipfile)
    flown = []
    monkeypatch.setattr(montecarlo, "fly_samples", lambda *a, **k: flown.append(1))
    assert main(["montecarlo", "--resume", str(out), "--no-progress", "--json"]) == 0
    assert flown == []
    _same_results(whole, out)


def test_resume_on_every_executor_gives_the_uninterrupted_numbers(config, tmp_path):
    """A run stopped after 3 of 6 chunks goes on on threads, processes or Dask: the same
    arrays as a run never stopped."""
    settings = {"samples": 300, "chunk_size": 50, "seed": 11, "sampler": "sobol"}
    reference = run_montecarlo(config, **settings)

    def stop_at_half(done: int, total: int) -> None:
        if done >= 150:
            raise KeyboardInterrupt

    for executor in ("threads", "processes", "dask"):
        keep = tmp_path / executor
        with pytest.raises(KeyboardInterrupt):
            run_montecarlo(config, keep=keep, progress=stop_at_half, **settings)
        assert len(list(keep.glob("chunk-*.npz"))) == 3
        resumed = run_montecarlo(config, keep=keep, executor=executor, workers=2, **settings)
        assert resumed.executor == executor
        for key in ("altitude_m", "speed_mps", "mass_kg", "time_s", "status_code"):
            assert np.array_equal(getattr(resumed.result, key), getattr(reference.result, key))
        assert np.array_equal(resumed.propellant_left_kg, reference.propellant_left_kg)
        assert resumed.summary["altitude_m"] == reference.summary["altitude_m"]


def test_a_folder_of_another_run_is_refused(config, tmp_path, capsys):
    keep = tmp_path / "keep"
    run_montecarlo(config, samples=20, chunk_size=10, seed=1, keep=keep)
    with pytest.raises(ConfigError, match=r"holds the chunks of another run \(seed 1 there, "
                       r"2 in this one\)"):
        run_montecarlo(config, samples=20, chunk_size=10, seed=2, keep=keep)
    out = tmp_path / "out"
    (out / PARTIAL).mkdir(parents=True)
    (keep / RUN_FILE).replace(out / PARTIAL / RUN_FILE)
    assert main(["montecarlo", "--samples", "20", "--out", str(out), "--no-progress"]) == 2
    _one_error_line(capsys, "holds an unfinished Monte Carlo", f"--resume {out}",
                    "--overwrite")
    assert main(["montecarlo", "--resume", str(out), "--seed", "3", "--no-progress"]) == 2
    _one_error_line(capsys, "drop --seed")
    assert main(["montecarlo", "--resume", str(tmp_path / "none"), "--no-progress"]) == 2
    _one_error_line(capsys, "no unfinished Monte Carlo there")
    (out / PARTIAL / RUN_FILE).write_text("{not json")
    assert main(["montecarlo", "--resume", str(out), "--no-progress"]) == 2
    _one_error_line(capsys, "damaged")


def test_samples_say_whether_the_target_was_reached(whole, config):
    from robust_ascent.config.models import Tolerances

    with np.load(whole / "samples.npz", allow_pickle=False) as data:
        reached = data["reached"]
        assert reached.dtype == bool and np.array_equal(reached, data["success"])
        misses = np.column_stack([data["miss_altitude_m"], data["miss_speed_mps"],
                                  data["miss_flight_path_angle_deg"]])
        tolerance = np.array([float(data[f"tolerance_{k}"]) for k in
                              ("altitude_m", "speed_mps", "flight_path_angle_deg")])
        ok = data["status"] == "ok"
        target = config.target
        frame = str(data["velocity_frame"])
        speed = data["inertial_speed_mps" if frame == "inertial" else "relative_speed_mps"]
        assert np.array_equal(misses[:, 1], speed - target.speed_mps)
        assert np.array_equal(misses[:, 0], data["altitude_m"] - target.altitude_m)
    tol = Tolerances()
    assert tolerance.tolist() == [tol.altitude_m, tol.speed_mps, tol.flight_path_angle_deg]
    assert np.array_equal(reached, ok & np.all(np.abs(misses) <= tolerance, axis=1))
    mc = run_montecarlo(config, samples=30, seed=2)
    assert mc.reached is not None and mc.misses is not None and mc.misses.shape == (30, 3)
    assert np.array_equal(mc.reached, mc.result.reached(config.target, mc.tolerances))


def test_npz_bytes_do_not_depend_on_the_clock(tmp_path, monkeypatch):
    """Measured: numpy's own npz carries no clock here either (zipfile stamps a member opened
    by name 1980-01-01); save_npz pins that, byte for byte numpy's output."""
    arrays = {"a": np.arange(5.0), "b": np.array(["x", "yz"]), "c": np.array(True)}
    now = [1.0e9]

    def ticking() -> float:
        now[0] += 10.0  # every reading 10 s later than the last
        return now[0]

    monkeypatch.setattr(output.zipfile.time, "time", ticking)
    save_npz(tmp_path / "one.npz", arrays)
    save_npz(tmp_path / "two.npz", arrays)
    np.savez_compressed(tmp_path / "numpy.npz", **arrays)
    assert (tmp_path / "one.npz").read_bytes() == (tmp_path / "two.npz").read_bytes()
    assert (tmp_path / "one.npz").read_bytes() == (tmp_path / "numpy.npz").read_bytes()
    with np.load(tmp_path / "one.npz", allow_pickle=False) as data:
        assert data.files == ["a", "b", "c"] and np.array_equal(data["b"], arrays["b"])


def test_a_real_full_file_system_keeps_the_chunks_and_resumes(whole, tmp_path, capsys):
    """A 256 KiB tmpfs (root only; skipped elsewhere): the run stops at the first chunk that
    does not fit, names it, keeps the ones before; grown to 64 MiB, --resume ends it."""
    mount = tmp_path / "small"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "none", str(mount)],
                          capture_output=True)
    if done.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root): "
                    + done.stderr.decode(errors="replace").strip())
    try:
        out = mount / "run"
        capsys.readouterr()
        assert main([*RUN, "--out", str(out)]) == 2
        line = _one_error_line(capsys, "No space left on device", "finished before it are "
                               "kept in", f"ascent montecarlo --resume {out}")
        kept = _chunk_files(out)
        assert 0 < len(kept) < CHUNKS and f"chunk-{len(kept) * 800:09d}.npz" in line
        assert not list((out / PARTIAL).glob(".chunk-*"))
        subprocess.run(["mount", "-o", "remount,size=64m", str(mount)], check=True)
        assert main(["montecarlo", "--resume", str(out), "--no-progress", "--json"]) == 0
        _same_results(whole, out)
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)
