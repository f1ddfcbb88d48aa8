"""The optimisation problems of eq. (12)-(16), evaluated a whole population at a time.

One call flies every design x every sample through the batched kernel. Objectives, in
consistent units (m_f in tonnes, sigma_f in metres):
- deterministic: minimise -m_f (maximise the final mass);
- robust, eq. (15): minimise k1 / m_f + k2 sigma_f, sigma_f the population standard
  deviation (eq. 14) of the final altitude over the samples;
- pareto: minimise (-m_f, sigma_f) together (NSGA-II).
Constraints on the nominal trajectory's misses of the targets: G_i = |miss_i| / tol_i - 1
<= 0 ('feasibility'), or a penalty added to the objective ('penalty').
A design whose nominal trajectory crashes, stalls or diverges gets FAILED_OBJECTIVE and
violations of FAILED_VIOLATION: finite, worse than any design that flies, never NaN. One that
ends 'depleted' (its cut-off was never met) keeps its misses at burnout, so that the
optimiser can still rank how near it came, but counts as infeasible: every violation is at
least DEPLETED_VIOLATION, and the penalty handling adds DEPLETED_PENALTY.

The design variables, their bounds and their checks are the configuration's guidance law's
(robust_ascent.guidance).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymoo.core.problem import Problem

from robust_ascent.config.models import Config
from robust_ascent.data.aero_tables import load_aero_table
from robust_ascent.guidance import law_of
from robust_ascent.optimize.study import Study, study_bounds
from robust_ascent.physics.flight import Status
from robust_ascent.plan import compile_plan, without_loads
from robust_ascent.simulate import fly
from robust_ascent.uncertainty import dispersed_inputs, sample_factors

MODES: tuple[str, ...] = ("deterministic", "robust", "pareto")
FAILED_OBJECTIVE = 1e15  # beyond any objective of a design that flies, penalties included
FAILED_VIOLATION = 1e6
FAILED_SAMPLE_PENALTY = 1e2  # per unit fraction of samples that fail, added to the objective
DEPLETED_VIOLATION = 1e-2
DEPLETED_PENALTY = 1.0
MISS_NAMES = ("altitude_m", "speed_mps", "flight_path_angle_deg")


@dataclass(frozen=True)
class Evaluation:
    """Per design: final mass, sigma(h_f), misses of the targets (nominal), statuses."""

    designs: np.ndarray  # (P, law.size)
    final_mass_kg: np.ndarray  # the study's mass statistic
    nominal_mass_kg: np.ndarray
    altitude_std_m: np.ndarray  # NaN for deterministic evaluations
    mean_abs_altitude_dev_m: np.ndarray
    miss: np.ndarray  # (P, 3): altitude m, speed m/s, flight-path angle deg (target frame)
    nominal_ok: np.ndarray  # (P,) bool: completed or depleted (misses are meaningful)
    failed_fraction: np.ndarray  # (P,) of the samples that crashed, stalled or diverged
    nominal_depleted: np.ndarray  # (P,) bool
    success_fraction: np.ndarray  # (P,) of the samples ok within the tolerances (NaN: none)
    sigma_std: np.ndarray  # (P,) spread of robust.sigma_of over the samples that ended ok
    mass_mean_kg: np.ndarray  # (P,) over the samples that ended ok or depleted
    mass_std_kg: np.ndarray
    nominal_loads: np.ndarray | None = None  # (P, 3): largest q kPa, q |alpha| kPa deg,
    # pitch rate deg/s
    reliability: bool = False  # the law has an armed cut-off: the pareto front uses P(success)
    samples: int = 0  # uncertainty samples per design

    def violations(self, study: Study) -> np.ndarray:
        """(P, 3) normalised violations |miss| / tol - 1 (<= 0 is within tolerance), a
        column (p - P(success)) / p with a chance constraint, and load / limit - 1 for each
        load constraint (``Constraints.load_limits``)."""
        tol = study.constraints.tolerances
        scale = np.array([tol.altitude_m, tol.speed_mps, tol.flight_path_angle_deg])
        g = np.abs(self.miss) / scale - 1.0
        g = np.where(self.nominal_depleted[:, None], np.maximum(g, DEPLETED_VIOLATION), g)
        chance = study.constraints.min_success_probability
        if chance is not None and self.samples > 0:  # a deterministic run has no samples
            reached = np.nan_to_num(self.success_fraction, nan=0.0)
            g = np.column_stack([g, (chance - reached) / chance])
        for j, limit in study.constraints.load_limits():
            assert self.nominal_loads is not None
            g = np.column_stack([g, self.nominal_loads[:, j] / limit - 1.0])
        return np.where(self.nominal_ok[:, None], g, FAILED_VIOLATION)

    def _robust_objective(self, study: Study) -> np.ndarray:
        r = study.robust
        mass_t = self.final_mass_kg / 1000.0
        if r.objective == "mass_margin":
            return -(self.mass_mean_kg - r.mass_sigmas * self.mass_std_kg) / 1000.0
        if r.objective == "success":
            # P(success) first; the mean mass (a fraction of a sample's worth) breaks ties
            n = max(self.samples, 1)
            return -(np.nan_to_num(self.success_fraction, nan=0.0)
                     + 0.5 / n * self.mass_mean_kg / np.nanmax(
                         np.append(self.mass_mean_kg, 1.0)))
        with np.errstate(divide="ignore"):
            return r.k1 / mass_t + r.k2 * self.sigma_std

    def nominal_reached(self, study: Study) -> np.ndarray:
        """(P,) bool: the nominal flight ended 'ok' (not depleted) within the study's
        tolerances of every target (the chance constraint aside)."""
        return np.all(self.violations(study)[:, :3] <= 0.0, axis=1) & self.nominal_ok \
            & ~self.nominal_depleted

    def feasible(self, study: Study) -> np.ndarray:
        return np.all(self.violations(study) <= 0.0, axis=1)

    def total_violation(self, study: Study) -> np.ndarray:
        """(P,) sum of the positive normalised violations: 0 for a feasible design."""
        return np.sum(np.maximum(self.violations(study), 0.0), axis=1)

    def objective_label(self, study: Study, mode: str) -> str:
        """What ``objectives`` holds, with units (minimised)."""
        if mode == "deterministic":
            label = "-m_f [t]"
        elif mode == "robust":
            label = {"mass_margin": f"-(mean m_f - {study.robust.mass_sigmas:g} sigma(m_f)) [t]",
                     "success": "-P(success) (mean mass breaks ties)"}.get(
                study.robust.objective,
                f"eq. (15): {study.robust.k1:g}/m_f[t] + {study.robust.k2:g} "
                f"sigma({study.robust.sigma_of})")
        elif self.reliability:
            label = "(-mean m_f [t], -P(success))"
        else:
            label = "(-m_f [t], sigma(h_f) [m])"
        if study.constraints.handling == "penalty":
            label += ", penalised by the violation"
        return label

    def objectives(self, study: Study, mode: str) -> np.ndarray:
        """(P, n_obj) objective values, including the penalty when that is the handling."""
        mass_t = self.final_mass_kg / 1000.0
        if mode == "deterministic":
            f = (-mass_t)[:, None]
        elif mode == "robust":
            f = self._robust_objective(study)[:, None]
        elif self.reliability:
            # closed loop: the front of mean final mass against P(success)
            f = np.column_stack([-self.mass_mean_kg / 1000.0, -self.success_fraction])
        else:
            f = np.column_stack([-mass_t, self.altitude_std_m])
        f = f + (FAILED_SAMPLE_PENALTY * self.failed_fraction)[:, None]
        chance = study.constraints.min_success_probability
        if chance is not None and study.constraints.handling == "penalty" and mode != \
                "deterministic":
            short = np.maximum(chance - np.nan_to_num(self.success_fraction, nan=0.0), 0.0)
            f = f + (study.constraints.penalty_weight * (short / 0.01) ** 2)[:, None]
        if study.constraints.handling == "penalty":
            tol = study.constraints.tolerances
            scale = np.array([tol.altitude_m, tol.speed_mps, tol.flight_path_angle_deg])
            penalty = study.constraints.penalty_weight * np.sum((self.miss / scale) ** 2, axis=1)
            for j, limit in study.constraints.load_limits():
                assert self.nominal_loads is not None
                over = np.maximum(self.nominal_loads[:, j] / limit - 1.0, 0.0)
                penalty = penalty + study.constraints.penalty_weight * (over / 0.01) ** 2
            f = f + (penalty + DEPLETED_PENALTY * self.nominal_depleted)[:, None]
        f = np.where(self.nominal_ok[:, None] & np.isfinite(f), f, FAILED_OBJECTIVE)
        return f


class DesignEvaluator:
    """Flies designs (and their samples) and measures what the objectives need."""

    def __init__(self, config: Config, study: Study, mode: str) -> None:
        self.config = config
        self.study = study
        self.mode = mode
        self.law = law_of(config)
        self.samples = study.robust.samples if mode != "deterministic" else 0
        self.aero_table = load_aero_table(config.vehicle.aerodynamics.table)
        probe = self.law.as_designs(self.law.basic_design(config))
        self.reliability = self.law.flight(probe, config).has_cutoff
        self._fixed_factors = self.draw_factors(0) if self.samples else None
        self.trajectories = 0

    def draw_factors(self, generation: int) -> np.ndarray:
        """The sample set: fixed for the run (common random numbers), or per generation."""
        robust = self.study.robust
        seed = self.study.seed
        if not robust.common_random_numbers:
            seed = int(np.random.SeedSequence([self.study.seed, generation]).generate_state(1)[0])
        n = self.samples
        return sample_factors(self.config, robust.sampler, seed, 0, n, n)

    def evaluate(self, designs: np.ndarray, generation: int = 0) -> Evaluation:
        x = np.atleast_2d(np.asarray(designs, dtype=float))
        p = x.shape[0]
        n = self.samples
        factors = (self.draw_factors(generation)
                   if n and not self.study.robust.common_random_numbers
                   else self._fixed_factors)
        width = 1 + n  # nominal first, then the samples
        if n:
            assert factors is not None
            block = np.vstack([np.ones((1, factors.shape[1])), factors])
            inputs = dispersed_inputs(self.config, np.tile(block, (p, 1)))
            plan = compile_plan(self.config, np.repeat(x, width, axis=0),
                                elements=inputs.elements, aero_scale=inputs.aero_scale,
                                aero_table=self.aero_table)
        else:
            plan = compile_plan(self.config, x, aero_table=self.aero_table)
        if not self.study.constraints.load_limits():
            plan = without_loads(plan)  # nobody reads them: an attitude evaluation a step saved
        result = fly(plan, self.config)
        self.trajectories += plan.size
        target = self.config.target
        h = result.altitude_m.reshape(p, width)
        ok = result.completed.reshape(p, width)
        depleted = (result.status_code == Status.DEPLETED).reshape(p, width)
        mass = result.mass_kg.reshape(p, width)
        miss = result.target_misses(target)[::width]
        reached = result.reached(self.config.target, self.study.constraints.tolerances).reshape(
            p, width)
        sigma_values = _sigma_values(result, self.study.robust.sigma_of, self.config).reshape(
            p, width)
        if n:
            sample_ok = ok[:, 1:]
            flown = sample_ok | depleted[:, 1:]
            counts = sample_ok.sum(axis=1)
            hs = np.where(sample_ok, h[:, 1:], np.nan)
            with np.errstate(invalid="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # designs whose samples all fail
                std = np.where(counts >= 2, np.nanstd(hs, axis=1), np.inf)
                sigma_std = np.where(counts >= 2, np.nanstd(
                    np.where(sample_ok, sigma_values[:, 1:], np.nan), axis=1), np.inf)
                mad = np.nanmean(np.abs(hs - target.altitude_m), axis=1)
                mean_mass = np.nanmean(np.where(sample_ok, mass[:, 1:], np.nan), axis=1)
                flown_mass = np.where(flown, mass[:, 1:], np.nan)
                mass_mean = np.nanmean(flown_mass, axis=1)
                mass_std = np.nanstd(flown_mass, axis=1)
            failed = 1.0 - flown.sum(axis=1) / n
            success_fraction = reached[:, 1:].mean(axis=1)
        else:
            std = mad = mean_mass = sigma_std = np.full(p, np.nan)
            mass_mean = mass[:, 0].astype(float)
            mass_std = np.zeros(p)
            failed = np.zeros(p)
            success_fraction = reached[:, 0].astype(float)
        use_mean = self.study.mass_statistic == "mean" and n
        return Evaluation(
            designs=x,
            final_mass_kg=np.where(np.isfinite(mean_mass), mean_mass, 0.0) if use_mean
            else mass[:, 0],
            nominal_mass_kg=mass[:, 0],
            altitude_std_m=std,
            mean_abs_altitude_dev_m=mad,
            miss=miss,
            nominal_ok=ok[:, 0] | depleted[:, 0],
            failed_fraction=failed,
            nominal_depleted=depleted[:, 0],
            success_fraction=success_fraction,
            sigma_std=sigma_std,
            mass_mean_kg=np.where(np.isfinite(mass_mean), mass_mean, 0.0),
            mass_std_kg=np.where(np.isfinite(mass_std), mass_std, 0.0),
            nominal_loads=(None if result.loads is None else np.column_stack([
                result.loads.max_dynamic_pressure_pa[::width] / 1000.0,
                result.loads.max_q_alpha_kpa_deg[::width],
                result.loads.max_attitude_rate_dps[::width]])),
            reliability=self.reliability,
            samples=n,
        )


def _sigma_values(result: Any, name: str, config: Config) -> np.ndarray:
    """Per-trajectory values of ``robust.sigma_of`` (speed and angle in the target frame)."""
    frame = config.target.velocity_frame
    if name == "speed_mps":
        return np.asarray(result.speed_in(frame))
    if name == "flight_path_angle_deg":
        return np.asarray(result.flight_path_angle_in(frame))
    if name == "propellant_left_kg":
        left = result.propellant_left_kg
        return np.asarray(left) if left is not None else np.full(result.size, np.nan)
    return np.asarray(getattr(result, name))


class Decoder:
    """Binary chromosomes to designs: each variable is an unsigned integer of ``bits`` bits
    mapped linearly onto [lower, upper] (resolution (upper - lower) / (2^bits - 1))."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, bits: int) -> None:
        self.lower = np.asarray(lower, float)
        self.upper = np.asarray(upper, float)
        self.bits = bits
        self._weights = 2.0 ** np.arange(bits - 1, -1, -1)

    def __call__(self, chromosomes: np.ndarray) -> np.ndarray:
        b = np.asarray(chromosomes, dtype=float).reshape(len(chromosomes), self.lower.size,
                                                         self.bits)
        integers = b @ self._weights
        return self.lower + (self.upper - self.lower) * integers / (2.0**self.bits - 1.0)


