"""What the derived per-trajectory outputs cost (robust_ascent.derived): the kernel's rate
with none asked for against the rate with all of them, side by side.

Flies the same dispersed batch of the paper's basic design (open loop) and of the
closed-loop law's optimum, alternated (ABBA) over ``--repeats``, with the derived outputs off
(the default: ``Numerics.track_derived`` false) and on, and prints the median rates and
their ratio. ``--only none`` flies only the default, with nothing but ``compile_plan`` and
``run_kernel``, so that the same command can time an older checkout (the cost of the
change itself when nothing is asked for)::

    python benchmarks/derived_outputs.py [--samples 20000] [--repeats 5] [--threads N]
    farm-bench --vs 'PYTHONPATH=OLD/src python benchmarks/derived_outputs.py --only none' \\
        -- 'python benchmarks/derived_outputs.py --only none'

Last line: ``open_loop_rate_none=R open_loop_rate_all=R open_loop_ratio=F
closed_loop_rate_none=R closed_loop_rate_all=R closed_loop_ratio=F`` (ratio: all / none).
"""

from __future__ import annotations

import argparse
import datetime
import platform

import numba
import numpy as np
from throughput import dispersed_inputs, time_plans  # the throughput benchmark's draws

from robust_ascent import plan as plan_module
from robust_ascent.config import load_config, with_law
from robust_ascent.plan import compile_plan, run_kernel

OPEN_LOOP_DESIGN = [153.54, 365.49, 25.34]  # the paper's basic pitch program
CLOSED_LOOP_DESIGN = [153.55, 27.06]  # the closed-loop law's deterministic optimum


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--only", choices=("none",), default=None,
                        help="fly only the default (no derived outputs)")
    args = parser.parse_args()
    config = load_config()
    guided = with_law(config, "closed-loop")
    elements, aero = dispersed_inputs(config, args.samples, args.seed)
    threads = args.threads or numba.get_num_threads()
    print(f"{datetime.date.today()} {platform.node()} {platform.processor() or platform.machine()}"
          f", {threads} threads, {args.samples:,} trajectories, {args.repeats} repeats")
    line = []
    for label, cfg, design in (("open_loop", config, OPEN_LOOP_DESIGN),
                               ("closed_loop", guided, CLOSED_LOOP_DESIGN)):
        base = compile_plan(cfg, np.repeat([design], args.samples, axis=0), elements=elements,
                            aero_scale=aero)
        plans = {"none": base}
        if args.only is None:
            plans["all"] = plan_module.with_derived(base)
        for flight_plan in plans.values():
            run_kernel(flight_plan, threads=args.threads)  # compile, or load from the cache
        found = {name: timing.rate for name, timing in
                 time_plans(plans, args.repeats, args.threads).items()}
        for name, rate in found.items():
            print(f"{label:12s} derived outputs {name:4s}: {rate:10,.0f} trajectories/s")
            line.append(f"{label}_rate_{name}={rate:.0f}")
        if "all" in found:
            ratio = found["all"] / found["none"]
            print(f"{label:12s} all / none: {ratio:.3f}")
            line.append(f"{label}_ratio={ratio:.3f}")
    print(" ".join(line))


if __name__ == "__main__":
    main()
