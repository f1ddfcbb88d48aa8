"""The rows of the study's tables: Table 3 (this run's designs beside the paper's), the
paper's own Table 3 designs flown on this model, and the closed-loop designs.

Each row is a dict of plain numbers (JSON-ready; None where a value does not exist), in the
units its key names; the report formats them (robust_ascent.report.paper_tables). Speeds and
flight-path angles are in the target's frame; a miss is achieved minus target.
"""

from __future__ import annotations

from typing import Any

from robust_ascent.simulate import SimulationResult
from robust_ascent.studies.results import (
    DESIGNS,
    GUIDED_DESIGNS,
    PAPER_TABLE_3,
    GuidedStudy,
    Reproduction,
)


def miss_and_feasible(rep: Reproduction, result: SimulationResult
                      ) -> tuple[tuple[float, ...], bool]:
    """The misses (h in m, V in m/s, gamma in deg) of a nominal flight, and whether it ended
    ok within the study's tolerances of all three."""
    target = rep.config.target
    miss = tuple(float(v) for v in result.target_misses(target)[0])
    return miss, bool(result.reached(target, rep.study.constraints.tolerances)[0])


def _scaled(value: float | None, divisor: float) -> float | None:
    return None if value is None else value / divisor


def table_3(rep: Reproduction) -> list[dict[str, Any]]:
    """One row per design: this run's values beside the paper's."""
    rows = []
    for name in DESIGNS:
        x = rep.designs[name]
        mc = rep.montecarlo[name].summary
        result = rep.nominal[name]
        miss, feasible = miss_and_feasible(rep, result)
        paper = PAPER_TABLE_3[name]
        rows.append({
            "design": name,
            "t1_s": x[0], "tf_s": x[1], "theta1_deg": x[2],
            "final_mass_t": float(result.mass_kg[0]) / 1e3,
            "miss_altitude_m": miss[0], "miss_speed_mps": miss[1],
            "miss_flight_path_angle_deg": miss[2],
            # None where every sample of the design failed (shown as a dash)
            "altitude_std_km": _scaled(mc["altitude_m"]["std"], 1e3),
            "mean_abs_altitude_dev_km": _scaled(mc["altitude_m"]["mean_abs_dev_from_target"],
                                                1e3),
            "speed_std_mps": mc["speed_mps"]["std"],
            "feasible": feasible,
            "failed_samples": mc["failed"],
            "paper_t1_s": paper["t1_s"], "paper_tf_s": paper["tf_s"],
            "paper_theta1_deg": paper["theta1_deg"], "paper_final_mass_t": paper["final_mass_t"],
            "paper_mean_abs_altitude_dev_km": paper.get("mean_abs_altitude_dev_km"),
        })
    return rows


def paper_design_table(rep: Reproduction) -> list[dict[str, Any]]:
    """One row per design of the paper's Table 3 flown on this model (nominal and under this
    run's Monte Carlo samples), beside what Table 3 prints for it."""
    rows = []
    for name in DESIGNS:
        paper = PAPER_TABLE_3[name]
        row: dict[str, Any] = {
            "design": name, "source": "paper, Table 3",
            "t1_s": paper["t1_s"], "tf_s": paper["tf_s"], "theta1_deg": paper["theta1_deg"],
        }
        if name not in rep.paper_designs:
            row.update({"status": f"not flown: {rep.paper_errors.get(name, 'unknown')}",
                        "final_mass_t": None, "miss_altitude_m": None, "miss_speed_mps": None,
                        "miss_flight_path_angle_deg": None, "altitude_std_km": None,
                        "mean_abs_altitude_dev_km": None, "speed_std_mps": None,
                        "feasible": False, "failed_samples": None, "samples": None})
        else:
            result = rep.paper_nominal[name]
            mc = rep.paper_montecarlo[name].summary
            miss, feasible = miss_and_feasible(rep, result)
            row.update({
                "status": str(result.status[0]),
                "final_mass_t": float(result.mass_kg[0]) / 1e3,
                "miss_altitude_m": miss[0], "miss_speed_mps": miss[1],
                "miss_flight_path_angle_deg": miss[2],
                "altitude_std_km": _scaled(mc["altitude_m"]["std"], 1e3),
                "mean_abs_altitude_dev_km": _scaled(
                    mc["altitude_m"]["mean_abs_dev_from_target"], 1e3),
                "speed_std_mps": mc["speed_mps"]["std"],
                "feasible": feasible, "failed_samples": mc["failed"], "samples": mc["samples"],
            })
        row["paper_final_mass_t"] = paper["final_mass_t"]
        row["paper_mean_abs_altitude_dev_km"] = paper.get("mean_abs_altitude_dev_km")
        rows.append(row)
    return rows


def guided_table(guided: GuidedStudy) -> list[dict[str, Any]]:
    """One row per closed-loop design: mass, reliability, reserve, capability, spread."""
    rows = []
    for name in GUIDED_DESIGNS:
        s = guided.montecarlo[name].summary
        reserve = s["reserve"]
        nominal = guided.montecarlo[name].nominal
        rows.append({
            "design": name,
            "t1_s": guided.designs[name][0], "theta1_deg": guided.designs[name][1],
            "final_mass_t": float(nominal.mass_kg[0]) / 1e3,
            "success_fraction": s["success"]["fraction"],
            "success_ci95": s["success"]["ci95"],
            "propellant_left_mean_kg": reserve["mean_kg"],
            "propellant_left_p00135_kg": reserve["p00135_kg"],
            "fpr_kg": reserve["fpr_kg"], "fpr_is_lower_bound": reserve["fpr_is_lower_bound"],
            "payload_capability_kg": s["payload_capability_kg"],
            "altitude_std_reached_m": s["reached"]["altitude_m"]["std"],
            "samples": s["samples"],
        })
    return rows
