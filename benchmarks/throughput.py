"""Throughput and accuracy of the batched kernel: the default method against RK4 at 2 s.

Flies 20 000 dispersed trajectories (the paper's basic design; thrust, dry mass and aerodynamic
coefficients drawn from the paper's Table 1 sizes, read as 1-sigma, seeded) with the
configuration's method (the new default) and with the RK4 baseline (``numerics.method =
"rk4"``, 2 s step), runs of the two alternated (ABBA) so that their ratio is measured side by
side on a noisy machine, and reports for each: the median rate over the repeats, the
right-hand-side evaluations per trajectory, the thread time per evaluation (threads x wall
time / evaluations) and the worst final-altitude and speed errors against the adaptive
reference path (robust_ascent.reference: the same driver, Dormand-Prince at tolerance 1e-12)
over six open-loop designs and a closed-loop flight.
The same samples are also flown with the closed-loop law (explicit guidance every 2 s,
cut-off on target), alternated with the open-loop runs, for its rates, its ratio to the open
loop's and its terminal accuracy.

    python benchmarks/throughput.py [--samples 20000] [--repeats 5] [--threads N]

Last line: ``trajectories_per_second=<new> altitude_error_m=<new, worst>
baseline_trajectories_per_second=<RK4 2 s> speedup=<ratio of the medians>
closed_loop_trajectories_per_second=<new, closed loop> closed_loop_ratio=<closed loop over
open loop, the new default's medians in this run>``.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from robust_ascent.config import Config, load_config, with_law
from robust_ascent.plan import ElementArrays, FlightPlan, compile_plan, run_kernel
from robust_ascent.reference import simulate_reference
from robust_ascent.simulate import fly

DESIGNS = np.array([
    [153.54, 365.49, 25.34],  # the paper's basic pitch program
    [143.15, 379.84, 29.85],  # Table 3, deterministic optimum
    [170.00, 330.00, 23.27],  # Table 3, robust optimum
    [100.00, 300.00, 20.00],  # lower bounds
    [200.00, 400.00, 30.00],  # upper bounds
    [120.00, 340.00, 22.00],
])
CLOSED_LOOP_DESIGNS = np.array([
    [153.55, 27.06],  # the closed-loop law's deterministic optimum (README): the error check
    [153.54, 25.34],  # the paper's first arc
    [165.00, 23.00],  # 15 m/s short of the target: 'depleted'
])
TARGET_SPEEDUP = 2.0
TARGET_ALTITUDE_ERROR_M = 10.0
TARGET_SPEED_ERROR_MPS = 0.05
TARGET_CLOSED_LOOP_RATIO = 0.65
CUTOFF_MISS_ALTITUDE_M = 0.1
CUTOFF_MISS_SPEED_MPS = 1e-4
"""The closed-loop cut-off misses (h, V) must lie within these of the reference path's."""


def dispersed_inputs(config, n: int, seed: int) -> tuple[ElementArrays, np.ndarray]:
    """Nominal vehicle with Table 1's errors as 1-sigma normal factors (one factor per draw)."""
    rng = np.random.default_rng(seed)
    nominal = ElementArrays.nominal(config, n)
    thrust = 1.0 + 0.015 * rng.standard_normal((n, 1))
    dry = 1.0 + 0.01 * rng.standard_normal((n, 1))
    aero = np.clip(1.0 + 0.25 * rng.standard_normal((n, 1)), 0.0, None)
    elements = ElementArrays(
        thrust_vac_n=nominal.thrust_vac_n * thrust,
        exit_area_m2=nominal.exit_area_m2,
        mass_flow_kgps=nominal.mass_flow_kgps * thrust,  # Isp fixed: flow follows thrust
        dry_mass_kg=nominal.dry_mass_kg * dry,
        propellant_mass_kg=nominal.propellant_mass_kg,
        payload_mass_kg=nominal.payload_mass_kg,
    )
    return elements, np.repeat(aero, 2, axis=1)


def rk4_baseline(config: Config) -> Config:
    """``config`` flown with fixed-step RK4 at 2 s (the method and step before issue 11)."""
    numerics = config.numerics.model_copy(update={"method": "rk4", "step_s": 2.0})
    return config.model_copy(update={"numerics": numerics})


def method_label(config: Config) -> str:
    n = config.numerics
    if n.method == "rk4":
        return f"rk4, step {n.step_s:g} s"
    return f"{n.method}, tolerance {n.tolerance:g}, max step {n.max_step_s:g} s"


