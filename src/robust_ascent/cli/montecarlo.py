"""``ascent montecarlo``.

With --out, each finished chunk is kept in ``DIR/.ascent-partial`` until the results are
written (studies.chunks.ChunkStore); ``--resume DIR`` goes on with a run stopped by
Ctrl-C, a kill or a full disk, flying only the chunks missing there, with the settings stored
there. The results are those of an uninterrupted run, bit for bit.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from robust_ascent.cli.common import check_out, config_and_design, say_written
from robust_ascent.cli.progress import ProgressBar
from robust_ascent.errors import ConfigError
from robust_ascent.optimize import load_study
from robust_ascent.report.montecarlo import require_parquet, write_montecarlo_outputs
from robust_ascent.report.output import PARTIAL, OutputFolder
from robust_ascent.studies.chunks import RUN_FILE, ChunkStore, ChunkWriteError, stored_run
from robust_ascent.studies.montecarlo import drawn_histories, run_montecarlo

OVERWRITE_MARK = "overwrite"
"""A file in the partial folder: the run was started with --overwrite (its resume replaces
the earlier results in --out as the run would have)."""
RUN_FLAGS = (("--config", "config"), ("--vehicle", "vehicle"), ("--law", "law"),
             ("--design", "design"), ("--study", "study"), ("--probability", "probability"),
             ("--payload-search", "payload_search"), ("--samples", "samples"),
             ("--sampler", "sampler"), ("--seed", "seed"), ("--chunk", "chunk"),
             ("--stop-ci-width", "stop_ci_width"), ("--overwrite", "overwrite"),
             ("--outputs", "outputs"))
"""The flags that decide a run's numbers (flag, argument name): --resume takes them from the
folder instead. Their defaults are the parser's (``run_flag_defaults``, set with them)."""


def cmd_montecarlo(args: argparse.Namespace) -> int:
    resume = getattr(args, "resume", None)
    if resume is not None:
        cfg, settings, out, overwrite = _resumed(args, resume)
    else:
        cfg, x = config_and_design(args)
        tolerances = None
        if args.study is not None:
            tolerances = load_study(args.study).constraints.tolerances
        settings = {"design": x, "samples": args.samples, "sampler": args.sampler,
                    "seed": args.seed, "chunk_size": args.chunk,
                    "stop_ci_width_m": args.stop_ci_width, "tolerances": tolerances,
                    "probability": args.probability, "payload_search": args.payload_search,
                    "outputs": args.outputs}
        out, overwrite = args.out, args.overwrite
        if out is not None and (out / PARTIAL / RUN_FILE).is_file() and not overwrite:
            raise ConfigError(f"--out {out}: holds an unfinished Monte Carlo: continue it with "
                              f"--resume {out}, or give --overwrite to start afresh")
        check_out(args)
    if args.format == "parquet" and out is None:
        raise ConfigError("--format parquet applies to the samples --out writes: give --out DIR")
    if args.format == "parquet":
        require_parquet("--format parquet")
    partial = out / PARTIAL if out is not None else None
    created = out is not None and not out.exists()
    if partial is not None and resume is None:
        ChunkStore(partial, {}, cfg).remove()  # --overwrite: nothing of the earlier run stays
        if overwrite:
            partial.mkdir(parents=True)
            (partial / OVERWRITE_MARK).touch()
    try:
        with ProgressBar(settings["samples"], enabled=not args.no_progress) as update:
            mc = run_montecarlo(cfg, executor=args.executor, workers=args.workers,
                                scheduler=args.scheduler, progress=update, keep=partial,
                                **settings)
        if out is not None and partial is not None:
            _write_results(mc, cfg, out, partial, overwrite, args.format)
    except KeyboardInterrupt:
        if partial is None or not (partial / RUN_FILE).is_file():
            raise
        if resume is None and not any(partial.glob("chunk-*.npz")):
            _leave_no_trace(partial, out, created, cfg)  # nothing finished: nothing to keep
            raise
        print(f"interrupted: {_kept(partial, settings)} kept in {partial}; continue with: "
              f"ascent montecarlo --resume {out}", file=sys.stderr)
        return 130
    except ChunkWriteError as exc:
        raise ConfigError(f"--out {out}: cannot write {exc.path} ({exc.reason}); the "
                          f"{exc.kept_samples} samples finished before it are kept in "
                          f"{exc.folder}: free space, then continue with: ascent montecarlo "
                          f"--resume {out}") from None
    except Exception:
        if partial is not None and not any(partial.glob("chunk-*.npz")):
            _leave_no_trace(partial, out, created, cfg)  # a bad setting found by the run
        raise
    if args.json:
        print(json.dumps(mc.summary, indent=2))
    else:
        _print_montecarlo(mc.summary)
    return 0


