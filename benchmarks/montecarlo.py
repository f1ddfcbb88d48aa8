"""Monte Carlo throughput: 100 000 samples of the paper's basic design in-process (numba
threads) and on a 2-worker Dask LocalCluster (loopback, one thread per worker).

    python benchmarks/montecarlo.py [--samples 100000] [--repeats 3] [--workers 2]

Rates are medians over the repeats, each timing only the run (the cluster is started and its
workers warmed up, kernels loaded, beforehand). Both runs must give bitwise-identical
terminal results. Last line: ``samples_per_second=<number> dask_samples_per_second=<number>``.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

from robust_ascent.config import load_config
from robust_ascent.studies.montecarlo import run_montecarlo


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--chunk", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()
    config = load_config()
    settings = {"samples": args.samples, "seed": args.seed, "chunk_size": args.chunk}

    run_montecarlo(config, samples=1000, seed=args.seed)  # compile / load the kernels
    local_rates, local = [], None
    for _ in range(args.repeats):
        local = run_montecarlo(config, **settings)
        local_rates.append(local.samples / local.wall_time_s)

    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        warm = {"samples": 2 * args.workers * 500, "chunk_size": 500, "seed": args.seed}
        run_montecarlo(config, executor="dask", scheduler=address, **warm)
        dask_rates, dask = [], None
        for _ in range(args.repeats):
            dask = run_montecarlo(config, executor="dask", scheduler=address, **settings)
            dask_rates.append(dask.samples / dask.wall_time_s)

    assert local is not None and dask is not None
    identical = all(np.array_equal(getattr(local.result, k), getattr(dask.result, k))
                    for k in ("altitude_m", "speed_mps", "mass_kg", "time_s"))
    s = local.summary
    print(f"{args.samples} samples, chunks of {args.chunk}, basic design, seed {args.seed}")
    print(f"in-process rates: {', '.join(f'{r:,.0f}' for r in local_rates)} samples/s")
    print(f"dask ({args.workers} workers x 1 thread) rates: "
          f"{', '.join(f'{r:,.0f}' for r in dask_rates)} samples/s")
    print(f"dask / in-process: {statistics.median(dask_rates) / statistics.median(local_rates):.2f}"
          f"; identical terminal results: {identical}")
    print(f"sigma(h_f) = {s['altitude_m']['std'] / 1e3:.3f} km, failed {s['failed']}")
    print(f"samples_per_second={statistics.median(local_rates):.0f} "
          f"dask_samples_per_second={statistics.median(dask_rates):.0f}")
    if not identical:
        raise SystemExit("in-process and Dask terminal results differ")


if __name__ == "__main__":
    main()
