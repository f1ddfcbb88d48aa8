"""Monte Carlo runs: reproducible by seed on every executor, failures counted, statistics."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robust_ascent.cli import main
from robust_ascent.config import default_config_text, load_config, parse_config, with_law
from robust_ascent.errors import ConfigError
from robust_ascent.simulate import COMPLETED_NAMES, simulate
from robust_ascent.studies.montecarlo import (
    MAX_DRAWN_TRAJECTORIES,
    drawn_histories,
    run_montecarlo,
    std_confidence_interval,
)
from robust_ascent.uncertainty import dispersed_inputs

from conftest import BASIC_DESIGN

TERMINAL = ("altitude_m", "speed_mps", "flight_path_angle_deg", "mass_kg", "time_s")


def _same(a, b) -> bool:
    return all(np.array_equal(getattr(a.result, k), getattr(b.result, k)) for k in TERMINAL)


@pytest.mark.parametrize("sampler", ["mc", "lhs", "sobol"])
def test_results_do_not_depend_on_batch_size(config, sampler):
    runs = [run_montecarlo(config, BASIC_DESIGN, samples=60, sampler=sampler, seed=4,
                           chunk_size=size) for size in (1, 7, 1000)]
    assert _same(runs[0], runs[1]) and _same(runs[0], runs[2])
    assert runs[0].summary["altitude_m"] == runs[2].summary["altitude_m"]


def test_results_do_not_depend_on_thread_count(config):
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has a single thread here: nothing to compare")
    one = run_montecarlo(config, samples=300, seed=9, workers=1)
    two = run_montecarlo(config, samples=300, seed=9, workers=2)
    assert (one.workers, two.workers) == (1, 2)
    assert _same(one, two)


def test_different_seeds_give_different_results(config):
    a = run_montecarlo(config, samples=50, seed=1)
    b = run_montecarlo(config, samples=50, seed=2)
    assert not np.array_equal(a.result.altitude_m, b.result.altitude_m)


def test_dask_local_cluster_matches_in_process(config):
    """Two worker processes on loopback, chunks of 37: bitwise the in-process results."""
    local = run_montecarlo(config, samples=200, seed=3, sampler="sobol")
    dask = run_montecarlo(config, samples=200, seed=3, sampler="sobol", executor="dask",
                          workers=2, chunk_size=37)
    assert dask.executor == "dask"
    assert _same(local, dask)


def test_process_pool_matches_in_process(config):
    local = run_montecarlo(config, samples=120, seed=8)
    processes = run_montecarlo(config, samples=120, seed=8, executor="processes", workers=2,
                               chunk_size=50)
    assert _same(local, processes)


def test_crashing_samples_are_counted_and_the_run_goes_on(capsys):
    """Thrust uniform within +-45 %. The factor scales vacuum thrust while the back-pressure
    loss p0 A_e stays, so the vehicle cannot leave the pad for factors below 0.756 (found by
    a sweep): 22.9 % of the samples, 91.6 of 400, binomial sigma 8.4. Bounds: 4 sigma."""
    text = default_config_text().replace(
        'distribution = "normal"\npercent = 1.5\npercent_is = "1sigma"',
        'distribution = "uniform"\npercent = 45.0\npercent_is = "half_width"')
    config = parse_config(text)
    mc = run_montecarlo(config, samples=400, seed=0)
    summary = mc.summary
    assert 58 <= summary["failed"] <= 125
    assert summary["failed_by_status"].get("crashed", 0) == summary["failed"]
    ok = mc.result.completed
    assert np.count_nonzero(ok) == 400 - summary["failed"]
    assert summary["altitude_m"]["mean"] == pytest.approx(mc.result.altitude_m[ok].mean())
    from robust_ascent.cli.montecarlo import _print_montecarlo

    _print_montecarlo(summary)
    assert f"failed samples: {summary['failed']} crashed" in capsys.readouterr().out


def test_statistics_follow_eq_13_14(config):
    mc = run_montecarlo(config, samples=500, seed=6)
    h = mc.result.altitude_m
    stats = mc.summary["altitude_m"]
    assert stats["mean"] == pytest.approx(h.mean(), rel=1e-12)  # eq. (13)
    assert stats["std"] == pytest.approx(np.sqrt(np.mean((h - h.mean()) ** 2)), rel=1e-12)  # (14)
    assert stats["mean_abs_dev_from_target"] == pytest.approx(np.mean(np.abs(h - 200e3)))
    assert stats["p05"] < stats["p50"] < stats["p95"]


def test_std_interval_covers_at_its_level():
    """Coverage over 2000 seeded repetitions of n = 200 draws, for a normal and a skewed
    (gamma, shape 4) population: 95 % nominal; the binomial standard error of the coverage is
    0.5 %, and the large-sample interval runs a little short at n = 200, so 92-97.5 %."""
    rng = np.random.default_rng(0)
    for draw, sigma in ((lambda: rng.normal(0, 3, 200), 3.0),
                        (lambda: rng.gamma(4.0, 1.0, 200), 2.0)):
        hits = 0
        for _ in range(2000):
            low, high = std_confidence_interval(draw())
            hits += low <= sigma <= high
        assert 0.92 <= hits / 2000 <= 0.975


def test_optional_stop_is_the_same_for_any_chunk_size(config):
    """The rule looks at fixed sample counts (1000, 2000, ...), not at chunk ends: a width
    between the 1000- and 3000-sample interval widths stops at the same count for chunks of
    300, 1000 and 10 000, and the stopped run equals a run of that many samples."""
    probe = run_montecarlo(config, samples=3000, seed=2, sampler="sobol")
    h = probe.result.altitude_m
    widths = [np.subtract(*std_confidence_interval(h[:n])[::-1]) for n in (1000, 2000, 3000)]
    assert widths[0] > widths[1] > widths[2]
    width = 0.5 * (widths[1] + widths[2])  # first met at 3000 samples
    runs = [run_montecarlo(config, samples=50_000, seed=2, sampler="sobol", chunk_size=size,
                           stop_ci_width_m=width) for size in (300, 1000, 10_000)]
    for run in runs:
        assert run.stopped_early and run.samples == 3000
        assert _same(run, probe)


def test_optional_stop_runs_on_while_the_interval_is_wide(config):
    mc = run_montecarlo(config, samples=2500, seed=2, chunk_size=500, stop_ci_width_m=1.0)
    assert not mc.stopped_early and mc.samples == 2500
    with pytest.raises(ConfigError, match="needs sampler mc or sobol"):
        run_montecarlo(config, samples=100, sampler="lhs", stop_ci_width_m=10.0)


def test_stop_checkpoints_depend_on_the_count_only():
    from robust_ascent.studies.montecarlo import stop_checkpoints

    points = stop_checkpoints(100_000)
    assert points[:3] == [1000, 2000, 3000] and points[-1] < 100_000
    assert all(p % 1000 == 0 for p in points)
    assert len(points) < 60  # about every 10 % beyond 20 000: cheap even for long runs


def test_a_failing_worker_is_one_line(capsys):
    from robust_ascent.errors import ExecutionError
    from robust_ascent.executors import make_executor

    with make_executor("processes", workers=1) as pool, pytest.raises(
            ExecutionError, match="a processes worker failed: ZeroDivisionError"):
        list(pool.map_ordered(_divide, [(1, 1), (1, 0)]))


def _divide(a, b, *, threads=None):
    return a / b


def test_bad_scheduler_address_is_one_line(capsys):
    assert main(["montecarlo", "--samples", "10", "--executor", "dask", "--scheduler",
                 "bogus://x:1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --scheduler: cannot use scheduler bogus://x:1")
    assert err.count("\n") == 1


def test_json_is_strict_when_statistics_are_undefined(capsys):
    """Three samples: no interval for sigma (needs 4); null, never NaN, in the JSON."""
    assert main(["montecarlo", "--samples", "3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out,
                      parse_constant=lambda name: pytest.fail(f"{name} in JSON"))
    assert data["altitude_m"]["std_ci95"] == [None, None]


def test_cli_json_shape(capsys):
    assert main(["montecarlo", "--samples", "64", "--seed", "5", "--sampler", "sobol",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["samples"], data["seed"], data["sampler"], data["failed"]) == (64, 5, "sobol", 0)
    for key in ("altitude_m", "speed_mps", "flight_path_angle_deg", "mass_kg"):
        assert {"mean", "std", "mean_abs_dev_from_target", "p05", "p50", "p95", "min",
                "max"} <= set(data[key])
    assert len(data["altitude_m"]["std_ci95"]) == 2


def test_drawn_histories_are_the_runs_own_flights(config):
    """The histories the dispersion figures draw end exactly where the run's samples and its
    nominal flight ended (the same factors, flown again with histories)."""
    mc = run_montecarlo(config, BASIC_DESIGN, samples=12, seed=3)
    drawn = drawn_histories(mc, config, limit=5)
    assert len(drawn.samples) == 5 and MAX_DRAWN_TRAJECTORIES == 200
    for i, history in enumerate(drawn.samples):
        last = {key: values[-1] for key, values in history.as_table().items()}
        assert (last["time_s"], last["altitude_m"], last["mass_kg"]) == (
            mc.result.time_s[i], mc.result.altitude_m[i], mc.result.mass_kg[i])
    assert drawn.nominal.as_table()["altitude_m"][-1] == mc.nominal.altitude_m[0]
    assert len(drawn_histories(mc, config).samples) == 12  # fewer samples than the limit


def test_cli_out_writes_samples_summary_and_figures(tmp_path, capsys):
    out = tmp_path / "mc"
    assert main(["montecarlo", "--samples", "40", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    with np.load(out / "samples.npz") as data:
        assert data["factors"].shape == (40, 3)
        assert data["altitude_m"].mean() == pytest.approx(summary["altitude_m"]["mean"])
    assert json.loads((out / "summary.json").read_text()) == summary
    assert (out / "summary.csv").read_text().startswith("quantity,mean,std")
    for name in ("dispersion_altitude", "dispersion_speed", "histogram_altitude",
                 "histogram_speed"):
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--samples", "1"], "--samples 1: must be within 2-20,000,000"),
        (["--samples", "10000000000"], "--samples 10000000000: must be within"),
        (["--sampler", "halton"], "--sampler halton: choose one of mc, lhs, sobol"),
        (["--seed", "-3"], "--seed -3"),
        (["--executor", "gpu"], "--executor gpu: choose one of"),
        (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler applies to --executor dask only"),
        (["--workers", "0"], "--workers 0"),
        (["--design", "100,90,20"], "tf_s = 90 must be greater than t1_s"),
        (["--samples", "ten"], "invalid int value"),
    ],
)
def test_cli_bad_arguments(args, expected, capsys):
    assert main(["montecarlo", *args]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1


def test_closed_loop_samples_carry_their_guidance_diagnostics(tmp_path, capsys):
    """Each sample's cycle counts go to samples.npz and the summary says how many flights had
    clipped or unconverged cycles; they agree with the sample flown alone by simulate."""
    out = tmp_path / "mc"
    assert main(["montecarlo", "--law", "closed-loop", "--samples", "40", "--chunk", "16",
                 "--out", str(out), "--json", "--no-progress"]) == 0
    whole = json.loads(capsys.readouterr().out)
    summary = whole["guidance"]
    with np.load(out / "samples.npz") as data:
        cycles = data["guidance_cycles"]
        unconverged = data["guidance_unconverged_cycles"]
        clipped = data["guidance_clipped_cycles"]
        max_q = data["loads_max_dynamic_pressure_pa"]
        factors = data["factors"]
        completed = np.isin(data["status"], COMPLETED_NAMES)
        assert cycles.shape == (40,) and np.all(cycles > 0)
    assert summary["flights_with_unconverged_cycles"] == np.count_nonzero(unconverged)
    assert summary["flights_with_clipped_cycles"] == np.count_nonzero(clipped)
    assert summary["cycles_mean"] == pytest.approx(cycles.mean())
    # the loads: per sample in samples.npz, their largest in the summary, and sample 7 flown
    # alone (with its own factors) gives the same numbers
    assert whole["loads"]["max_dynamic_pressure_pa"]["max"] == np.max(max_q[completed])
    cfg = with_law(load_config(), "closed-loop")
    inputs = dispersed_inputs(cfg, factors[7:8])
    alone = simulate(cfg, [whole["design"]["t1_s"], whole["design"]["theta1_deg"]],
                     elements=inputs.elements, aero_scale=inputs.aero_scale)
    assert alone.loads.max_dynamic_pressure_pa[0] == max_q[7]
    assert alone.guidance.cycles[0] == cycles[7]
