"""Optimisation (eq. 12-16): GA against a grid, seeds, resume, Pareto front, penalties."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robust_ascent.cli import main
from robust_ascent.config import with_law
from robust_ascent.errors import ConfigError
from robust_ascent.guidance import PAPER_PITCH_PROGRAM
from robust_ascent.optimize import Study, optimize
from robust_ascent.optimize.problems import FAILED_OBJECTIVE, DesignEvaluator
from robust_ascent.optimize.run import design_record
from robust_ascent.optimize.study import Algorithm, Constraints, Robust, study_bounds


def _study(population=20, generations=8, samples=20, handling="feasibility", seed=1):
    return Study(algorithm=Algorithm(population=population, generations=generations),
                 robust=Robust(samples=samples), constraints=Constraints(handling=handling),
                 seed=seed)


def _grid(study, n):
    lower, upper = study_bounds(study, PAPER_PITCH_PROGRAM)
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(lower, upper, strict=True)]
    return np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T


def _x(best):
    return [[best[k] for k in ("t1_s", "tf_s", "theta1_deg")]]


@pytest.mark.parametrize("seed", [0, 1])
def test_ga_is_at_least_as_good_as_a_dense_grid(config, seed):
    """Penalty form (one scalar): the GA with 50 x 40 = 2000 evaluations reaches at least the
    best of a 12 x 12 x 12 grid (1728 designs) over the same bounds. Measured over seeds 0-7:
    GA 1053.9-1057.4, grid 1104.6 (its spacing, 9 s and 0.9 deg, is far coarser than the
    GA's 16-bit genes)."""
    study = _study(population=50, generations=40, handling="penalty", seed=seed)
    result = optimize(config, study, "deterministic", "ga")
    evaluator = DesignEvaluator(config, study, "deterministic")
    grid_best = evaluator.evaluate(_grid(study, 12)).objectives(study, "deterministic").min()
    assert result.best["objective"] <= grid_best


@pytest.mark.parametrize("seed", [0, 1])
def test_ga_feasibility_first_beats_the_grid_on_violation(config, seed):
    """Feasibility-first: no design in the bounds meets all three tolerances (docs/model.md),
    so the GA minimises the summed violation; with 2000 evaluations it is no worse than a
    10 x 10 x 10 grid's best (measured over seeds 0-7: GA 35.7-39.6, grid 40.89)."""
    study = _study(population=50, generations=40, seed=seed)
    result = optimize(config, study, "deterministic", "ga")
    evaluator = DesignEvaluator(config, study, "deterministic")
    violation = np.maximum(evaluator.evaluate(_grid(study, 10)).violations(study), 0).sum(1)
    best = evaluator.evaluate(_x(result.best))
    assert np.maximum(best.violations(study), 0).sum() <= violation.min()


@pytest.mark.parametrize(("mode", "algorithm"), [("deterministic", "ga"), ("robust", "ga"),
                                                 ("deterministic", "de")])
def test_same_seed_same_result(config, mode, algorithm):
    study = _study(population=12, generations=4, samples=10)
    a = optimize(config, study, mode, algorithm)
    b = optimize(config, study, mode, algorithm)
    assert a.best == b.best and a.history[-1]["best_objective"] == b.history[-1]["best_objective"]
    c = optimize(config, study.model_copy(update={"seed": 2}), mode, algorithm)
    assert c.best != a.best


TIMING = ("wall_time_s",)


@pytest.mark.parametrize(("mode", "algorithm"), [("deterministic", "ga"), ("robust", "ga"),
                                                 ("pareto", "nsga2"), ("deterministic", "de")])
def test_kill_and_resume_equals_an_uninterrupted_run(config, tmp_path, mode, algorithm):
    """The data-only checkpoint resumes by replaying the stored evaluations into an algorithm
    re-created from the seed: every number of the result, the front included, is bitwise
    that of an uninterrupted run, and the generations after the stop are flown, not
    replayed."""
    study = _study(population=12, generations=6, samples=10, handling="penalty")
    whole = optimize(config, study, mode, algorithm)
    stopped = optimize(config, study, mode, algorithm, out=tmp_path, stop_after=3)
    assert stopped.interrupted and len(stopped.history) == 3
    assert {p.name for p in tmp_path.iterdir()} == {"checkpoint.json", "checkpoint.npz"}
    resumed = optimize(resume=tmp_path)
    assert not resumed.interrupted
    assert resumed.best == whole.best
    assert resumed.front == whole.front and resumed.evaluations == whole.evaluations
    assert resumed.trajectories == whole.trajectories
    drop = {"wall_time_s"}
    assert ({k: v for k, v in resumed.as_json().items() if k not in drop}
            == {k: v for k, v in whole.as_json().items() if k not in drop})
    assert [r["best_objective"] for r in resumed.history] == [
        r["best_objective"] for r in whole.history]


def test_nsga2_front_is_non_dominated(config):
    """Penalty form, so that the front is not cut to the least-infeasible design (no design
    meets the tolerances); 24 x 14 evaluations of 10 samples (measured: 9-24 points)."""
    study = _study(population=24, generations=14, samples=10, handling="penalty")
    result = optimize(config, study, "pareto", "nsga2")
    points = np.array([p["objective"] for p in result.front])
    assert len(points) > 3
    for i, p in enumerate(points):
        others = np.delete(points, i, axis=0)
        dominated = np.all(others <= p, axis=1) & np.any(others < p, axis=1)
        assert not dominated.any()
    # the eq. (15) weighted sum picks one point of the front
    w = result.weighted_sum_best
    assert any(w["t1_s"] == p["t1_s"] and w["tf_s"] == p["tf_s"] for p in result.front)


def test_a_crashing_design_is_penalised_not_nan(config):
    study = _study(samples=10)
    designs = np.array([[11.0, 400.0, 0.0], [153.54, 365.49, 25.34]])
    for mode in ("deterministic", "robust", "pareto"):
        evaluation = DesignEvaluator(config, study, mode).evaluate(designs)
        f = evaluation.objectives(study, mode)
        g = evaluation.violations(study)
        assert np.all(np.isfinite(f)) and np.all(np.isfinite(g))
        assert np.all(f[0] == FAILED_OBJECTIVE) and np.all(f[1] < FAILED_OBJECTIVE)
        assert not evaluation.nominal_ok[0]


def test_reported_best_flies_again_with_simulate(config, capsys):
    """The best design, flown by `ascent simulate`, gives the reported mass and misses."""
    assert main(["optimize", "--generations", "3", "--population", "10", "--seed", "4",
                 "--json", "--no-progress"]) == 0
    best = json.loads(capsys.readouterr().out)["best"]
    design = f"{best['t1_s']!r},{best['tf_s']!r},{best['theta1_deg']!r}"
    assert main(["simulate", "--design", design, "--json"]) == 0
    flown = json.loads(capsys.readouterr().out)
    assert flown["final"]["mass_kg"] == pytest.approx(best["final_mass_kg"], abs=1e-6)
    target = config.mission.target
    assert flown["final"]["altitude_m"] - target.altitude_m == pytest.approx(
        best["miss"]["altitude_m"], abs=1e-6)
    assert flown["final"]["inertial_speed_mps"] - target.speed_mps == pytest.approx(
        best["miss"]["speed_mps"], abs=1e-9)
    assert flown["final"]["inertial_flight_path_angle_deg"] == pytest.approx(
        best["miss"]["flight_path_angle_deg"], abs=1e-9)
    # the same verdict, on the same tolerances (the paper's): simulate and the optimiser agree
    assert best["tolerances"] == flown["tolerances"]
    assert best["reached"] is flown["reached"]


def test_robust_best_flies_again_and_its_sigma_reproduces(config):
    """Robust mode: the reported best, flown by simulate, gives the reported mass and misses,
    and a Monte Carlo with the study's samples and seed gives the reported sigma(h_f)."""
    from robust_ascent.simulate import simulate
    from robust_ascent.studies.montecarlo import run_montecarlo

    study = _study(population=10, generations=3, samples=16, seed=3)
    best = optimize(config, study, "robust", "ga").best
    flown = simulate(config, _x(best))
    assert flown.mass_kg[0] == best["final_mass_kg"]
    assert flown.altitude_m[0] - 200e3 == pytest.approx(best["miss"]["altitude_m"], abs=1e-9)
    mc = run_montecarlo(config, tuple(_x(best)[0]), samples=16, seed=3)
    assert mc.summary["altitude_m"]["std"] == pytest.approx(best["altitude_std_m"], rel=1e-12)


def test_redrawing_samples_each_generation(config):
    """common_random_numbers = false: every generation gets its own sample set."""
    study = _study(population=6, generations=3, samples=8).model_copy(
        update={"robust": Robust(samples=8, common_random_numbers=False)})
    evaluator = DesignEvaluator(config, study, "robust")
    assert not np.array_equal(evaluator.draw_factors(0), evaluator.draw_factors(1))
    seen = []
    original = evaluator.evaluate
    evaluator.evaluate = lambda x, generation=0: (seen.append(generation), original(
        x, generation))[1]
    from robust_ascent.optimize.algorithms import make_algorithm
    from robust_ascent.optimize.problems import AscentProblem

    algorithm, decoder = make_algorithm("ga", study, "robust",
                                        *study_bounds(study, PAPER_PITCH_PROGRAM))
    algorithm.setup(AscentProblem(evaluator, decoder), termination=("n_gen", 3), seed=0)
    while algorithm.has_next():
        algorithm.next()
    assert seen == [0, 1, 2]


def test_bounds_outside_the_pitch_program_are_refused(config):
    bad = Study(bounds={"lower": (100.0, 150.0, 20.0), "upper": (250.0, 300.0, 30.0)})
    with pytest.raises(ConfigError, match=r"tf_s must be greater than t1_s; narrow the bounds"):
        optimize(config, bad, "deterministic", "ga")


def test_corrupt_checkpoint_is_one_line(tmp_path, capsys):
    (tmp_path / "checkpoint.json").write_text("garbage\n")
    assert main(["optimize", "--resume", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "is not a usable checkpoint" in err and err.count("\n") == 1


def test_an_old_pickled_checkpoint_is_refused_never_loaded(tmp_path, capsys):
    """A pickle that would run code when loaded: the message says where it came from."""
    marker = tmp_path / "ran"
    payload = (b"cos\nsystem\n(S'touch " + str(marker).encode() + b"'\ntR.")
    (tmp_path / "checkpoint.pkl").write_bytes(payload)
    assert main(["optimize", "--resume", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "checkpoint.pkl comes from an older version" in err
    assert "start the run again" in err and not marker.exists()
    with pytest.raises(ConfigError, match="older version"):
        optimize(resume=tmp_path)
    assert not marker.exists()


def test_robust_record_reports_sigma(config):
    study = _study(samples=25)
    evaluator = DesignEvaluator(config, study, "robust")
    record = design_record(evaluator.evaluate([[153.54, 365.49, 25.34]]), 0, study, "robust")
    assert 5e3 < record["altitude_std_m"] < 5e4
    r = study.robust
    expected = r.k1 / (record["final_mass_kg"] / 1e3) + r.k2 * record["altitude_std_m"]
    assert record["objective"] == pytest.approx(expected)  # eq. (15), no violation penalty


def test_polish_improves_a_short_run_and_reports_true_values(config):
    """From a 10 x 3 GA, Nelder-Mead must find a better design (the GA is far from converged);
    the reported best re-evaluates to its reported objective."""
    study = _study(population=10, generations=3, handling="penalty")
    plain = optimize(config, study, "deterministic", "ga")
    polished = optimize(config, study, "deterministic", "ga", polish=True)
    assert polished.polish is not None and polished.polish["evaluations"] > 10
    assert polished.polish["improved"]
    assert polished.best["objective"] < plain.best["objective"]
    again = DesignEvaluator(config, study, "deterministic").evaluate(_x(polished.best))
    assert again.objectives(study, "deterministic")[0, 0] == pytest.approx(
        polished.best["objective"], rel=1e-12)


def test_cli_out_writes_result_history_and_front(tmp_path, capsys):
    out = tmp_path / "pareto"
    assert main(["optimize", "--mode", "pareto", "--generations", "3", "--population", "12",
                 "--samples", "8", "--constraints", "penalty", "--out", str(out), "--json",
                 "--no-progress"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["mode"] == "pareto" and data["algorithm"] == "nsga2"
    assert json.loads((out / "result.json").read_text()) == data
    assert (out / "convergence.csv").read_text().startswith("generation,evaluations")
    assert (out / "front.csv").read_text().startswith("t1_s,tf_s,theta1_deg")
    for name in ("convergence.png", "front.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    assert (out / "checkpoint.json").exists() and (out / "checkpoint.npz").exists()


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--mode", "fast"], "--mode fast: choose one of"),
        (["--algorithm", "pso"], "--algorithm pso: choose one of ga, de, nsga2"),
        (["--mode", "pareto", "--algorithm", "ga"], "--mode pareto goes with --algorithm nsga2"),
        (["--generations", "0"], "study: algorithm.generations"),
        (["--constraints", "soft"], "study: constraints.handling"),
        (["--resume", "/nonexistent/run"], "no checkpoint.json there"),
    ],
)
def test_cli_bad_arguments(args, expected, capsys):
    assert main(["optimize", "--no-progress", *args]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1


def test_swapped_bounds_are_named(tmp_path):
    from robust_ascent.optimize import load_study

    path = tmp_path / "study.toml"
    path.write_text("[bounds]\nlower = [200.0, 300.0, 20.0]\nupper = [100.0, 400.0, 30.0]\n")
    with pytest.raises(ConfigError, match="did you swap the bounds"):
        load_study(path)


def test_reliability_objectives_trade_mass_for_success(config):
    """On the closed-loop law (100 common samples): the deterministic optimum (t1 at the
    booster's burnout) carries more mass, the reliability optimum (t1 3.5 s later, so that a
    slow booster still burns out before it separates) reaches orbit more often. eq. (15)
    ranks the first better, the 'success' objective the second; the chance constraint
    P >= 0.9 is violated by both (the vehicle reaches about 60 %)."""
    from robust_ascent.config import with_law

    cfg = with_law(config, "closed-loop")
    designs = np.array([[153.55, 27.06], [157.07, 26.54]])
    eq15 = Study()
    success = Study(robust=Robust(objective="success"),
                    constraints=Constraints(min_success_probability=0.9))
    evaluation = DesignEvaluator(cfg, eq15, "robust").evaluate(designs)
    assert evaluation.nominal_mass_kg[0] > evaluation.nominal_mass_kg[1] + 300.0
    assert evaluation.success_fraction[1] > evaluation.success_fraction[0] + 0.05
    f_eq15 = evaluation.objectives(eq15, "robust")[:, 0]
    assert f_eq15[0] < f_eq15[1]
    f_success = evaluation.objectives(success, "robust")[:, 0]
    assert f_success[1] < f_success[0]
    g = evaluation.violations(success)
    assert g.shape == (2, 4) and np.all(g[:, 3] > 0.0)
    margin = Study(robust=Robust(objective="mass_margin", mass_sigmas=3.0))
    f_margin = evaluation.objectives(margin, "robust")[:, 0]
    expected = -(evaluation.mass_mean_kg - 3.0 * evaluation.mass_std_kg) / 1000.0
    assert np.allclose(f_margin, expected)


def test_closed_loop_pareto_fronts_mass_against_success(tmp_path):
    """A law with a cut-off: NSGA-II ranks (-mean m_f, -P(success)); front.csv carries both."""
    out = tmp_path / "front"
    assert main(["optimize", "--mode", "pareto", "--law", "closed-loop", "--generations", "4",
                 "--population", "12", "--samples", "20", "--no-progress", "--out",
                 str(out)]) == 0
    data = json.loads((out / "result.json").read_text())
    assert data["front_ranked_on"].startswith("(-mean m_f, -P(success))")
    header = (out / "front.csv").read_text().splitlines()[0].split(",")
    assert {"mass_mean_kg", "success_fraction"} <= set(header)
    points = [(p["success_fraction"], p["mass_mean_kg"]) for p in data["front"]]
    for a in points:  # non-dominated: nothing has both more success and more mass
        assert not any(b[0] > a[0] and b[1] > a[1] for b in points)


def test_load_limits_constrain_the_optimum(config):
    """Study constraints on the nominal flight's largest q and q |alpha|: each is one more
    violation column, load / limit - 1 (here 43.83 kPa against 43 kPa on the closed-loop
    design of the committed results). A 20 x 10 GA (seed 1) finds 158.43 t at 43.74 kPa
    unconstrained (a limit of 1000 kPa: the loads are measured only under a limit) and, held
    to 42 kPa, a feasible 157.54 t at 41.97 kPa."""
    closed_loop = with_law(config, "closed-loop")
    limited = Study(constraints=Constraints(max_dynamic_pressure_kpa=43.0,
                                            max_q_alpha_kpa_deg=190.0))
    evaluation = DesignEvaluator(closed_loop, limited, "deterministic").evaluate(
        np.array([[153.55, 27.06]]))
    g = evaluation.violations(limited)
    assert g.shape == (1, 5)
    assert g[0, 3] == pytest.approx(evaluation.nominal_loads[0, 0] / 43.0 - 1.0)
    assert g[0, 3] > 0.0 > g[0, 4]
    assert not evaluation.feasible(limited)[0]

    def best(limit):
        study = Study(algorithm=Algorithm(population=20, generations=10), seed=1,
                      constraints=Constraints(max_dynamic_pressure_kpa=limit))
        return optimize(closed_loop, study, "deterministic", "ga").best

    free, held = best(1000.0), best(42.0)
    assert free["loads"]["max_dynamic_pressure_kpa"] > 42.0
    assert held["feasible"] and held["loads"]["max_dynamic_pressure_kpa"] <= 42.0
    assert held["objective"] > free["objective"]  # -m_f: the limit costs mass


def test_pattern_search_finds_a_constrained_minimum_and_repeats():
    """optimize/pattern.py on an analytic case: minimise f = (x - 3)^2 + (y + 1)^2 on
    [-5, 5]^2. Unconstrained the minimum (3, -1) is found to the smallest step (1e-5 of the
    range: 1e-4). Subject to x + y <= 1 (feasibility first, as the polish ranks) the optimum
    is (2.5, -1.5), f = 0.5; a coordinate search stalls on an active constraint once the
    descent cone is narrower than its directions reach (a known limit of generating set
    search), here within 0.02 of it and 0.1 % of f, always feasible. The same seed gives the
    same path, and the budget holds."""
    from robust_ascent.optimize.pattern import pattern_search

    def ranker(constrained):
        def rank(x):
            violation = (np.maximum(x[:, 0] + x[:, 1] - 1.0, 0.0) if constrained
                         else np.zeros(len(x)))
            f = (x[:, 0] - 3.0) ** 2 + (x[:, 1] + 1.0) ** 2
            return list(zip(violation.tolist(), f.tolist(), strict=True))
        return rank

    lower, upper, start = np.full(2, -5.0), np.full(2, 5.0), np.array([-4.0, 4.0])
    free = pattern_search(ranker(False), start, lower, upper, seed=3, max_evaluations=20_000)
    assert free.improved and free.design == pytest.approx([3.0, -1.0], abs=1e-4)
    found = pattern_search(ranker(True), start, lower, upper, seed=3, max_evaluations=20_000)
    x, y = found.design
    assert x + y <= 1.0 and (x - 3.0) ** 2 + (y + 1.0) ** 2 <= 0.5 * 1.001
    assert found.design == pytest.approx([2.5, -1.5], abs=0.02)
    again = pattern_search(ranker(True), start, lower, upper, seed=3, max_evaluations=20_000)
    assert np.array_equal(found.design, again.design)
    short = pattern_search(ranker(True), start, lower, upper, seed=3, max_evaluations=50)
    assert short.evaluations <= 50


def test_pattern_search_stops_on_ctrl_c_with_the_best_so_far():
    """Ctrl-C (KeyboardInterrupt from the flights) ends the polish with the best design found
    until then, marked interrupted, instead of losing the run's result."""
    from robust_ascent.optimize.pattern import pattern_search

    calls = 0

    def rank(x):
        nonlocal calls
        calls += 1
        if calls == 6:
            raise KeyboardInterrupt
        return [(0.0, float(v)) for v in (x[:, 0] - 3.0) ** 2 + x[:, 1] ** 2]

    found = pattern_search(rank, np.array([0.0, 1.0]), np.full(2, -5.0), np.full(2, 5.0),
                           seed=0, max_evaluations=10_000)
    assert found.interrupted and found.improved
    assert (found.design[0] - 3.0) ** 2 + found.design[1] ** 2 < 10.0  # better than the start
    assert found.evaluations == 1 + 4 * 8  # the start and four batches of 8
