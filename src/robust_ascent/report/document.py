"""The reproduction report as one list of sections, written twice: report.md (Markdown) and
report.html (self-contained, the figures embedded).

A section is (kind, content): "h1", "h2" and "p" take a line of Markdown, "ul" a list of
items, "table_md" a Markdown table, "claims" the verdicts (studies.verdicts) and "figures"
(file name, caption) pairs, a file name None for a figure not drawn (its caption says
why). The Markdown is built once; report.html is that Markdown
rendered by markdown-it-py (CommonMark with tables), its figures embedded as data URIs.
"""

from __future__ import annotations

import base64
import html
from collections.abc import MutableMapping, Sequence
from pathlib import Path
from typing import Any

from markdown_it import MarkdownIt
from markdown_it.renderer import RendererHTML
from markdown_it.rules_core import StateCore
from markdown_it.token import Token
from markdown_it.utils import OptionsDict

from robust_ascent.report.paper_figures import figure_entries
from robust_ascent.report.paper_tables import (
    PAPER_DESIGN_TABLE,
    bound_markdown,
    guided_markdown,
    paper_design_markdown,
    table3_markdown,
)
from robust_ascent.report.prose import (
    GUIDED_TEXT,
    PAPER_CITATION,
    bound_text,
    model_choices,
    run_items,
    sobol_text,
    summary_items,
    title,
    uncertainty_text,
    wall_time_table,
)
from robust_ascent.studies.phrasing import target_text, tolerance_text
from robust_ascent.studies.results import Reproduction


def report_sections(rep: Reproduction, destination: str | Path | None = None,
                    written_s: float = 0.0) -> list[tuple[str, Any]]:
    """The report's sections in order. ``destination`` is where the run's folder will be
    (for the repeat command), ``written_s`` the time (s) taken to write its files."""
    rows, paper_rows = rep.table3, rep.paper_table
    s = rep.study
    mc = rep.montecarlo["basic"]
    settings = rep.settings
    config = rep.config
    same = rep.optima_coincide
    frame = config.target.velocity_frame
    table_caption = (
        f"Table 3: this run's designs beside the paper's. Units are in the first column. "
        f"A miss is achieved − target (target {target_text(config)}; speed and flight-path "
        f"angle in the {frame} frame, the target's); feasible means every miss within "
        f"{tolerance_text(rep)}. sigma and the mean deviation are over {mc.samples} Monte "
        f"Carlo samples ({mc.sampler}, seed {mc.seed}); the paper's columns give what its "
        "Table 3 prints (— where it prints nothing).")
    infeasible = [r["design"] for r in rows if not r["feasible"]]
    if same:
        table_caption += (" The deterministic and robust optima coincide in this run (the same "
                          "design), so their columns are identical"
                          + ("; neither meets the target." if {"deterministic", "robust"}
                             <= set(infeasible) else "."))
    if infeasible:
        table_caption += (f" Not feasible: {', '.join(infeasible)}; a larger final mass of a "
                          "design that misses the target is not more mass in orbit.")
    paper_caption = (
        "The paper's own Table 3 designs (x = [t1, tf, theta1] as printed) flown on this "
        f"model, nominal and under the same {mc.samples} Monte Carlo samples as the designs "
        "above; miss = achieved − target as in Table 3. Beside Table 3's printed values these "
        "columns show what the model changes; beside this run's optima, what the optimisers "
        f"change. Also in {PAPER_DESIGN_TABLE}.md, .csv and .json.")
    sections: list[tuple[str, Any]] = [
        ("h1", title(rep)),
        ("p", f"This report reproduces the study of {PAPER_CITATION} on robust-ascent's model "
              "of its vehicle: the basic pitch program, the deterministic optimum (maximum "
              "final mass) and the robust optimum (eq. 15), each flown under the same Monte "
              "Carlo samples of the configured uncertainties (the paper's Table 1 by default), "
              "and the paper's own Table 3 designs flown on the same model and samples."),
        ("h2", "Summary"),
        ("ul", summary_items(rep)),
        ("h2", "What was run"),
        ("ul", run_items(rep, destination)),
        ("h2", "Settings"),
        ("ul", [
            f"GA: binary, population {s.algorithm.population}, {s.algorithm.generations} "
            f"generations, crossover {s.algorithm.crossover_probability}, mutation "
            f"{s.algorithm.mutation_probability}, seed {s.seed}"
            + (" (--quick reduction)" if settings.quick else ""),
            f"robust objective k1/m_f + k2 sigma_f with k1 = {s.robust.k1:g}, "
            f"k2 = {s.robust.k2:g} (m_f in t, sigma_f in m), {s.robust.samples} common samples "
            "per design",
            f"constraints: {s.constraints.handling}, tolerances "
            f"{s.constraints.tolerances.altitude_m:g} m, {s.constraints.tolerances.speed_mps:g} "
            f"m/s, {s.constraints.tolerances.flight_path_angle_deg:g} deg; velocity target "
            f"{frame}",
            f"Monte Carlo: {mc.samples} samples ({mc.sampler}, seed {mc.seed}) for every design, "
            f"the paper's designs included; uncertainties: {uncertainty_text(config)}",
        ]),
        ("p", "Wall time per stage (the numba warm-up, the first flights that compile the "
              "kernels or load them from numba's cache, is measured apart):"),
        ("table_md", wall_time_table(rep, written_s)),
        ("h2", "Table 3"),
        ("p", table_caption),
        ("table_md", table3_markdown(rows, config, s.constraints.tolerances, aligned=True)),
        ("h2", "The paper's designs flown on this model"),
        ("p", paper_caption),
        ("table_md", paper_design_markdown(paper_rows, config, s.constraints.tolerances)),
        ("h2", "The paper's claims against this run"),
        ("claims", rep.all_claims),
        ("h2", "Figures"),
        ("figures", figure_entries(rep)),
        ("h2", "Model choices and why results differ"),
        ("ul", model_choices(rep)),
    ]
    if rep.guided is not None:
        at = next(i for i, (kind, _) in enumerate(sections) if kind == "figures") - 1
        sections[at:at] = [("h2", "Beyond the paper: guidance that reaches orbit"),
                           ("p", GUIDED_TEXT), ("table_md", guided_markdown(rep.guided.table)),
                           ("p", sobol_text(rep.guided))]
        if rep.bound is not None:
            at += 4
            sections[at:at] = [("h2", "The optimal-control bound"),
                               ("p", bound_text(rep.bound))]
            if rep.bound.table:
                sections.insert(at + 2, ("table_md", bound_markdown(rep.bound)))
    return sections


