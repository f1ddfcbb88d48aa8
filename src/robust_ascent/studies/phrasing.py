"""The study's numbers as prose: one wording for the verdicts (studies.verdicts) and for the
report around them (robust_ascent.report). A miss is achieved minus target."""

from __future__ import annotations

from typing import Any

from robust_ascent.config.models import Config
from robust_ascent.studies.results import Reproduction


def number_text(value: float | None, spec: str) -> str:
    """``value`` in the format ``spec``; a dash where there is no value (a design whose
    samples all failed, a column the paper does not print); never a negative zero ("-0.000"
    reads as a miss that is not there)."""
    if value is None:
        return "—"
    text = format(value, spec)
    if text.startswith("-") and not any(c in "123456789" for c in text):
        text = format(0.0, spec)
    return text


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


UNBURNT_MENTION_KG = 100.0
"""Propellant left aboard at the end of flight from which a design's mass text says so: less
is the residual of a flight that burnt its loads."""


def worst_miss_text(row: dict[str, Any], rep: Reproduction) -> str | None:
    """The miss furthest beyond its tolerance (in tolerances), as 'misses V by -1404 m/s';
    None for a design that meets the target or was not flown."""
    if row["feasible"] or row["miss_altitude_m"] is None:
        return None
    tol = rep.study.constraints.tolerances
    h, v, g = row["miss_altitude_m"], row["miss_speed_mps"], row["miss_flight_path_angle_deg"]
    ratios = [abs(h) / tol.altitude_m, abs(v) / tol.speed_mps,
              abs(g) / tol.flight_path_angle_deg]
    texts = [f"h by {h / 1e3:+.2f} km" if abs(h) >= 1e3 else f"h by {h:+.0f} m",
             f"V by {v:+.0f} m/s" if abs(v) >= 100 else f"V by {v:+.1f} m/s",
             f"γ by {g:+.2f} deg"]
    return "misses " + texts[max(range(3), key=lambda k: ratios[k])]


def mass_text(row: dict[str, Any], rep: Reproduction, propellant_left_kg: float | None = None
              ) -> str:
    """A design's final mass as prose: '157.52 t' where it meets the target; otherwise with
    its worst miss, and the propellant still aboard where that is more than a residual:
    '222.67 t (misses V by -1404 m/s; stops at tf = 330 s with 65.0 t of propellant
    unburnt)'."""
    text = f"{number_text(row['final_mass_t'], '.2f')} t"
    miss = worst_miss_text(row, rep)
    if miss is None:
        return text
    if propellant_left_kg is not None and propellant_left_kg > UNBURNT_MENTION_KG:
        miss += (f"; stops at tf = {row['tf_s']:g} s with {propellant_left_kg / 1e3:.1f} t of "
                 "propellant unburnt")
    return f"{text} ({miss})"
