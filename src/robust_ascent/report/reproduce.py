"""Artifacts of ``ascent reproduce``: Table 3 (Markdown, CSV, JSON), the paper's own Table 3
designs flown on this model (table3_paper_designs.*), the closed-loop designs
(table_guided.*), the verdicts (claims.json), the Sobol indices (sensitivity.json), the
paper's Figures 6-15 with the final altitude and speed histograms, run.toml, and a
self-contained report (report.md and report.html with embedded figures).

The rows and verdicts are the study's (studies.tables, studies.verdicts, kept on the
Reproduction); the modules here format them: report.paper_tables, report.paper_figures,
report.prose and report.document. Speeds and flight-path angles are in the target's frame
(``mission.target.velocity_frame``) throughout; a miss is achieved minus target.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from robust_ascent.report.document import markdown, page_html, report_sections
from robust_ascent.report.paper_figures import write_figures
from robust_ascent.report.paper_tables import write_tables
from robust_ascent.report.prose import title
from robust_ascent.studies.reproduce import run_file_text
from robust_ascent.studies.results import Reproduction


def write_reproduction(rep: Reproduction, folder: Path, original_study: Any,
                       destination: str | Path | None = None) -> None:
    """Write every artifact into ``folder``. ``original_study`` is the study as given (before
    a --quick reduction), for run.toml; ``destination`` is where the folder will be
    (``--out``), for the repeat command the report prints; by default it is read from the
    run's command line."""
    tick = time.perf_counter()
    write_tables(rep, folder)
    (folder / "claims.json").write_text(json.dumps(rep.all_claims, indent=2) + "\n")
    if rep.guided is not None:
        sobol = {name: result.as_json() for name, result in rep.guided.sensitivity.items()}
        (folder / "sensitivity.json").write_text(json.dumps(sobol, indent=2) + "\n")
    write_figures(rep, folder)
    (folder / "run.toml").write_text(run_file_text(rep.config, original_study, rep.settings))
    written_s = time.perf_counter() - tick
    text = markdown(report_sections(rep, destination, written_s))
    (folder / "report.md").write_text(text)
    (folder / "report.html").write_text(page_html(text, folder, title(rep)))
