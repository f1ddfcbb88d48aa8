"""The ``ascent`` command. Thin: parse, call the API, print.

Input errors print one line, ``error: ...``, to stderr and exit with status 2; a worker's
failure exits with 1; Ctrl-C with 130.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from robust_ascent.cli.common import EXIT_USAGE, Parser, parse_design
from robust_ascent.cli.montecarlo import RUN_FLAGS, cmd_montecarlo
from robust_ascent.cli.optimal import cmd_optimal
from robust_ascent.cli.optimize import cmd_optimize
from robust_ascent.cli.reproduce import cmd_reproduce
from robust_ascent.cli.sensitivity import cmd_sensitivity
from robust_ascent.cli.simulate import cmd_config, cmd_simulate, cmd_study
from robust_ascent.config.io import PACKAGED_VEHICLES, printable
from robust_ascent.config.models import METHODS
from robust_ascent.derived import OUTPUTS, check_outputs
from robust_ascent.errors import ArgumentError, ExecutionError, RobustAscentError
from robust_ascent.guidance import LAWS
from robust_ascent.report.montecarlo import SAMPLE_FORMATS
from robust_ascent.version import __version__

__all__ = ["build_parser", "main", "parse_design"]

LAW_LIST = " | ".join(LAWS)


def path_argument(text: str) -> Path:
    """A file or folder name the system can take (no part over 255 bytes, no NUL)."""
    path = Path(text)
    if "\0" in text:
        raise argparse.ArgumentTypeError("a path cannot hold a NUL character")
    if any(len(part.encode(errors="surrogateescape")) > 255 for part in path.parts):
        raise argparse.ArgumentTypeError("a file or folder name is longer than 255 bytes")
    if len(text.encode(errors="surrogateescape")) > 3800:
        raise argparse.ArgumentTypeError("the path is longer than 3800 bytes")
    return path


def out_folder(text: str) -> Path:
    """--out / --resume: a folder name; an empty one would mean the current directory."""
    if not text.strip():
        raise argparse.ArgumentTypeError("give a folder name (an empty one would write into "
                                         "the current directory)")
    return path_argument(text)


VEHICLES = " | ".join(PACKAGED_VEHICLES)
NO_PROGRESS = "no progress on stderr (a bar on a terminal, else a line every 5 s)"
DESCRIPTIONS = {
    "config": (
        "Show a packaged configuration (vehicle, mission, Earth, numerics, uncertainty) as TOML "
        "to start your own from, or check one."),
    "simulate": (
        "Fly one design of the guidance law on the nominal vehicle and print the terminal state, "
        "the misses of the target and the orbit reached."),
    "montecarlo": (
        "Fly one design under the configuration's uncertainty (Table 1 by default) and report the "
        "dispersion, the probability of reaching the target, the propellant reserve and, on "
        "request, the payload capability."),
    "sensitivity": (
        "Sobol first-order and total indices of each uncertain parameter on the final altitude, "
        "speed, mass and propellant (SALib, Saltelli sampling)."),
    "optimize": (
        "Find the design that maximises the final mass (deterministic), trades mass against "
        "dispersion or reliability (robust), or the Pareto front of both."),
    "optimal": (
        "The optimal ascent of the configured vehicle to its target by multi-phase direct "
        "collocation (CasADi and IPOPT): the most final mass any guidance could reach, the "
        "path limits of the [optimal] table (or these flags) held, or, for a target out of "
        "reach, the largest speed the vehicle reaches. Needs the 'optimal' extra."),
    "reproduce": (
        "The paper's study end to end: basic design, deterministic and robust optima, Monte Carlo "
        "of each, the closed-loop extension, with a report (report.html) and run.toml to repeat "
        "it."),
}


def _add_out(command: argparse.ArgumentParser, what: str) -> None:
    """--out FOLDER and --overwrite, as every writing command takes them."""
    command.add_argument("--out", type=out_folder, help=what)
    command.add_argument("--overwrite", action="store_true",
                         help="replace the results already in --out")


def _add_executor(command: argparse.ArgumentParser, items: str, scheduler_help: str) -> None:
    """Where the batches run (executors.make_executor) and how many ``items`` per task."""
    command.add_argument("--executor", default="threads", help="threads | processes | dask")
    command.add_argument("--workers", type=int, help="threads or worker processes (all cores)")
    command.add_argument("--scheduler", metavar="ADDRESS", help=scheduler_help)
    command.add_argument("--chunk", type=int, default=10_000, help=f"{items} per task (10000)")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="ascent",
        description="Robust optimum ascent trajectories of a satellite launch vehicle.",
    )

    parser.add_argument("--version", action="version", version=f"ascent {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    commands.required = True

    config = commands.add_parser(
        "config", help="show or check configuration files",
        description=DESCRIPTIONS["config"])
    config_commands = config.add_subparsers(dest="config_command", metavar="ACTION",
                                            parser_class=Parser)
    config_commands.required = True
    show = config_commands.add_parser("show", help="print a packaged configuration (TOML)",
                                      description="print a packaged configuration (TOML)")
    show.add_argument("--vehicle", help=f"packaged vehicle: {VEHICLES} (paper-slv)")
    check = config_commands.add_parser(
        "check", help="validate a configuration file (or a study file)",
        description="validate a configuration file, or a study file (told apart by their "
        "tables), and say what it describes")
    check.add_argument("file", type=path_argument)

    study = commands.add_parser("study", help="show or check study files (what optimize does)",
                                description="show or check study files (what optimize does)")
    study_commands = study.add_subparsers(dest="study_command", metavar="ACTION",
                                          parser_class=Parser)
    study_commands.required = True
    study_commands.add_parser("show", help="print a commented study file of the defaults",
                              description="print a commented study file holding every "
                              "setting at its default (the paper's)")
    study_check = study_commands.add_parser("check", help="validate a study file",
                                            description="validate a study file")
    study_check.add_argument("file", type=path_argument)

    sim = commands.add_parser(
        "simulate", help="fly one design; print terminal state and orbit",
        description=DESCRIPTIONS["simulate"])
    sim.add_argument("--config", type=path_argument,
                     help="vehicle/mission TOML (default: the paper's)")
    sim.add_argument("--vehicle", help=f"packaged vehicle instead of --config: {VEHICLES}")
    sim.add_argument("--law", help=f"guidance law (overrides the config's): {LAW_LIST}")
    sim.add_argument("--design", metavar="V1,V2,...",
                     help="design: the law's variables in order, or NAME=VALUE,... "
                     "(default: the law's basic design; paper: t1,tf,theta1)")
    sim.add_argument("--method", choices=list(METHODS),
                     help="integrator (overrides numerics.method): adaptive Dormand-Prince "
                     "5(4), or fixed-step RK4")
    sim.add_argument("--step", type=float,
                     help="fly fixed-step RK4 with this step, s (default: the config's method)")
    sim.add_argument("--study", type=path_argument,
                     help="study TOML whose tolerances say whether the target was reached "
                     "(default: the config's [mission.tolerances])")
    sim.add_argument("--outputs", type=output_names, default=(), metavar="NAME,...",
                     help="derived outputs to report (its 'outputs'): all, or of "
                     f"{', '.join(OUTPUTS)}")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    _add_out(sim, "folder for the time history (CSV) and a figure")

    mc = commands.add_parser(
        "montecarlo", help="fly one design under sampled uncertainty",
        description=DESCRIPTIONS["montecarlo"])
    mc.add_argument("--config", type=path_argument, help="vehicle/mission/uncertainty TOML")
    mc.add_argument("--vehicle", help=f"packaged vehicle instead of --config: {VEHICLES}")
    mc.add_argument("--law", help=f"guidance law (overrides the config's): {LAW_LIST}")
    mc.add_argument("--design", metavar="V1,V2,...",
                    help="design: the law's variables in order, or NAME=VALUE,... "
                    "(default: the law's basic design; paper: t1,tf,theta1)")
    mc.add_argument("--study", type=path_argument,
                    help="study TOML whose tolerances define success (default: the config's "
                    "[mission.tolerances])")
    mc.add_argument("--probability", type=float, default=0.99865,
                    help="probability of the reserve and payload capability (0.99865)")
    mc.add_argument("--payload-search", action="store_true",
                    help="find the largest added payload reaching the target with that "
                    "probability (on the same samples)")
    mc.add_argument("--samples", type=int, default=1000, help="number of samples (1000)")
    mc.add_argument("--sampler", default="mc", help="mc | lhs | sobol (mc)")
    mc.add_argument("--seed", type=int, default=0, help="random seed (0)")
    _add_executor(mc, "samples", "Dask scheduler address (default: start a LocalCluster)")
    mc.add_argument("--stop-ci-width", type=float, metavar="METRES",
                    help="stop once the 95%% interval of sigma(h_f) is narrower than this")
    mc.add_argument("--outputs", type=output_names, default=(), metavar="NAME,...",
                    help="derived per-sample outputs to record in samples.npz: all, or of "
                    f"{', '.join(OUTPUTS)}")
    mc.add_argument("--format", choices=SAMPLE_FORMATS, default="npz",
                    help="how --out writes the per-sample table: samples.npz, or "
                    "samples.parquet (needs pyarrow: pip install 'robust-ascent[parquet]')")
    mc.add_argument("--json", action="store_true", help="print one JSON object")
    _add_out(mc, "folder for samples, summary and figures (finished chunks are kept there "
             "until the end)")
    mc.add_argument("--resume", type=out_folder, metavar="DIR",
                    help="go on with the interrupted run in DIR (its own settings)")
    mc.add_argument("--no-progress", action="store_true", help=NO_PROGRESS)
    # what --resume compares the run-setting flags against: the defaults just declared
    mc.set_defaults(run_flag_defaults={name: mc.get_default(name) for _, name in RUN_FLAGS})

    se = commands.add_parser(
        "sensitivity", help="Sobol indices of each uncertain parameter (SALib)",
        description=DESCRIPTIONS["sensitivity"])
    se.add_argument("--config", type=path_argument, help="vehicle/mission/uncertainty TOML")
    se.add_argument("--vehicle", help=f"packaged vehicle instead of --config: {VEHICLES}")
    se.add_argument("--law", help=f"guidance law (overrides the config's): {LAW_LIST}")
    se.add_argument("--design", metavar="V1,V2,...",
                    help="design: the law's variables in order, or NAME=VALUE,...")
    se.add_argument("--samples", type=int, default=1024,
                    help="Saltelli base samples N, a power of 2; N (d + 2) flights (1024)")
    se.add_argument("--seed", type=int, default=0, help="random seed (0)")
    _add_executor(se, "flights", "Dask scheduler address")
    se.add_argument("--json", action="store_true", help="print one JSON object")
    _add_out(se, "folder for sensitivity.json and a bar chart")
    se.add_argument("--no-progress", action="store_true", help=NO_PROGRESS)

    op = commands.add_parser(
        "optimize", help="deterministic, robust or Pareto optimisation",
        description=DESCRIPTIONS["optimize"])
    op.add_argument("--mode", help="deterministic | robust | pareto (deterministic)")
    op.add_argument("--config", type=path_argument, help="vehicle/mission/uncertainty TOML")
    op.add_argument("--vehicle", help=f"packaged vehicle instead of --config: {VEHICLES}")
    op.add_argument("--law", help=f"guidance law (overrides the config's): {LAW_LIST}")
    op.add_argument("--study", type=path_argument,
                    help="study TOML (default: the paper's settings)")
    op.add_argument("--algorithm", help="ga | de | nsga2 (default: ga; nsga2 for pareto)")
    op.add_argument("--generations", type=int, help="generations (study: 100)")
    op.add_argument("--population", type=int, help="population size (study: 50)")
    op.add_argument("--samples", type=int, help="uncertainty samples per design (study: 100)")
    op.add_argument("--seed", type=int, help="random seed (study: 0)")
    op.add_argument("--constraints", help="feasibility | penalty (study: feasibility)")
    op.add_argument("--polish", action="store_true",
                    help="a batched pattern search from the best design (study: "
                         "polish_evaluations)")
    op.add_argument("--bound", action="store_true",
                    help="also solve the optimal control under the best design's peak q and "
                         "q|alpha| and state its gap (needs robust-ascent[optimal])")
    op.add_argument("--json", action="store_true", help="print one JSON object")
    _add_out(op, "folder for checkpoints, result and figures")
    op.add_argument("--resume", type=out_folder, metavar="DIR", help="continue the run in DIR")
    op.add_argument("--no-progress", action="store_true", help=NO_PROGRESS)

    ot = commands.add_parser(
        "optimal", help="the optimal ascent (direct collocation): the upper bound",
        description=DESCRIPTIONS["optimal"])
    ot.add_argument("--config", type=path_argument, help="vehicle/mission TOML")
    ot.add_argument("--vehicle", help=f"packaged vehicle instead of --config: {VEHICLES}")
    ot.add_argument("--max-alpha", type=float, metavar="DEG",
                    help="angle of attack at most this (optimal.max_alpha_deg)")
    ot.add_argument("--max-q", type=float, metavar="KPA",
                    help="dynamic pressure at most this (optimal.max_dynamic_pressure_kpa)")
    ot.add_argument("--max-q-alpha", type=float, metavar="KPA_DEG",
                    help="q |alpha| at most this (optimal.max_q_alpha_kpa_deg)")
    ot.add_argument("--max-axial", type=float, metavar="G",
                    help="axial acceleration at most this (optimal.max_axial_g)")
    ot.add_argument("--intervals", type=int, help="mesh intervals of the first mesh (40)")
    ot.add_argument("--mass-tolerance", type=float, metavar="KG",
                    help="refine the mesh until the final mass moves by less than this "
                    "(optimal.mass_tolerance_kg, 1)")
    ot.add_argument("--speed-frame", choices=("inertial", "relative"),
                    help="the frame of the target speed (overrides the config's)")
    ot.add_argument("--json", action="store_true", help="print one JSON object")
    _add_out(ot, "folder for optimal.json, history.csv and a figure")
    ot.add_argument("--no-progress", action="store_true", help="no mesh lines on stderr")

    rp = commands.add_parser(
        "reproduce", help="the paper's study end to end, with a report",
        description=DESCRIPTIONS["reproduce"])
    rp.add_argument("--config", type=path_argument, help="vehicle/mission/uncertainty TOML")
    rp.add_argument("--samples", type=int,
                    help="Monte Carlo samples per design (1000; 200 with --quick)")
    rp.add_argument("--seed", type=int, help="random seed (0)")
    rp.add_argument("--quick", action="store_true",
                    help="a small GA and 200 samples: a few minutes, not the paper's settings")
    rp.add_argument("--out", type=out_folder, default=Path("results"),
                    help="folder for the report and artifacts (results)")
    rp.add_argument("--overwrite", action="store_true",
                    help="replace the results already in --out")
    rp.add_argument("--from", dest="from_file", type=path_argument, metavar="RUN_TOML",
                    help="repeat a run exactly from its run.toml")
    rp.add_argument("--no-progress", action="store_true", help=NO_PROGRESS)
    return parser


FLAGS = {"chunk_size": "--chunk", "stop_ci_width_m": "--stop-ci-width"}
"""The flags whose names are not their argument's (``flag_of``)."""


