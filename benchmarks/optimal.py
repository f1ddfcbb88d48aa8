"""Solve times and optima of ``ascent optimal`` (docs/model.md, "Optimal control").

    python benchmarks/optimal.py              # every case, 3 runs each: medians
    python benchmarks/optimal.py --runs 1 --case gto

Cases: the Delta III GTO benchmark (Betts 2010, Ex. 6.15: 7 529.7 kg); the paper's vehicle to
its default target with |alpha| <= 8 deg, and within the closed-loop optimum's load envelope
(q <= 43.8 kPa, q |alpha| <= 183 kPa deg); and 7 800 m/s Earth-relative at 200 km (out of
reach: the answer is the largest reachable speed). Each run is a whole ``solve_optimal``: the
kernel flight of the guess, every mesh, the result; the time is wall-clock and the machine
is named beside it, as the project quotes speeds.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from datetime import date

from robust_ascent.config import load_config
from robust_ascent.config.models import Config
from robust_ascent.optimal.solve import solve_optimal


def _with(config: Config, **optimal: float) -> Config:
    return config.model_copy(update={"optimal": config.optimal.model_copy(update=optimal)})


def cases() -> dict[str, Config]:
    paper = load_config()
    relative = paper.mission.target.model_copy(update={"velocity_frame": "relative"})
    return {
        "gto": load_config(vehicle="delta-iii-gto"),
        "paper-alpha8": _with(paper, max_alpha_deg=8.0),
        "paper-envelope": _with(paper, max_dynamic_pressure_kpa=43.8, max_q_alpha_kpa_deg=183.0,
                                mass_tolerance_kg=2.0),
        "paper-relative-7800": paper.model_copy(update={"mission": paper.mission.model_copy(
            update={"target": relative})}),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--case", action="append", help="run only these cases")
    args = parser.parse_args()
    chosen = {k: v for k, v in cases().items() if not args.case or k in args.case}
    print(f"# ascent optimal, {platform.processor() or platform.machine()}, {date.today()}")
    print("| case | status | final mass (kg) | meshes (intervals) | median s | runs (s) |")
    print("|---|---|---|---|---|---|")
    for name, config in chosen.items():
        times = []
        for _ in range(args.runs):
            start = time.perf_counter()
            result = solve_optimal(config)
            times.append(time.perf_counter() - start)
        meshes = ", ".join(str(sum(m.intervals)) for m in result.meshes)
        extra = (f" (reachable {result.reachable_speed_mps:.1f} m/s)"
                 if result.reachable_speed_mps is not None else "")
        print(f"| {name} | {result.status}{extra} | {result.final_mass_kg:,.2f} | {meshes} | "
              f"{statistics.median(times):.1f} | {', '.join(f'{t:.1f}' for t in times)} |",
              flush=True)


if __name__ == "__main__":
    main()