def _leave_no_trace(partial: Path, out: Path | None, created: bool, cfg: Any) -> None:
    """A run that ends before any chunk finished keeps nothing: its partial folder goes, and
    --out too where this run created it."""
    ChunkStore(partial, {}, cfg).remove()
    if created and out is not None and out.is_dir() and not any(out.iterdir()):
        out.rmdir()


def _resumed(args: argparse.Namespace, resume: Path) -> tuple[Any, dict[str, Any], Path, bool]:
    """The configuration and settings of the run kept in ``resume``, checked against the
    flags given."""
    defaults = args.run_flag_defaults
    given = [flag for flag, name in RUN_FLAGS if getattr(args, name) != defaults[name]]
    if given:
        raise ConfigError(f"--resume continues the stored run with its own settings: drop "
                          f"{', '.join(given)}")
    if args.out is not None and args.out != resume:
        raise ConfigError("--resume DIR continues the run in DIR and writes there: drop --out")
    partial = resume / PARTIAL
    if not (partial / RUN_FILE).is_file():
        raise ConfigError(f"--resume {resume}: no unfinished Monte Carlo there (a run with "
                          "--out DIR keeps its finished chunks there until its results are "
                          "written)")
    run = stored_run(partial)
    return run.config, run.settings, resume, (partial / OVERWRITE_MARK).is_file()


def _kept(partial: Path, settings: dict[str, Any]) -> str:
    """'3 of 8 finished chunks', as the folder holds them."""
    chunks = math.ceil(settings["samples"] / settings["chunk_size"])
    found = len(list(partial.glob("chunk-*.npz")))
    return f"{found} of {chunks} finished chunk{'s' if chunks != 1 else ''}"


def _write_results(mc: Any, cfg: Any, out: Path, partial: Path, overwrite: bool,
                   samples_format: str) -> None:
    """The run's files into --out, all or nothing; then the kept chunks go. A write error
    names the file and keeps the chunks, from which --resume writes the results again."""
    drawn = drawn_histories(mc, cfg)
    staged = OutputFolder(out, overwrite=overwrite)
    try:
        with staged as folder:
            write_montecarlo_outputs(mc, cfg, folder, drawn, samples_format)
    except OSError as exc:
        name = Path(exc.filename).name if exc.filename else "a result file"
        raise ConfigError(f"--out {out}: cannot write {name} ({exc.strerror or exc}); no "
                          f"result was written and the run's finished chunks are kept in "
                          f"{partial}: free space, then: ascent montecarlo --resume {out}") \
            from None
    ChunkStore(partial, {}, cfg).remove()
    say_written(out, staged.written, staged.kept)


def _print_montecarlo(summary: dict[str, Any]) -> None:
    design = (", ".join(f"{k} = {v:g}" for k, v in summary["design"].items())
              or "no design variables")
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
    plane = (f", plane {tol['inclination_deg']:g} deg" if success.get("plane") else "")
    console.print(f"reached the target (ok, within {tol['altitude_m']:g} m, "
                  f"{tol['speed_mps']:g} m/s, {tol['flight_path_angle_deg']:g} deg{plane}): "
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
    guidance = summary.get("guidance")
    if guidance is not None:
        console.print(f"guidance: {guidance['cycles_mean']:.0f} cycles a flight on average; "
                      f"{guidance['flights_with_clipped_cycles']} flights with clipped cycles "
                      f"(at most {guidance['clipped_cycles_max']}), "
                      f"{guidance['flights_with_unconverged_cycles']} with unconverged "
                      f"time-to-go (at most {guidance['unconverged_cycles_max']})"
                      + (f", {guidance['flights_with_held_cycles']} with cycles held across "
                         f"an off-nominal staging (at most {guidance['held_cycles_max']})"
                         if guidance.get("flights_with_held_cycles") else ""))
    loads = summary.get("loads")
    if loads is not None and loads["max_dynamic_pressure_pa"] is not None:
        q, qa = loads["max_dynamic_pressure_pa"], loads["max_q_alpha_kpa_deg"]
        console.print(f"loads: max q {q['max'] / 1e3:.2f} kPa (99th percentile "
                      f"{q['p99'] / 1e3:.2f}), max q|alpha| {qa['max']:.1f} kPa deg "
                      f"(99th percentile {qa['p99']:.1f}), max |alpha| "
                      f"{loads['max_angle_of_attack_deg']['max']:.2f} deg, max pitch rate "
                      f"{loads['max_attitude_rate_dps']['max']:.2f} deg/s")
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
