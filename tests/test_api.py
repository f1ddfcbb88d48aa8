"""The Python API (robust_ascent.api): the commands' numbers, files and errors, from Python.

The API and the command line run the same studies: for the same seed a Monte Carlo's
samples.npz is the same bytes (issue must-show 4), here with the API on two worker
processes and the command on threads, since a seed's samples are independent of the
executor.
"""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from fuzz_support import run_cli
from robust_ascent import api
from robust_ascent.api.progress import Reporter
from robust_ascent.errors import ArgumentError, ConfigError, DesignError

SAMPLES = 120
SEED = 5


@pytest.fixture(scope="module")
def mc_run():
    return api.montecarlo("paper-slv", samples=SAMPLES, seed=SEED, progress=False)


def _command(argv, capsys):
    """``ascent ARGV`` in this process (no time limit: a first run may compile the kernels);
    its exit status and stderr."""
    from robust_ascent.cli import main

    code = main(argv)
    return code, capsys.readouterr().err


def test_api_montecarlo_writes_the_commands_samples_byte_for_byte(tmp_path, capsys):
    code, err = _command(["montecarlo", "--samples", str(SAMPLES), "--seed", str(SEED),
                          "--out", str(tmp_path / "cli"), "--no-progress", "--json"], capsys)
    assert code == 0, err
    run = api.montecarlo(samples=SAMPLES, seed=SEED, executor="processes", workers=2,
                         chunk_size=50, progress=False)
    written = run.save(tmp_path / "api")
    assert "samples.npz" in written
    for name in ("samples.npz", "summary.csv", "reliability.csv"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), \
            name
    assert sorted(p.name for p in (tmp_path / "api").iterdir()) == sorted(
        p.name for p in (tmp_path / "cli").iterdir())


def test_montecarlo_run_frame_plot_and_summary(mc_run):
    frame = mc_run.to_dataframe()
    assert frame.shape[0] == SAMPLES
    for column in ("factor_aerodynamic_coefficients", "altitude_m", "mass_kg", "status",
                   "reached", "miss_altitude_m", "loads_max_dynamic_pressure_pa"):
        assert column in frame.columns
    with np.load(_saved_npz(mc_run)) as npz:
        assert np.array_equal(frame["altitude_m"].to_numpy(), npz["altitude_m"])
    assert mc_run.success_probability == mc_run.summary["success"]["fraction"]
    fig = mc_run.plot("altitude_histogram")
    assert fig.axes and fig.axes[0].patches  # bars drawn
    import matplotlib.pyplot as plt

    assert not plt.get_fignums()  # returned closed to pyplot: a notebook shows it once
    with pytest.raises(ArgumentError, match="kind 'nope'"):
        mc_run.plot("nope")


def _saved_npz(run, cache={}):  # noqa: B006 - one save per run for the module
    import tempfile
    from pathlib import Path

    key = id(run)
    if key not in cache:
        folder = Path(tempfile.mkdtemp()) / "out"
        run.save(folder)
        cache[key] = folder / "samples.npz"
    return cache[key]


def test_save_refuses_a_folder_with_results_unless_overwrite(mc_run, tmp_path):
    mc_run.save(tmp_path / "out")
    with pytest.raises(ConfigError, match="pass overwrite=True"):
        mc_run.save(tmp_path / "out")
    assert "samples.npz" in mc_run.save(tmp_path / "out", overwrite=True)


