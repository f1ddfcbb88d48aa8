"""``ascent optimize``."""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from robust_ascent.api.runs import study_overridden
from robust_ascent.cli.common import load_cli_config, say_written
from robust_ascent.cli.progress import GenerationProgressBar
from robust_ascent.errors import ConfigError, RobustAscentError
from robust_ascent.guidance import law_named, law_of
from robust_ascent.optimize import load_study, optimize
from robust_ascent.optimize.checkpoint import (
    CHECKPOINT,
    CHECKPOINT_ARRAYS,
    OLD_CHECKPOINT,
    CheckpointWriteError,
    old_checkpoint_message,
)
from robust_ascent.report.optimize import write_optimization_outputs
from robust_ascent.report.output import (
    check_output_folder,
    clear_previous_outputs,
    record_outputs,
)
from robust_ascent.studies.bound import casadi_available, design_bound


def cmd_optimize(args: argparse.Namespace) -> int:
    if args.resume is not None:
        given = [flag for flag, value in (("--config", args.config), ("--study", args.study),
                                          ("--generations", args.generations),
                                          ("--population", args.population),
                                          ("--samples", args.samples), ("--seed", args.seed),
                                          ("--algorithm", args.algorithm),
                                          ("--constraints", args.constraints),
                                          ("--mode", args.mode), ("--law", args.law),
                                          ("--vehicle", args.vehicle),
                                          ("--overwrite", args.overwrite or None))
                 if value is not None]
        if given:
            raise ConfigError(f"--resume continues the stored run: drop {', '.join(given)}")
        study = None
        cfg = None
        total = None
    else:
        cfg = load_cli_config(args)
        study = study_overridden(load_study(args.study), generations=args.generations,
                                 population=args.population, samples=args.samples,
                                 seed=args.seed, constraints=args.constraints)
        total = study.algorithm.generations
    if args.bound and args.resume is not None:
        raise ConfigError("--bound applies to a new run: drop --resume, or solve the bound with "
                          "ascent optimal --max-q ... --max-q-alpha ...")
    if args.bound and not casadi_available():
        raise ConfigError("--bound needs CasADi: pip install 'robust-ascent[optimal]'")
    if args.out is not None and args.resume is not None and args.out != args.resume:
        raise ConfigError("--resume DIR continues the run in DIR and writes there: drop --out")
    out = args.out if args.out is not None else args.resume
    if args.resume is not None:
        if not (args.resume / CHECKPOINT).is_file() and (args.resume / OLD_CHECKPOINT).exists():
            raise ConfigError(old_checkpoint_message(args.resume))
        if not (args.resume / CHECKPOINT).is_file():
            raise ConfigError(f"--resume {args.resume}: no {CHECKPOINT} there (start a run "
                              "with --out DIR to keep one)")
    elif out is not None:
        if (Path(out) / CHECKPOINT).is_file() and not args.overwrite:
            raise ConfigError(f"--out {out}: holds a checkpoint of a run: continue it with "
                              f"--resume {out}, or give --overwrite to start afresh")
        check_output_folder(out, overwrite=args.overwrite, label="--out",
                            overwrite_hint="give --overwrite")
        if args.overwrite:  # this run starts afresh: nothing of the earlier one stays
            clear_previous_outputs(Path(out))
            for name in (CHECKPOINT, CHECKPOINT_ARRAYS, OLD_CHECKPOINT):
                (Path(out) / name).unlink(missing_ok=True)
    elif args.overwrite:
        raise ConfigError("--overwrite applies to the results in --out: give --out DIR")
    mode = args.mode or "deterministic"
    algorithm = args.algorithm or ("nsga2" if mode == "pareto" else "ga")
    try:
        with GenerationProgressBar(total, enabled=not args.no_progress) as update:
            result = optimize(cfg, study, mode, algorithm, out=out, resume=args.resume,
                              polish=args.polish, progress=update)
    except CheckpointWriteError as exc:
        kept = (f"the checkpoint of generation {exc.kept_generation} is kept in {out}: free "
                f"space, then: ascent optimize --resume {out}" if exc.kept_generation else
                "no checkpoint was kept (this was the first): free space, then start again")
        raise ConfigError(f"--out {out}: cannot write {exc.path} ({exc.reason}); "
                          f"{kept}") from None
    if args.bound:
        _add_bound(result, cfg, args.no_progress or args.json)
    if out is not None:
        try:
            names = write_optimization_outputs(result, Path(out))
            names += [CHECKPOINT, CHECKPOINT_ARRAYS]
            record_outputs(Path(out), names, overwrite=args.overwrite)
        except OSError as exc:
            name = Path(exc.filename).name if exc.filename else "a result file"
            kept = (f"the checkpoint of generation {len(result.history)} is kept there: free "
                    f"space, then: ascent optimize --resume {out} (it writes the results "
                    "again)" if (Path(out) / CHECKPOINT).is_file() else "free space and run "
                    "again")
            raise ConfigError(f"--out {out}: cannot write {name} "
                              f"({exc.strerror or exc}); {kept}") from None
        say_written(out, sorted(names))
    if result.extra.get("finished_before_resume"):  # after the files: an error is one line
        print(f"the run in {args.resume} had already finished: its result is shown again",
              file=sys.stderr)
    elif out is None and not result.interrupted:
        print("nothing was saved: give --out DIR to keep the result, figures and a checkpoint "
              "to resume from", file=sys.stderr)
    if args.json:
        print(json.dumps(result.as_json(), indent=2))
    else:
        _print_optimization(result)
    if result.extra.get("bound", {}).get("status") == "interrupted":
        print("the optimal-control bound was interrupted: its last mesh's mass is shown",
              file=sys.stderr)
        return 130
    polish = result.polish or {}
    if polish.get("interrupted"):
        print(f"polish interrupted after {polish['evaluations']} evaluations: the best design "
              "so far shown", file=sys.stderr)
        return 130
    if result.interrupted:
        where = f"; continue with --resume {out}" if out is not None else ""
        print(f"interrupted after generation {len(result.history)}: best so far shown{where}",
              file=sys.stderr)
        return 130
    return 0


