"""``ascent sensitivity``."""

from __future__ import annotations

import argparse
import json
import sys

from rich.console import Console
from rich.table import Table

from robust_ascent.cli.common import check_out, config_and_design, write_out
from robust_ascent.cli.progress import ProgressBar
from robust_ascent.report.sensitivity import write_sensitivity_outputs
from robust_ascent.studies.phrasing import number_text
from robust_ascent.studies.sensitivity import run_sensitivity


def cmd_sensitivity(args: argparse.Namespace) -> None:
    cfg, x = config_and_design(args)
    check_out(args)
    with ProgressBar(None, enabled=not args.no_progress) as update:
        result = run_sensitivity(cfg, x, samples=args.samples, seed=args.seed,
                                 executor=args.executor, workers=args.workers,
                                 scheduler=args.scheduler, chunk_size=args.chunk,
                                 progress=update)
    if args.out is not None:
        write_out(args, lambda folder: write_sensitivity_outputs(result, folder))
    if args.json:
        print(json.dumps(result.as_json(), indent=2))
        return
    design = ", ".join(f"{k} = {v:g}" for k, v in result.design.items())
    table = Table(title=f"Sobol indices, {result.law}: {design}; N = {result.base_samples}, "
                  f"{result.trajectories:,} flights, seed {result.seed} (S1 / ST, 95% +-)")
    table.add_column("parameter")
    for output in result.outputs:
        table.add_column(output, justify="right")
    for name in result.parameters:
        cells = []
        for data in result.outputs.values():
            cells.append(f"{number_text(data['S1'][name], '.3f')}±{data['S1_conf'][name]:.3f} / "
                         f"{number_text(data['ST'][name], '.3f')}±{data['ST_conf'][name]:.3f}")
        table.add_row(name, *cells)
    console = Console(width=None if sys.stdout.isatty() else 160, highlight=False)
    console.print(table)
    warned = False
    for output in result.outputs:
        issues = result.warnings(output)
        warned = warned or bool(issues)
        if result.dominance_resolved(output):
            console.print(f"{output}: dominated by {result.dominant(output)}")
        else:
            console.print(f"{output}: largest total index {result.dominant(output)}, not "
                          "resolved")
        for issue in issues:
            console.print(f"  warning: {issue}")
    if warned:
        console.print(f"indices at N = {result.base_samples} are not reliable: raise "
                      "--samples (the intervals shrink as 1/sqrt(N))")
    if result.failed:
        console.print(f"{result.failed} flights crashed, stalled or diverged (their outputs "
                      "were set to the mean of the others)")
