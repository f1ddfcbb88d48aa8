"""Closed-loop guidance over a sweep of targets and settings: how each flight ends, and whether
any ends 'ok' off target (docs/model.md, "Guidance sweep").

    python benchmarks/guidance_sweep.py            # the whole sweep, as a Markdown table
    python benchmarks/guidance_sweep.py --quick    # the reduced sweep the test suite flies

Targets: state targets at 150-400 km from 3500 m/s to beyond reach, orbit targets up to
200 x 1000 km, inclinations 28.5-60 deg, target planes (a node: guidance steers out of plane)
with injection at perigee or free (an argument of perigee); the three packaged vehicles;
guidance cycles 0.5-8 s and terminal freezes 0-120 s. Each case is one nominal flight of the
vehicle's default design;
the table counts the statuses and the largest misses of the flights that ended 'ok'.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from robust_ascent.config import load_config, with_law
from robust_ascent.config.models import Config
from robust_ascent.guidance import law_of
from robust_ascent.physics import peg
from robust_ascent.plan import compile_plan, run_kernel
from robust_ascent.simulate import terminal_result

ALTITUDES_KM = (150.0, 200.0, 300.0, 400.0)
SPEEDS_MPS = (3500.0, 4000.0, 5000.0, 6000.0, 7000.0, 7600.0, 7800.0, 8200.0)
ORBITS_KM = ((200.0, 200.0), (200.0, 500.0), (200.0, 1000.0))
INCLINATIONS_DEG = (28.5, 40.0, 60.0)
CYCLES_S = (0.5, 2.0, 8.0)
FREEZES_S = (0.0, 5.0, 120.0)
PLANE_INCLINATIONS_DEG = (28.5, 40.0, 60.0)
PLANE_OFFSET_DEG = 0.5
"""A target plane's node is put this far from the plane through the launch site at lift-off
(ascending there), so that guidance has a plane error to remove."""
VEHICLES = ("default", "delta-iii", "delta-iii-gto")


@dataclass(frozen=True)
class Case:
    vehicle: str
    target: str  # words: "200 km, 7800 m/s" or "orbit 200 x 1000 km, i 40 deg"
    cycle_s: float
    freeze_s: float
    status: str
    misses: tuple[float, float, float]  # altitude m, speed m/s, flight-path angle deg
    cutoff_offset_s: float  # cut-off time less the one guidance last predicted


def _edited(config: Config, section: str, fields: dict[str, Any]) -> Config:
    data = config.model_dump(exclude_unset=True)
    node = data
    for part in section.split("."):
        node = node.setdefault(part, {})
    if section == "mission.target":
        node.clear()  # a state target replaces an orbit target and the other way round
        if "inclination_deg" in fields.get("orbit", {}):
            data["mission"].pop("launch_azimuth_deg", None)  # the inclination sets it
        if "node_deg" in fields.get("orbit", {}):
            data["mission"].setdefault("launch_right_ascension_deg", 0.0)
    node.update(fields)
    return Config.model_validate(data)


def targets(quick: bool) -> list[tuple[str, str, dict[str, Any]]]:
    """(words, section, fields) of each target of the sweep."""
    altitudes = ALTITUDES_KM if not quick else (200.0, 300.0)
    speeds = SPEEDS_MPS if not quick else (3500.0, 4000.0, 5000.0, 7800.0, 8200.0)
    out = [(f"{h:g} km, {v:g} m/s", "mission.target", {"altitude_m": h * 1e3, "speed_mps": v})
           for h, v in itertools.product(altitudes, speeds)]
    for (perigee, apogee), inc in itertools.product(
            ORBITS_KM if not quick else ORBITS_KM[-1:],
            (None, *INCLINATIONS_DEG[1:]) if not quick else (None, 60.0)):
        orbit: dict[str, Any] = {"perigee_altitude_m": perigee * 1e3,
                                 "apogee_altitude_m": apogee * 1e3}
        if inc is not None:
            orbit["inclination_deg"] = inc
        words = f"orbit {perigee:g} x {apogee:g} km" + ("" if inc is None else f", i {inc:g} deg")
        out.append((words, "mission.target", {"orbit": orbit}))
    for (perigee, apogee), inc, free in itertools.product(
            ORBITS_KM[1:] if not quick else ORBITS_KM[-1:],
            PLANE_INCLINATIONS_DEG if not quick else (40.0,), (False, True)):
        node, site_u = _plane_through_the_site(inc)
        orbit = {"perigee_altitude_m": perigee * 1e3, "apogee_altitude_m": apogee * 1e3,
                 "inclination_deg": inc, "node_deg": (node + PLANE_OFFSET_DEG) % 360.0}
        if free:
            orbit["argument_of_perigee_deg"] = (site_u + 25.0) % 360.0
        words = (f"plane {perigee:g} x {apogee:g} km, i {inc:g} deg"
                 + (", free injection" if free else ""))
        out.append((words, "mission.target", {"orbit": orbit}))
    return out


def _plane_through_the_site(inclination_deg: float) -> tuple[float, float]:
    """(node, the site's argument of latitude), deg, of the plane of this inclination through
    the launch site at lift-off (latitude 28.5 deg, right ascension 0), on its ascending
    pass: sin(lat) = sin(i) sin(u), and the site's right ascension less the node is
    atan2(cos(i) sin(u), cos(u))."""
    lat, inc = np.radians(28.5), np.radians(inclination_deg)
    u = np.arcsin(min(1.0, np.sin(lat) / np.sin(inc)))
    return float(np.degrees(-np.arctan2(np.cos(inc) * np.sin(u), np.cos(u))) % 360.0), \
        float(np.degrees(u))


def fly_case(config: Config) -> tuple[str, np.ndarray, float]:
    """Status, misses and cut-off offset of the configuration's default design."""
    law = law_of(config)
    plan = compile_plan(config, law.as_designs(law.basic_design(config)))
    out = run_kernel(plan)
    result = terminal_result(plan.designs, out.final, out.final_time, out.status, config,
                             law=plan.law)
    g = out.gstate[0]
    offset = float(out.final_time[0] - (g[peg.GS_T_CYCLE] + g[peg.GS_TGO]))
    return result.status[0], result.target_misses()[0], offset


def sweep(quick: bool = False) -> list[Case]:
    cases = []
    cycles = CYCLES_S if not quick else (0.5, 8.0)
    freezes = FREEZES_S if not quick else (0.0, 120.0)
    for vehicle in VEHICLES:
        base = with_law(load_config(vehicle=None if vehicle == "default" else vehicle),
                        "closed-loop")
        for words, section, fields in targets(quick):
            aimed = _edited(base, section, fields)
            for cycle, freeze in itertools.product(cycles, freezes):
                config = _edited(aimed, "guidance", {"cycle_s": cycle,
                                                     "terminal_freeze_s": freeze})
                status, misses, offset = fly_case(config)
                cases.append(Case(vehicle, words, cycle, freeze, status,
                                  tuple(float(m) for m in misses), offset))
    return cases


def table(cases: list[Case]) -> str:
    """Markdown: per vehicle, the flights by status and the largest misses of the 'ok' ones."""
    lines = ["| vehicle | flights | ok | off_target | unconverged | depleted | other | largest "
             "miss of an ok flight (m, m/s, deg) |", "|---|---|---|---|---|---|---|---|"]
    for vehicle in VEHICLES:
        mine = [c for c in cases if c.vehicle == vehicle]
        counts = Counter(c.status for c in mine)
        ok = np.array([c.misses for c in mine if c.status == "ok"]).reshape(-1, 3)
        worst = np.max(np.abs(ok), axis=0) if ok.size else np.full(3, np.nan)
        other = len(mine) - sum(counts[s] for s in ("ok", "off_target", "unconverged",
                                                     "depleted"))
        lines.append(f"| {vehicle} | {len(mine)} | {counts['ok']} | {counts['off_target']} | "
                     f"{counts['unconverged']} | {counts['depleted']} | {other} | "
                     f"{worst[0]:.2f}, {worst[1]:.2g}, {worst[2]:.3g} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the test suite's reduced sweep")
    args = parser.parse_args(argv)
    cases = sweep(args.quick)
    print(table(cases))
    for c in cases:
        if c.status != "ok":
            print(f"{c.vehicle:9s} {c.target:32s} cycle {c.cycle_s:g} s freeze {c.freeze_s:g} s:"
                  f" {c.status} (misses {c.misses[0]:+.0f} m, {c.misses[1]:+.2f} m/s, "
                  f"{c.misses[2]:+.3f} deg; cut-off {c.cutoff_offset_s:+.2f} s from predicted)",
                  file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