def _plain(text: str) -> str:
    """Markdown-ish text without its marks (for alt texts)."""
    return text.replace("**", "").replace("`", "")


def markdown(sections: list[tuple[str, Any]]) -> str:
    """report.md: the sections as Markdown (a figure is its image, then its caption in
    italics; page_html renders it as a figure)."""
    out = []
    for kind, content in sections:
        if kind == "h1":
            out.append(f"# {content}\n")
        elif kind == "h2":
            out.append(f"## {content}\n")
        elif kind == "p":
            out.append(f"{content}\n")
        elif kind == "ul":
            out.append("\n".join(f"- {item}" for item in content) + "\n")
        elif kind == "table_md":
            out.append(content + "\n")
        elif kind == "claims":
            for c in content:
                verdict = "holds" if c["holds"] else "does not hold"
                out.append(f"- **{c['claim']}** Measured: {c['measured']} This claim "
                           f"**{verdict}**. {c['why']}".rstrip())
            out.append("")
        elif kind == "figures":  # a figure not drawn (name None) is its note alone
            out.append("\n".join(f"*{caption}*\n" if name is None else
                                 f"![{_plain(caption)}]({name})\n\n*{caption}*\n"
                                 for name, caption in content))
    return "\n".join(out)


STYLE = (
    "body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;"
    "line-height:1.4}"
    ".table-scroll{overflow-x:auto;max-width:100%;margin:1em 0}"
    "table{border-collapse:collapse;font-size:.85em}"
    "td,th{border:1px solid #ccc;padding:.2em .4em;text-align:right;white-space:nowrap}"
    "thead th{white-space:normal;vertical-align:bottom;text-align:center}"
    "th:first-child,td:first-child{text-align:left;white-space:normal;min-width:8em}"
    "code{background:#f3f3f3;padding:0 .2em;overflow-wrap:anywhere}"
    "img{max-width:100%;height:auto}figure{margin:1.5em 0}"
    "figcaption{font-size:.9em;color:#333}tbody th{font-weight:normal}"
    "@media print{body{max-width:none;margin:0;padding:0;font-size:10pt}"
    ".table-scroll{overflow:visible}table{font-size:8pt;break-inside:avoid}"
    "td,th{white-space:normal}figure{break-inside:avoid}img{max-width:100%}"
    "h2{break-after:avoid}}"
)
"""The page's style sheet: labels left, numbers right, head cells wrap so that the tables
fit the page's 60em (a table wider than a narrow screen scrolls sideways in its box); images
scale to the page; printed, nothing scrolls and tables and figures are not split."""

