"""``ascent montecarlo``."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rich.console import Console
from rich.table import Table

from robust_ascent.cli.common import check_out, config_and_design, write_out
from robust_ascent.cli.progress import ProgressBar
from robust_ascent.optimize import load_study
from robust_ascent.report.montecarlo import write_montecarlo_outputs
from robust_ascent.studies.montecarlo import drawn_histories, run_montecarlo


def cmd_montecarlo(args: argparse.Namespace) -> None:
    cfg, x = config_and_design(args)
    tolerances = None
    if args.study is not None:
        tolerances = load_study(args.study).constraints.tolerances
    check_out(args)
    with ProgressBar(args.samples, enabled=not args.no_progress) as update:
        mc = run_montecarlo(
            cfg, x, samples=args.samples, sampler=args.sampler, seed=args.seed,
            executor=args.executor, workers=args.workers, scheduler=args.scheduler,
            chunk_size=args.chunk, stop_ci_width_m=args.stop_ci_width, progress=update,
            tolerances=tolerances, probability=args.probability,
            payload_search=args.payload_search,
        )
    if args.out is not None:
        drawn = drawn_histories(mc, cfg)
        write_out(args, lambda folder: write_montecarlo_outputs(mc, cfg, folder, drawn))
    if args.json:
        print(json.dumps(mc.summary, indent=2))
    else:
        _print_montecarlo(mc.summary)


def _print_montecarlo(summary: dict[str, Any]) -> None:
    design = ", ".join(f"{k} = {v:g}" for k, v in summary["design"].items())
    table = Table(
        title=f"Monte Carlo, {summary['law']}: {design}; {summary['samples']} samples "
        f"({summary['sampler']}, seed {summary['seed']}), {summary['failed']} failed"
    )
    columns = ("mean", "std", "mean_abs_dev_from_target", "p05", "p50", "p95", "min", "max")
    table.add_column("quantity")
    for name in ("mean", "std", "mean|x-goal|", "p05", "p50", "p95", "min", "max"):
        table.add_column(name, justify="right")
    frame = summary["velocity_frame"]
    rows = (("altitude_m", "h_f (km)", 1e-3, ".2f"),
            ("speed_mps", f"V_f {frame} (m/s)", 1.0, ".1f"),
            ("flight_path_angle_deg", f"γ_f {frame} (deg)", 1.0, ".3f"),
            ("mass_kg", "m_f (t)", 1e-3, ".2f"),
            ("propellant_left_kg", "propellant left (t)", 1e-3, ".3f"),
            ("perigee_altitude_km", "perigee (km)", 1.0, ".1f"),
            ("apogee_altitude_km", "apogee (km)", 1.0, ".1f"))
    for key, label, scale, fmt in rows:
        stats = summary.get(key)
        if stats is None:
            continue
        table.add_row(label, *("—" if stats[c] is None else format(stats[c] * scale, fmt)
                               for c in columns))
    console = Console(width=None if sys.stdout.isatty() else 110, highlight=False)
    console.print(table)
    low, high = summary["altitude_m"]["std_ci95"]
    rate = summary["samples"] / summary["wall_time_s"] if summary["wall_time_s"] else 0.0
    interval = ("-" if low is None or high is None
                else f"{low / 1e3:.2f} - {high / 1e3:.2f} km")
    console.print(f"sigma(h_f) 95% interval: {interval};  {summary['executor']} "
                  f"x {summary['workers']}: {summary['wall_time_s']:.2f} s "
                  f"({rate:,.0f} trajectories/s)"
                  + ("; stopped early" if summary["stopped_early"] else ""))
    success = summary["success"]
    tol = success["tolerances"]
    low, high = success["ci95"]
    console.print(f"reached the target (ok, within {tol['altitude_m']:g} m, "
                  f"{tol['speed_mps']:g} m/s, {tol['flight_path_angle_deg']:g} deg): "
                  f"{success['count']} of {summary['samples']} = {success['fraction']:.1%} "
                  f"(95% interval {low:.1%} - {high:.1%})")
    reached = summary["reached"]
    if success["count"] >= 2:
        console.print(f"  of those: sigma(h_f) {reached['altitude_m']['std']:.3g} m, "
                      f"sigma(V_f) {reached['speed_mps']['std']:.3g} m/s"
                      + (f", propellant left {reached['propellant_left_kg']['mean']:,.0f} kg "
                         f"(p05 {reached['propellant_left_kg']['p05']:,.0f} kg)"
                         if "propellant_left_kg" in reached else ""))
    reserve = summary.get("reserve")
    if reserve is not None and reserve["mean_kg"] is not None:
        p = reserve["probability"]
        console.print(f"propellant left: nominal {reserve['nominal_kg']:,.0f} kg, mean "
                      f"{reserve['mean_kg']:,.0f} kg, 0.135% quantile "
                      f"{reserve['p00135_kg']:,.0f} kg; flight performance reserve at "
                      f"{p:.3%}: {reserve['fpr_kg']:,.0f} kg"
                      + (f" at least ({reserve['empty_fraction']:.1%} of the flights ran "
                         "dry)" if reserve["fpr_is_lower_bound"] else ""))
    needed = summary["samples_for_confidence"]
    console.print(f"samples that show {needed['probability']:.3%} at "
                  f"{needed['confidence']:.0%} confidence with no failure: "
                  f"{needed['samples_with_no_failure']:,}")
    capability = summary.get("payload_capability")
    if capability is not None and capability["payload_kg"] is None:
        console.print(f"payload capability at {capability['probability']:.3%}: out of reach "
                      "whatever the payload")
    elif capability is not None:
        low, high = capability["ci95"]
        console.print(f"payload capability at {capability['probability']:.3%}: "
                      f"{capability['payload_kg']:+,.0f} kg (success there "
                      f"{capability['success_fraction']:.2%}, 95% interval {low:.2%} - "
                      f"{high:.2%}; {capability['evaluations']} evaluations of "
                      f"{capability['samples']:,} samples)")
    if "depleted" in summary:
        short = summary["depleted"]["speed_mps"]
        console.print(f"  depleted before the cut-off: final speed {short['p05']:.1f} - "
                      f"{short['p95']:.1f} m/s (p05 - p95)")
    if summary["failed"]:
        kinds = ", ".join(f"{n} {k}" for k, n in summary["failed_by_status"].items())
        console.print(f"failed samples: {kinds} (left out of the statistics)")
    if summary["clipped_samples"]:
        console.print(f"samples with a factor clipped to stay physical: "
                      f"{summary['clipped_samples']}")