def _add_bound(result: Any, cfg: Any, quiet: bool) -> None:
    """The optimal-control bound under the best design's own loads, into the result."""
    if result.interrupted or not result.best:
        return
    law = law_of(cfg)
    design = [result.best[name] for name in law.design_names]
    if not quiet:
        print("solving the optimal-control bound under the best design's loads ...",
              file=sys.stderr)
    try:
        result.extra["bound"] = design_bound(cfg, design)
    except RobustAscentError as exc:  # the optimisation's result stands without it
        result.extra["bound"] = {"error": str(exc)}


def _print_front(result: Any) -> None:
    """The non-dominated set, best mass first, the eq. (15) pick starred."""
    front = result.front
    names = law_named(result.extra.get("law", "paper")).design_names
    best = result.weighted_sum_best
    feasible = sum(p["feasible"] for p in front)
    table = Table(title=f"Pareto front: {len(front)} designs, {feasible} feasible "
                  "(* = the eq. (15) weighted-sum optimum shown above)")
    for name in names:
        table.add_column(name, justify="right")
    reliability = result.extra.get("reliability")
    table.add_column("mean m_f (t)" if reliability else "m_f (t)", justify="right")
    table.add_column("P(success)" if reliability else "σ(h_f) (m)", justify="right")
    table.add_column("violation", justify="right")
    table.add_column("", justify="left")
    shown = front if len(front) <= 20 else front[:: max(len(front) // 20, 1)]
    for p in shown:
        starred = best is not None and all(p[n] == best[n] for n in names)
        spread = (f"{p['success_fraction']:.1%}" if reliability else
                  "—" if p["altitude_std_m"] is None else f"{p['altitude_std_m']:.1f}")
        mass = p["mass_mean_kg"] if reliability else p["final_mass_kg"]
        table.add_row(*(f"{p[n]:.3f}" for n in names), f"{mass / 1e3:.2f}", spread,
                      f"{p['violation']:.3g}", "*" if starred else "")
    Console(highlight=False).print(table)
    if len(shown) < len(front):
        print(f"(every {ordinal(len(front) // len(shown))} design shown; all are in front.csv "
              "with --out)")
    if best is not None and not best["feasible"]:
        print("no design of the front meets the tolerances: "
              + ("the starred one has the best eq. (15) score on the penalised objectives, "
                 "so it may give up mass and spread for a smaller violation"
                 if result.extra.get("penalty") else
                 "the starred one has the best eq. (15) score, its violation not counted"),
              file=sys.stderr)


def ordinal(n: int) -> str:
    """1st, 2nd, 3rd, 4th, ..., 11th, 12th, 13th, ..., 21st."""
    suffix = "th" if n % 100 in (11, 12, 13) else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


READABLE_OBJECTIVES = {
    "-m_f [t]": ("final mass (t)", -1.0),
    "-mean m_f [t]": ("mean final mass (t)", -1.0),
    "sigma(h_f) [m]": ("σ(h_f) (m)", 1.0),
    "-P(success)": ("P(success)", -1.0),
    "-P(success) (mean mass breaks ties)": ("P(success), mean mass breaking ties", -1.0),
}
"""The optimiser's objectives, minimised (a mass or a probability as its negative), by the
name a reader knows them by and the sign that makes them read as such."""
PENALISED = ", penalised by the violation"


def objective_rows(label: str, objective: float | list[float]) -> list[tuple[str, str]]:
    """(name, value) rows of the objective(s) the optimiser minimised, told as what they
    are: the final mass as a positive number in t, maximised; a spread, minimised."""
    values = objective if isinstance(objective, list) else [objective]
    penalised = label.endswith(PENALISED)
    bare = label.removesuffix(PENALISED)
    names = (bare[1:-1].split(", ") if len(values) > 1 and bare.startswith("(")
             else [bare])
    margin = re.fullmatch(r"-\(mean m_f - (\S+) sigma\(m_f\)\) \[t\]", bare)
    if len(names) != len(values):
        names = [label] * len(values)
    rows = []
    for i, (name, value) in enumerate(zip(names, values, strict=True)):
        if margin is not None:
            readable, sign = f"mean final mass - {margin[1]} σ(m_f) (t)", -1.0
        else:
            readable, sign = READABLE_OBJECTIVES.get(name, (name, 1.0))
        aim = "maximised" if sign < 0 else "minimised"
        number = f"{sign * value:.1%}" if readable.startswith("P(") else f"{sign * value:.6g}"
        which = f"objective {i + 1}" if len(values) > 1 else "objective"
        rows.append((f"{which}: {readable}, {aim}" + (" (penalised)" if penalised else ""),
                     number))
    return rows


def _print_optimization(result: Any) -> None:
    best = result.best
    table = Table(title=f"{result.mode} optimisation ({result.algorithm}, seed {result.seed}): "
                  f"{result.evaluations} evaluations, {result.trajectories:,} trajectories, "
                  f"{result.wall_time_s:.1f} s")
    table.add_column("quantity")
    table.add_column("best design", justify="right")

    for variable in law_named(result.extra.get("law", "paper")).variables:
        table.add_row(f"{variable.name.rsplit('_', 1)[0]} ({variable.unit})",
                      f"{best[variable.name]:.3f}")
    table.add_row("final mass (kg)", f"{best['final_mass_kg']:,.1f}")
    for label, value in objective_rows(result.extra.get("objective_label", ""),
                                       best["objective"]):
        table.add_row(escape(label), value)  # escape: "[t]" is not rich markup
    table.add_row("feasible", "yes" if best["feasible"] else
                  f"no (violation {best.get('violation', float('nan')):.3g})")
    if best.get("depleted"):
        table.add_row("status", "depleted (cut-off not reached)")
    if "reached" in best:
        tol = best["tolerances"]
        table.add_row("nominal flight reached the target",
                      f"{'yes' if best['reached'] else 'no'} (within {tol['altitude_m']:g} m, "
                      f"{tol['speed_mps']:g} m/s, {tol['flight_path_angle_deg']:g} deg)")
    table.add_row("miss: altitude (m)", f"{best['miss']['altitude_m']:+.1f}")
    table.add_row("miss: speed (m/s)", f"{best['miss']['speed_mps']:+.2f}")
    table.add_row("miss: flight-path angle (deg)", f"{best['miss']['flight_path_angle_deg']:+.3f}")
    if best.get("success_fraction") is not None:
        table.add_row("P(success), samples", f"{best['success_fraction']:.1%}")
        table.add_row("mean final mass (kg)", f"{best['mass_mean_kg']:,.1f}")
    if best.get("altitude_std_m") is not None:
        table.add_row("σ(h_f) (m)", f"{best['altitude_std_m']:.1f}")
        table.add_row("mean |h_f - target| (m)", f"{best['mean_abs_altitude_dev_m']:.1f}")
    Console(highlight=False).print(table)
    bound = result.extra.get("bound")
    if bound is not None and "error" in bound:
        print(f"optimal-control bound not solved: {bound['error']}")
    elif bound is not None:
        limits = bound["limits"]
        print(f"optimal-control bound under the best design's loads (q <= "
              f"{limits['max_dynamic_pressure_kpa']:.2f} kPa, q|alpha| <= "
              f"{limits['max_q_alpha_kpa_deg']:.1f} kPa deg): {bound['final_mass_kg']:,.1f} kg "
              f"({bound['status']}, {bound['solve_s']:.0f} s); the best design's gap to it "
              f"{bound['gap_kg']:+,.1f} kg"
              + ("" if bound["design_reached"] else
                 " (the design misses the target: its mass is not mass in orbit)"))
    if result.front is not None:
        _print_front(result)
        if len(result.front) == 1 and not best["feasible"] and not result.extra.get("penalty"):
            print("no design met the tolerances, so feasibility-first ranking leaves only the "
                  "least-infeasible design: use --constraints penalty or wider tolerances")