@dataclass
class Timing:
    """Rates and evaluation counts of one method over the repeats."""

    rates: list[float]
    evaluations: float = 0.0  # per trajectory
    wall_s: float = 0.0  # of the median run

    @property
    def rate(self) -> float:
        return statistics.median(self.rates)

    def ns_per_evaluation(self, threads: int) -> float:
        return threads / self.rate / self.evaluations * 1e9


def time_methods(runs: dict[str, tuple[Config, np.ndarray]], elements: ElementArrays,
                 aero: np.ndarray, repeats: int, threads: int) -> dict[str, Timing]:
    """Fly each configuration's batch (its designs, the same dispersed vehicles), all of them
    alternated A B C D D C B A ..., ``repeats`` each, so that their ratios are measured side
    by side on a noisy machine."""
    plans = {k: compile_plan(c, designs, elements=elements, aero_scale=aero)
             for k, (c, designs) in runs.items()}
    return time_plans(plans, repeats, threads)


def time_plans(plans: dict[str, FlightPlan], repeats: int, threads: int | None
               ) -> dict[str, Timing]:
    """Fly each plan alternated A B C C B A ..., ``repeats`` each (compiled beforehand)."""
    timings = {k: Timing(rates=[]) for k in plans}
    names = list(plans)
    for r in range(repeats):
        for name in names if r % 2 == 0 else names[::-1]:
            start = time.perf_counter()
            out = run_kernel(plans[name], threads=threads)
            timings[name].rates.append(plans[name].size / (time.perf_counter() - start))
            timings[name].evaluations = float(np.mean(out.evaluations))
    return timings


