"""A commented study file holding every setting at its default (``ascent study show``).

Written from the Study model itself, so the template cannot drift from what is accepted:
each table's docstring and each field's description become comments, and the file it gives
loads back to ``Study()``.
"""

from __future__ import annotations

import textwrap
from typing import Any

import tomli_w
from pydantic import BaseModel

from robust_ascent.optimize.study import Bounds, Study

# a value to uncomment, for unset fields
UNSET_EXAMPLES = {"min_success_probability": 0.9, "max_dynamic_pressure_kpa": 43.8,
                  "max_q_alpha_kpa_deg": 183.0, "max_attitude_rate_dps": 1.0}
HEADER = """\
# robust-ascent study file: what `ascent optimize` optimises and how.
# Every setting is shown at its default (the paper's); a study file may give only the
# settings it changes: the rest keep these values. Check one with `ascent study check FILE`.
"""


def _comment(text: str | None, width: int = 92) -> str:
    if not text:
        return ""
    paragraph = " ".join(text.split())
    return "".join(f"# {line}\n" for line in textwrap.wrap(paragraph, width - 2))


def _table(name: str, model: type[BaseModel], values: dict[str, Any]) -> str:
    lines = [f"\n{_comment(model.__doc__)}[{name}]\n"]
    for field_name, field in model.model_fields.items():
        value = values[field_name]
        if isinstance(value, dict):
            continue
        lines.append(_comment(field.description))
        lines.append(f"# {field_name} = {UNSET_EXAMPLES.get(field_name, 0)}  # not set by "
                     "default\n" if value is None else tomli_w.dumps({field_name: value}))
    text = "".join(lines)
    for field_name, field in model.model_fields.items():
        value = values[field_name]
        annotation = field.annotation
        if isinstance(value, dict) and isinstance(annotation, type) \
                and issubclass(annotation, BaseModel):
            text += _table(f"{name}.{field_name}", annotation, value)
    return text


def study_template_text() -> str:
    """The template's text; ``tomllib.loads`` of it validates to ``Study()``."""
    defaults = Study().model_dump(mode="json")
    top = [HEADER]
    for field_name, field in Study.model_fields.items():
        if field_name == "bounds" or isinstance(defaults[field_name], dict):
            continue
        top.append(_comment(field.description))
        top.append(tomli_w.dumps({field_name: defaults[field_name]}))
    text = "".join(top[:1]) + "\n" + "".join(top[1:])
    for field_name in ("constraints", "robust", "algorithm"):
        annotation = Study.model_fields[field_name].annotation
        assert isinstance(annotation, type) and issubclass(annotation, BaseModel)
        text += _table(field_name, annotation, defaults[field_name])
    bounds = Bounds()
    text += ("\n" + _comment(Bounds.__doc__) + "# [bounds]\n"
             f"# lower = {list(bounds.lower)}\n# upper = {list(bounds.upper)}\n")
    return text
