"""The study's numbers as prose: one wording for the verdicts (studies.verdicts) and for the
report around them (robust_ascent.report). A miss is achieved minus target."""

from __future__ import annotations

from typing import Any

from robust_ascent.config.models import Config
from robust_ascent.studies.results import Reproduction


def number_text(value: float | None, spec: str) -> str:
    """``value`` in the format ``spec``; a dash where there is no value (a design whose
    samples all failed, a column the paper does not print)."""
    return "—" if value is None else format(value, spec)


def km_text(config: Config) -> str:
    """The target altitude as prose: '200 km'."""
    return f"{config.target.altitude_m / 1e3:g} km"


def misses_text(row: dict[str, Any]) -> str:
    """A table row's misses of h, V and gamma: '+13.55 km, +79.1 m/s, +4.49 deg'."""
    if row["miss_altitude_m"] is None:
        return "not flown"
    return (f"{row['miss_altitude_m'] / 1e3:+.2f} km, {row['miss_speed_mps']:+.1f} m/s, "
            f"{row['miss_flight_path_angle_deg']:+.2f} deg")


def tolerance_text(rep: Reproduction) -> str:
    """The study's tolerances on the misses (what 'feasible' means)."""
    tol = rep.study.constraints.tolerances
    return (f"|miss h| ≤ {tol.altitude_m:g} m, |miss V| ≤ {tol.speed_mps:g} m/s, "
            f"|miss γ| ≤ {tol.flight_path_angle_deg:g} deg")


def target_text(config: Config) -> str:
    """The target orbit point and the frame of its velocity."""
    target = config.target
    return (f"h = {km_text(config)}, V = {target.speed_mps:g} m/s, γ = "
            f"{target.flight_path_angle_deg:g} deg ({target.velocity_frame})")