def errors(config: Config, guided: Config, reference: tuple) -> np.ndarray:
    """(7, 2) |final altitude| and |final speed| errors against the reference: the six
    open-loop designs, then the closed-loop optimum."""
    fixed = fly(compile_plan(config, DESIGNS), config)
    guided_fixed = fly(compile_plan(guided, CLOSED_LOOP_DESIGNS[:1]), guided)
    ref, guided_ref = reference
    dh = np.concatenate([fixed.altitude_m - ref.altitude_m,
                         guided_fixed.altitude_m - guided_ref.altitude_m[:1]])
    dv = np.concatenate([fixed.speed_mps - ref.speed_mps,
                         guided_fixed.speed_mps - guided_ref.speed_mps[:1]])
    return np.abs(np.column_stack([dh, dv]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()

    new = load_config()
    configs = {"new": new, "baseline": rk4_baseline(new)}
    guided = {k: with_law(c, "closed-loop") for k, c in configs.items()}
    threads = args.threads or numba.get_num_threads()
    designs = np.repeat(DESIGNS[:1], args.samples, axis=0)
    guided_designs = np.repeat(CLOSED_LOOP_DESIGNS[:1], args.samples, axis=0)
    elements, aero = dispersed_inputs(new, args.samples, args.seed)
    for c in (*configs.values(), *guided.values()):  # compile / load the kernels
        run_kernel(compile_plan(c, designs[:4] if c.guidance.law == "paper"
                                else guided_designs[:4]), threads=threads)

    # open and closed loop alternated together: the closed loop's ratio is side by side too
    runs = {**{k: (c, designs) for k, c in configs.items()},
            **{f"guided {k}": (c, guided_designs) for k, c in guided.items()}}
    every = time_methods(runs, elements, aero, args.repeats, threads)
    timings = {k: every[k] for k in configs}
    guided_timings = {k: every[f"guided {k}"] for k in configs}
    reference = (simulate_reference(new, DESIGNS),
                 simulate_reference(guided["new"], CLOSED_LOOP_DESIGNS))
    worst = {k: errors(configs[k], guided[k], reference) for k in configs}

    print(f"machine: {os.cpu_count()} CPUs ({_cpu_name()}), numba threads {threads}; "
          f"{datetime.date.today().isoformat()}")
    print(f"dispersed sample: {args.samples} trajectories of design {DESIGNS[0].tolist()}, "
          f"{args.repeats} runs of each method, alternated")
    for key, label in (("baseline", "baseline"), ("new", "new default")):
        t = timings[key]
        e = worst[key]
        print(f"{label} ({method_label(configs[key])}):")
        print(f"  rates (trajectories/s): {', '.join(f'{r:,.0f}' for r in t.rates)}; "
              f"median {t.rate:,.0f}")
        print(f"  right-hand-side evaluations per trajectory {t.evaluations:.1f}, "
              f"{t.ns_per_evaluation(threads):.0f} ns per evaluation per thread")
        for x, (dh, dv) in zip([*DESIGNS.tolist(), CLOSED_LOOP_DESIGNS[0].tolist()], e,
                               strict=True):
            law = "closed-loop " if len(x) == 2 else ""
            print(f"  {law}design {x}: |dh| = {dh:.3f} m, |dV| = {dv:.4f} m/s vs reference")
        print(f"  worst: |dh| = {e[:, 0].max():.3f} m, |dV| = {e[:, 1].max():.4f} m/s")
    for key, label in (("baseline", "baseline"), ("new", "new default")):
        t = guided_timings[key]
        print(f"closed-loop, {label}: rates {', '.join(f'{r:,.0f}' for r in t.rates)}; "
              f"median {t.rate:,.0f}; {t.evaluations:.1f} evaluations per trajectory")
    flown = {}
    for key in configs:
        flown[key] = result = fly(compile_plan(guided[key], CLOSED_LOOP_DESIGNS), guided[key])
        for x, miss, status in zip(CLOSED_LOOP_DESIGNS, _misses(guided[key], result),
                                   result.status, strict=True):
            print(f"closed-loop design {x.tolist()} ({status}, {key}): misses h, V, gamma "
                  f"{_fmt(miss)}")
    reference_misses = _misses(guided["new"], reference[1])
    for x, miss in zip(CLOSED_LOOP_DESIGNS, reference_misses, strict=True):
        print(f"closed-loop design {x.tolist()} (reference): misses h, V, gamma {_fmt(miss)}")
    cut = ((np.asarray(flown["new"].status) == "ok")
           & (np.asarray(reference[1].status) == "ok"))  # cut off on target, both
    if cut.any():
        apart = np.abs(_misses(guided["new"], flown["new"]) - reference_misses)[cut]
        cutoff_ok = bool(apart[:, 0].max() <= CUTOFF_MISS_ALTITUDE_M
                         and apart[:, 1].max() <= CUTOFF_MISS_SPEED_MPS)
        print(f"closed-loop cut-off misses of the {int(cut.sum())} designs cut off on target, "
              f"against the reference's: h within {apart[:, 0].max():.4f} m, V within "
              f"{apart[:, 1].max():.2e} m/s ({'meets' if cutoff_ok else 'misses'} <= "
              f"{CUTOFF_MISS_ALTITUDE_M:g} m, <= {CUTOFF_MISS_SPEED_MPS:g} m/s)")
    else:
        print("closed-loop cut-off misses: no design cut off on target in both flights "
              "(misses the check)")

    rate, base = timings["new"].rate, timings["baseline"].rate
    speedup = rate / base
    error_h, error_v = worst["new"][:, 0].max(), worst["new"][:, 1].max()
    met = (speedup >= TARGET_SPEEDUP and error_h <= TARGET_ALTITUDE_ERROR_M
           and error_v <= TARGET_SPEED_ERROR_MPS)
    print(f"closed-loop speedup {guided_timings['new'].rate / guided_timings['baseline'].rate:.2f}"
          f"; open-loop speedup {speedup:.2f} ({'meets' if met else 'misses'} the targets: "
          f">= {TARGET_SPEEDUP:g}, altitude <= {TARGET_ALTITUDE_ERROR_M:g} m, speed <= "
          f"{TARGET_SPEED_ERROR_MPS:g} m/s)")
    guided_rate = guided_timings["new"].rate
    ratio = guided_rate / rate
    print(f"closed-loop rate {guided_rate:,.0f} trajectories/s, {ratio:.3f} of the open "
          f"loop's ({'meets' if ratio >= TARGET_CLOSED_LOOP_RATIO else 'misses'} the target "
          f"of >= {TARGET_CLOSED_LOOP_RATIO:g})")
    print(f"trajectories_per_second={rate:.0f} altitude_error_m={error_h:.3f} "
          f"baseline_trajectories_per_second={base:.0f} speedup={speedup:.2f} "
          f"closed_loop_trajectories_per_second={guided_rate:.0f} "
          f"closed_loop_ratio={ratio:.3f}")


def _cpu_name() -> str:
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8")
    except OSError:
        text = ""
    names = [line.split(":", 1)[1].strip() for line in text.splitlines()
             if line.startswith("model name")]
    return names[0] if names else platform.processor() or platform.machine()


def _misses(config, result) -> np.ndarray:
    return result.target_misses(config.target)


def _fmt(miss: np.ndarray) -> str:
    return f"{miss[0]:+.3f} m, {miss[1]:+.2e} m/s, {miss[2]:+.2e} deg"


if __name__ == "__main__":
    main()