def test_parquet_samples_read_back_as_the_frame(mc_run, tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    written = mc_run.save(tmp_path / "pq", samples_format="parquet")
    assert "samples.parquet" in written and "samples.npz" not in written
    back = pd.read_parquet(tmp_path / "pq" / "samples.parquet")
    pd.testing.assert_frame_equal(back, mc_run.to_dataframe())


def test_errors_name_arguments_and_the_command_names_flags():
    with pytest.raises(ArgumentError) as caught:
        api.montecarlo(samples=1, progress=False)
    assert str(caught.value).startswith("samples 1: must be within 2-")
    assert "--" not in str(caught.value)
    cli = run_cli(["montecarlo", "--samples", "1", "--no-progress"])
    assert cli.code == 2 and cli.err.startswith("error: --samples 1: must be within 2-")
    with pytest.raises(ArgumentError, match=r"^stop_ci_width_m needs sampler mc or sobol"):
        api.montecarlo(samples=10, sampler="lhs", stop_ci_width_m=5.0, progress=False)
    cli = run_cli(["montecarlo", "--samples", "10", "--sampler", "lhs", "--stop-ci-width",
                   "5", "--no-progress"])
    assert "error: --stop-ci-width needs --sampler mc or sobol" in cli.err
    with pytest.raises(ArgumentError, match=r"^chunk_size 0"):
        api.montecarlo(samples=10, chunk_size=0, progress=False)


def test_designs_by_name_or_in_order_and_bad_ones_named():
    by_order = api.montecarlo(design=(150.0, 360.0, 26.0), samples=4, progress=False)
    by_name = api.montecarlo(design={"t1_s": 150.0, "tf_s": 360.0, "theta1_deg": 26.0},
                             samples=4, progress=False)
    assert np.array_equal(by_order.result.result.altitude_m, by_name.result.result.altitude_m)
    with pytest.raises(DesignError, match="takes t1_s, tf_s, theta1_deg"):
        api.montecarlo(design={"t1": 150.0}, samples=4, progress=False)
    with pytest.raises(DesignError, match="takes 3 numbers"):
        api.montecarlo(design=[150.0], samples=4, progress=False)
    with pytest.raises(ArgumentError, match=r"^law 'nope'"):
        api.montecarlo(law="nope", samples=4, progress=False)


def test_simulate_takes_a_vehicle_name_and_flies_its_basic_design(tmp_path, capsys):
    run = api.simulate("delta-iii", history=True)
    assert run.status == ["ok"] and run.size == 1  # the result's arrays read through
    assert run.summary["status"] == "ok" and run.summary["law"] == run.result.law.name
    assert len(run.to_dataframe()) == 1
    assert run.plot().axes
    assert sorted(run.save(tmp_path / "flight")) == ["history.csv", "history.png",
                                                       "summary.json"]
    code, err = _command(["simulate", "--vehicle", "delta-iii", "--out", str(tmp_path / "cli")],
                         capsys)
    assert code == 0, err
    assert (tmp_path / "cli" / "history.csv").read_bytes() == (
        tmp_path / "flight" / "history.csv").read_bytes()
    by_name = api.simulate("paper-slv", {"t1_s": 150.0, "tf_s": 360.0, "theta1_deg": 26.0})
    rows = api.simulate("paper-slv", [[150.0, 360.0, 26.0], [153.54, 365.49, 25.34]])
    assert by_name.altitude_m[0] == rows.altitude_m[0] and rows.size == 2
    assert isinstance(rows.summary, list) and len(rows.summary) == 2
    with pytest.raises(ArgumentError, match=r"^history False"):
        by_name.plot()
    with pytest.raises(ArgumentError, match=r"^law 'bogus'"):
        api.simulate(law="bogus")


def test_the_frame_holds_samples_only_and_bad_tolerances_are_one_line():
    run = api.montecarlo(samples=3, progress=False)
    columns = set(run.to_dataframe().columns)
    assert not columns & {"factor_labels", "design", "design_names", "law", "seed"}
    with pytest.raises(ConfigError) as caught:
        api.montecarlo(samples=3, tolerances={"bogus": 1.0}, progress=False)
    assert str(caught.value).startswith("tolerances: bogus") and "\n" not in str(caught.value)


def test_errors_pickle_and_show_as_one_line_in_ipython():
    import pickle

    error = ArgumentError("stop_ci_width_m", "needs {sampler} mc", ("sampler",))
    again = pickle.loads(pickle.dumps(error))
    assert str(again) == str(error) == "stop_ci_width_m needs sampler mc"
    assert again.worded(str.upper) == "STOP_CI_WIDTH_M needs SAMPLER mc"
    assert error._render_traceback_() == ["ArgumentError: stop_ci_width_m needs sampler mc"]


def test_sensitivity_frame_and_figure():
    run = api.sensitivity(samples=8, seed=2, progress=False)
    frame = run.to_dataframe()
    assert set(frame.columns) == {"output", "parameter", "S1", "S1_conf", "ST", "ST_conf"}
    assert len(frame) == len(run.result.outputs) * len(run.result.parameters)
    assert run.summary["samples"] == 8
    assert run.plot().axes


def test_optimize_run_history_design_and_files(tmp_path):
    run = api.optimize(generations=2, population=8, seed=1, progress=False)
    assert len(run.design) == 3 and run.design[0] == run.best["t1_s"]
    assert list(run.to_dataframe()["generation"]) == [1, 2]
    assert run.plot().axes
    with pytest.raises(ArgumentError, match="not a pareto run"):
        run.plot("front")
    assert {"result.json", "convergence.csv", "convergence.png"} <= set(
        run.save(tmp_path / "opt"))
    with pytest.raises(ConfigError, match=r"study: algorithm\.population"):
        api.optimize(population=-1, progress=False)
    kept = api.optimize(generations=2, population=8, seed=1, progress=False,
                        out=tmp_path / "kept")
    assert "result.json" in kept.save(tmp_path / "kept")  # beside its own checkpoint
    again = api.optimize(resume=tmp_path / "kept", progress=False)
    assert again.design == kept.design == run.design


def test_progress_callable_silent_and_plain(capsys):
    calls = []
    api.montecarlo(samples=20, chunk_size=10, progress=lambda d, t: calls.append((d, t)))
    assert calls == [(10, 20), (20, 20)]
    api.montecarlo(samples=20, progress=False)
    assert capsys.readouterr().err == ""
    api.montecarlo(samples=20, progress=True)
    assert "progress: Monte Carlo: 20/20 trajectories" in capsys.readouterr().err


def test_progress_in_a_notebook_is_one_line_that_updates(monkeypatch):
    updates = []

    class Handle:
        def update(self, value, raw=False):
            assert raw  # shown as text, not as a string's repr
            updates.append(value["text/plain"])

    class ZMQInteractiveShell:  # what a Jupyter kernel's shell is called
        pass

    ipython = types.ModuleType("IPython")
    ipython.get_ipython = ZMQInteractiveShell  # type: ignore[attr-defined]
    display = types.ModuleType("IPython.display")
    def show(value, raw=False, display_id=False):
        assert raw and display_id
        updates.append(value["text/plain"])
        return Handle()

    display.display = show  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "IPython", ipython)
    monkeypatch.setitem(sys.modules, "IPython.display", display)
    with Reporter(True, "trajectories", "Monte Carlo", 30) as update:
        update(10, 30)
        update(30, 30)
    assert updates[0].startswith("progress: Monte Carlo: 10/30 trajectories")
    assert updates[-1].startswith("progress: Monte Carlo: 30/30") and "took" in updates[-1]


def test_optimal_run_matches_the_command_and_writes_its_files(tmp_path, capsys):
    pytest.importorskip("casadi")
    from robust_ascent.cli import main

    # a coarse mesh (10 intervals, 100 kg), as the --bound test: the same solve both ways
    args = ["--intervals", "10", "--mass-tolerance", "100"]
    assert main(["optimal", *args, "--json", "--out", str(tmp_path / "cli")]) == 0
    capsys.readouterr()
    run = api.optimal(intervals=10, mass_tolerance_kg=100.0, progress=False)
    assert run.status == "optimal" and run.final_mass_kg > 150_000.0
    written = sorted(run.save(tmp_path / "api"))
    assert written == ["history.csv", "optimal.json", "optimal.png", "replay.toml"]
    for name in ("history.csv", "replay.toml"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    frame = run.to_dataframe()
    assert frame["time_s"].is_monotonic_increasing and len(frame) > 20
    assert run.plot().axes
    with pytest.raises(ArgumentError, match=r"^max_speed is not a setting of optimal"):
        api.optimal(max_speed=3.0, progress=False)
    with pytest.raises(ConfigError, match=r"optimal\.intervals"):
        api.optimal(intervals=0, progress=False)