_FIGURE = ("paragraph_open", "inline", "paragraph_close", "paragraph_open", "inline",
           "paragraph_close")


def _figure_at(tokens: Sequence[Token], i: int) -> tuple[Token, Token] | None:
    """(image, caption) inline tokens where a figure as ``markdown`` writes it starts at
    ``tokens[i]``: a paragraph that is one image, then one that is all emphasis."""
    if tuple(t.type for t in tokens[i:i + 6]) != _FIGURE:
        return None
    image, caption = tokens[i + 1], tokens[i + 4]
    kinds = [t.type for t in caption.children or []]
    if [t.type for t in image.children or []] != ["image"] or kinds[:1] != ["em_open"] \
            or kinds[-1:] != ["em_close"]:
        return None
    return image, caption


def _figures(state: StateCore) -> None:
    """Each figure becomes <figure><img><figcaption>caption</figcaption></figure>; a figure
    whose file is not in the folder (``env["folder"]``) is left out."""
    folder: Path = state.env["folder"]
    tokens, kept = state.tokens, []
    i = 0
    while i < len(tokens):
        found = _figure_at(tokens, i)
        if found is None:
            kept.append(tokens[i])
            i += 1
            continue
        image, caption = found
        assert image.children is not None and caption.children is not None
        if (folder / str(image.children[0].attrGet("src"))).is_file():
            caption.children = caption.children[1:-1]  # the caption without its emphasis
            kept += [Token("figure_open", "figure", 1, block=True), image,
                     Token("figcaption_open", "figcaption", 1, block=True), caption,
                     Token("figcaption_close", "figcaption", -1, block=True),
                     Token("figure_close", "figure", -1, block=True)]
        i += len(_FIGURE)
    state.tokens = kept


def _row_headers(state: StateCore) -> None:
    """Header cells say what they head: scope col in a table's head, and the first cell of
    each body row becomes its row header (<th scope="row">)."""
    body = first = False
    for token in state.tokens:
        if token.type in ("tbody_open", "tbody_close"):
            body = token.type == "tbody_open"
        elif token.type == "tr_open":
            first = True
        elif token.type == "th_open":
            token.attrSet("scope", "col")
        elif body and first and token.type in ("td_open", "td_close"):
            token.type, token.tag = token.type.replace("td", "th"), "th"
            if token.nesting == 1:
                token.attrSet("scope", "row")
            else:
                first = False


# renderer rules: (renderer, tokens, index, options, env) -> HTML


def _table_open(self: RendererHTML, tokens: Sequence[Token], idx: int, options: OptionsDict,
                env: MutableMapping[str, Any]) -> str:
    return "<div class='table-scroll'>" + self.renderToken(tokens, idx, options, env)


def _table_close(self: RendererHTML, tokens: Sequence[Token], idx: int, options: OptionsDict,
                 env: MutableMapping[str, Any]) -> str:
    return self.renderToken(tokens, idx, options, env).rstrip("\n") + "</div>\n"


def _image(self: RendererHTML, tokens: Sequence[Token], idx: int, options: OptionsDict,
           env: MutableMapping[str, Any]) -> str:
    """An image of a file in the folder, embedded as a data URI (the page stands alone)."""
    token = tokens[idx]
    path = env["folder"] / str(token.attrGet("src"))
    if path.is_file():
        data = base64.b64encode(path.read_bytes()).decode()
        token.attrSet("src", f"data:image/{path.suffix.lstrip('.').lower()};base64,{data}")
    return self.image(tokens, idx, options, env)


def _parser() -> MarkdownIt:
    """CommonMark with tables; raw HTML in the text is escaped, not passed through."""
    parser = MarkdownIt("commonmark", {"html": False}).enable("table")
    parser.core.ruler.push("figures", _figures)
    parser.core.ruler.push("row_headers", _row_headers)
    parser.add_render_rule("table_open", _table_open)
    parser.add_render_rule("table_close", _table_close)
    parser.add_render_rule("image", _image)
    return parser


def markdown_html(text: str, folder: Path) -> str:
    """Markdown as HTML (markdown-it-py): tables in a horizontally scrolling box with row
    headers, figures with captions, the images of ``folder`` embedded."""
    return _parser().render(text, {"folder": folder})


def page_html(text: str, folder: Path, page_title: str) -> str:
    """report.html: the Markdown ``text`` (report.md) as one self-contained page."""
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{html.escape(page_title)}</title><style>{STYLE}</style></head><body>\n"
            + markdown_html(text, folder) + "</body></html>\n")
