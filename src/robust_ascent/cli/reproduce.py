"""``ascent reproduce``."""

from __future__ import annotations

import argparse
import time

from robust_ascent.cli.common import check_out, write_out
from robust_ascent.cli.progress import StageProgress
from robust_ascent.config import load_config
from robust_ascent.errors import ConfigError
from robust_ascent.optimize import Study
from robust_ascent.report.reproduce import write_reproduction
from robust_ascent.studies.reproduce import (
    load_run_file,
    reproduction_settings,
    run_reproduction,
)


def cmd_reproduce(args: argparse.Namespace) -> None:
    begin = time.perf_counter()
    if args.from_file is not None:
        given = [flag for flag, value in (("--config", args.config), ("--samples", args.samples),
                                          ("--seed", args.seed), ("--quick", args.quick or None))
                 if value is not None]
        if given:
            raise ConfigError(f"--from repeats the stored run exactly: drop {', '.join(given)} "
                              "(or edit the run file)")
        cfg, study, settings = load_run_file(args.from_file)
    else:
        cfg = load_config(args.config)
        study = Study()
        settings = reproduction_settings(args.samples, args.seed, args.quick)
    check_out(args)
    with StageProgress(enabled=not args.no_progress) as progress:
        rep = run_reproduction(cfg, study, settings, stage=progress.stage,
                               advance=progress.advance)

    write_out(args, lambda folder: write_reproduction(rep, folder, study, args.out))
    print((args.out / "table3.md").read_text())
    print(f"report: {args.out / 'report.html'} (and report.md); "
          f"total wall time {time.perf_counter() - begin:.1f} s")