class AscentProblem(Problem):
    """pymoo problem over the law's design variables (real) or their bits (binary GA)."""

    def __init__(self, evaluator: DesignEvaluator, decoder: Decoder | None = None) -> None:
        study = evaluator.study
        lower, upper = study_bounds(study, evaluator.law)
        n_obj = 2 if evaluator.mode == "pareto" else 1
        chance = (study.constraints.min_success_probability is not None
                  and evaluator.mode != "deterministic")
        loads = len(study.constraints.load_limits())
        n_constr = (3 + chance + loads) if study.constraints.handling == "feasibility" else 0
        if decoder is None:
            super().__init__(n_var=lower.size, n_obj=n_obj, n_ieq_constr=n_constr, xl=lower,
                             xu=upper, requires_kwargs=True)
        else:
            n_bits = lower.size * decoder.bits
            super().__init__(n_var=n_bits, n_obj=n_obj, n_ieq_constr=n_constr,
                             xl=np.zeros(n_bits), xu=np.ones(n_bits), vtype=bool,
                             requires_kwargs=True)
        self.evaluator = evaluator
        self.decoder = decoder

    def designs(self, x: np.ndarray) -> np.ndarray:
        return self.decoder(x) if self.decoder is not None else np.atleast_2d(x)

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        # pymoo passes the algorithm only because of requires_kwargs=True; n_iter counts
        # generations from 1, so the initial population sees generation 0's sample set
        algorithm = kwargs.get("algorithm")
        generation = max(int(getattr(algorithm, "n_iter", 1) or 1) - 1, 0)
        evaluation = self.evaluator.evaluate(self.designs(x), generation)
        study = self.evaluator.study
        out["F"] = evaluation.objectives(study, self.evaluator.mode)
        # kept on every individual, whatever the constraint handling, so that the history
        # reports true feasibility under penalty handling too
        out["violation"] = evaluation.total_violation(study)
        if self.n_ieq_constr:
            out["G"] = evaluation.violations(study)