def output_names(text: str) -> tuple[str, ...]:
    """--outputs 'a,b' -> ('a', 'b'), each checked (robust_ascent.derived)."""
    names = tuple(part.strip() for part in text.split(",") if part.strip())
    try:
        return check_outputs(names)
    except ArgumentError as exc:
        raise argparse.ArgumentTypeError(exc.rest) from None


def flag_of(argument: str) -> str:
    """The command line's flag of a library argument ('samples' -> '--samples')."""
    return FLAGS.get(argument, "--" + argument.replace("_", "-"))


def main(argv: list[str] | None = None) -> int:
    """Entry point: run a command; input errors become one line and exit status 2."""
    try:
        args, unknown = build_parser().parse_known_args(argv)
    except SystemExit as exc:  # --help, or a usage error already printed as one line
        return int(exc.code or 0)
    if unknown:
        # argparse leaves these to the top-level parser; name the subcommand's help instead
        prog = " ".join(["ascent", args.command, *(getattr(args, f"{args.command}_command", None)
                                                   or "").split()])
        print(f"error: unrecognized arguments: {printable(' '.join(unknown))} "
              f"(see '{prog} --help')", file=sys.stderr)
        return EXIT_USAGE
    handlers: dict[str, Any] = {
        "config": cmd_config, "simulate": cmd_simulate, "montecarlo": cmd_montecarlo,
        "optimize": cmd_optimize, "optimal": cmd_optimal, "reproduce": cmd_reproduce,
        "sensitivity": cmd_sensitivity, "study": cmd_study}
    try:
        code = handlers[args.command](args)
    except ExecutionError as exc:
        print(f"error: {printable(str(exc))}", file=sys.stderr)
        return 1
    except RobustAscentError as exc:
        text = exc.worded(flag_of) if isinstance(exc, ArgumentError) else str(exc)
        print(f"error: {printable(text)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a path given that the system refuses, met past the checks
        where = printable(str(exc.filename)[:200]) if exc.filename else "a file"
        print(f"error: {where}: {exc.strerror or type(exc).__name__}", file=sys.stderr)
        return EXIT_USAGE
    return int(code or 0)


if __name__ == "__main__":
    sys.exit(main())
