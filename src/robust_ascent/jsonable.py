"""JSON has no NaN or infinity: results written as JSON carry them as null."""

from __future__ import annotations

import math
from typing import Any


def json_float(value: float) -> float | None:
    """``value`` as a JSON number, or None where it is not finite (an unbound orbit's apogee,
    a diverged state)."""
    value = float(value)
    return value if math.isfinite(value) else None


def strict_json(value: Any) -> Any:
    """The same structure with NaN and infinities as None."""
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
