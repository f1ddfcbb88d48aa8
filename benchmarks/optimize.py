"""Wall time of the robust GA with the paper's settings, with the default method against the
RK4 baseline (2 s): population 50, 100 generations, crossover 0.8, mutation 0.05, 100
uncertainty samples per design (eq. 15), i.e. 50 x 100 x (100 + 1 nominal) = 505 000
trajectories, in-process on numba's threads; runs of the two methods alternated (ABBA), first
on the paper's law, then on the closed-loop law.

    python benchmarks/optimize.py [--repeats 3] [--samples 100] [--no-closed-loop]

The GA's efficiency is its trajectories per second over the kernel's own rate on the same
flights: the kernel's wall time inside the GA (every ``plan`` batch it flies, timed at the
kernel's entry) over the GA's wall time. What it lacks of 1 is the per-generation work
outside the kernel (plans, dispersed inputs, statistics, pymoo).

Last line: ``robust_ga_wall_s=<new> baseline_robust_ga_wall_s=<RK4 2 s> speedup=<ratio>
trajectories_per_second=<new> ga_efficiency=<new, median> closed_loop_robust_ga_wall_s=<new>
closed_loop_baseline_wall_s=<RK4> closed_loop_ga_efficiency=<new, median>`` (medians; the
closed-loop fields only with it).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

from robust_ascent import plan
from robust_ascent.config import Config, load_config, with_law
from robust_ascent.guidance import law_named
from robust_ascent.optimize import Study, optimize
from robust_ascent.optimize.study import Algorithm, Robust

TARGET_SPEEDUP = 1.8
TARGET_GA_EFFICIENCY = 0.85


class KernelClock:
    """Wall time and trajectories of every batch the kernel flies while installed (it wraps
    ``robust_ascent.plan._fly``, the one door to ``physics.flight.fly_batch``)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.trajectories = 0
        self._inner: Callable | None = None

    def __enter__(self) -> KernelClock:
        self._inner = inner = plan._fly

        def timed(flight_plan, out) -> None:
            start = time.perf_counter()
            inner(flight_plan, out)
            self.seconds += time.perf_counter() - start
            self.trajectories += flight_plan.size

        plan._fly = timed  # type: ignore[assignment]
        return self

    def __exit__(self, *exc: object) -> None:
        plan._fly = self._inner  # type: ignore[assignment]


def rk4_baseline(config: Config) -> Config:
    numerics = config.numerics.model_copy(update={"method": "rk4", "step_s": 2.0})
    return config.model_copy(update={"numerics": numerics})


def run_alternated(configs: dict[str, Config], study: Study, repeats: int
                   ) -> tuple[dict[str, list[float]], dict[str, object], dict[str, list[float]]]:
    """Wall times of the robust GA with each configuration, alternated A B B A ...; the
    last result of each; the kernel's share of each run's wall time."""
    warm = Study(algorithm=Algorithm(population=4, generations=1), robust=Robust(samples=2))
    for config in configs.values():
        optimize(config, warm, "robust", "ga")  # compile / load the kernels
    walls: dict[str, list[float]] = {k: [] for k in configs}
    shares: dict[str, list[float]] = {k: [] for k in configs}
    results: dict[str, object] = {}
    names = list(configs)
    for r in range(repeats):
        for name in names if r % 2 == 0 else names[::-1]:
            with KernelClock() as clock:
                start = time.perf_counter()
                results[name] = optimize(configs[name], study, "robust", "ga")
                wall = time.perf_counter() - start
            walls[name].append(wall)
            # the GA's rate over the kernel's own on the flights it flew (the same count when
            # the GA flies nothing else)
            flights = results[name].trajectories  # type: ignore[attr-defined]
            shares[name].append((flights / wall) / (clock.trajectories / clock.seconds))
    return walls, results, shares


def _describe(name: str, walls: list[float], result) -> str:
    best = result.best
    design = ", ".join(f"{k} = {best[k]:.2f}" for k in law_named(result.extra["law"]).design_names)
    return (f"  {name}: wall times (s) {', '.join(f'{w:.1f}' for w in walls)}; median "
            f"{statistics.median(walls):.1f}; best {design}, m_f = "
            f"{best['final_mass_kg'] / 1e3:.2f} t, sigma(h_f) = "
            f"{best['altitude_std_m'] / 1e3:.2f} km, feasible {best['feasible']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-closed-loop", action="store_true")
    args = parser.parse_args()
    config = load_config()
    study = Study(robust=Robust(samples=args.samples), seed=args.seed)
    configs = {"new": config, "baseline": rk4_baseline(config)}

    walls, results, shares = run_alternated(configs, study, args.repeats)
    trajectories = results["new"].trajectories  # type: ignore[attr-defined]
    print(f"robust GA: population {study.algorithm.population}, {study.algorithm.generations} "
          f"generations, {args.samples} samples, {trajectories:,} trajectories per run")
    print(_describe(f"new default ({config.numerics.method}, tolerance "
                    f"{config.numerics.tolerance:g})", walls["new"], results["new"]))
    print(_describe("baseline (rk4, 2 s)", walls["baseline"], results["baseline"]))
    new, base = statistics.median(walls["new"]), statistics.median(walls["baseline"])
    speedup = base / new
    efficiency = statistics.median(shares["new"])
    print(f"GA efficiency (the kernel's share of the GA's wall time, new default): "
          f"{', '.join(f'{e:.3f}' for e in shares['new'])}; median {efficiency:.3f}: "
          f"{trajectories / new:,.0f} trajectories/s in the GA (median run) against the "
          f"kernel's {trajectories / new / efficiency:,.0f} on its flights "
          f"({'meets' if efficiency >= TARGET_GA_EFFICIENCY else 'misses'} the target of "
          f">= {TARGET_GA_EFFICIENCY:g})")
    line = (f"robust_ga_wall_s={new:.2f} baseline_robust_ga_wall_s={base:.2f} "
            f"speedup={speedup:.2f} trajectories_per_second={trajectories / new:.0f} "
            f"ga_efficiency={efficiency:.3f}")
    if not args.no_closed_loop:
        guided = {k: with_law(c, "closed-loop") for k, c in configs.items()}
        guided_walls, guided_results, guided_shares = run_alternated(guided, study,
                                                                     args.repeats)
        print("closed-loop law:")
        for key, label in (("new", "new default"), ("baseline", "baseline")):
            g = guided_results[key].best  # type: ignore[attr-defined]
            print(f"  {label}: wall times (s) "
                  f"{', '.join(f'{w:.1f}' for w in guided_walls[key])}; best t1 = "
                  f"{g['t1_s']:.2f} s, theta1 = {g['theta1_deg']:.2f} deg, m_f = "
                  f"{g['final_mass_kg'] / 1e3:.2f} t, P(success) over the samples "
                  f"{g['success_fraction']:.0%}")
        guided_efficiency = statistics.median(guided_shares["new"])
        print(f"  GA efficiency, closed loop (new default): "
              f"{', '.join(f'{e:.3f}' for e in guided_shares['new'])}; median "
              f"{guided_efficiency:.3f}")
        line += (f" closed_loop_robust_ga_wall_s={statistics.median(guided_walls['new']):.2f}"
                 f" closed_loop_baseline_wall_s="
                 f"{statistics.median(guided_walls['baseline']):.2f}"
                 f" closed_loop_ga_efficiency={guided_efficiency:.3f}")
    verdict = "meets" if speedup >= TARGET_SPEEDUP else "misses"
    print(f"speedup {speedup:.2f} ({verdict} the target of {TARGET_SPEEDUP:g})")
    print(line)


if __name__ == "__main__":
    main()
