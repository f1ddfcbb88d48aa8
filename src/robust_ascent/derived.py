"""Derived per-trajectory outputs: the peaks and event states of each flight, measured in the
kernel as it flies (physics.flight's loads, ``Outputs.derived`` and
``Outputs.segment_states``), selected by name.

Names (``outputs=`` in the API, ``--outputs`` on the command line; "all" for every one):

- ``max_dynamic_pressure``: largest q (Pa) and its time (s);
- ``max_q_alpha``: largest q |alpha| (kPa deg);
- ``max_angle_of_attack``: largest |alpha| flown after the vertical rise (deg);
- ``max_axial_acceleration``: largest acceleration along the thrust axis,
  (T - D cos(alpha) + L sin(alpha)) / m (m/s^2, and in g0), and its time;
- ``staging``: for each element, the time, mass, altitude, Earth-relative speed and
  flight-path angle at its burnout (where it burns out attached) and at its separation (the
  mass just before it drops); NaN where the flight ended first;
- ``hold_release``: time and mass when the heading hold is released (NaN: never).

The cut-off state is the final state every result already holds. The first three are
measured on every flight (``loads_*`` in samples.npz); the last three only when asked for,
which costs an aerodynamic evaluation a step (benchmarks/derived_outputs.py measures it).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from robust_ascent.config.models import Config
from robust_ascent.errors import ArgumentError
from robust_ascent.physics import flight
from robust_ascent.physics.propulsion import STANDARD_GRAVITY_MPS2
from robust_ascent.physics.state import ALTITUDE, FLIGHT_PATH_ANGLE, MASS, SPEED
from robust_ascent.plan import FlightPlan
from robust_ascent.staging import EVENT_EPS_S

OUTPUTS = {
    "max_dynamic_pressure": "largest dynamic pressure and its time",
    "max_q_alpha": "largest q |alpha|",
    "max_angle_of_attack": "largest |alpha| flown",
    "max_axial_acceleration": "largest acceleration along the thrust axis and its time",
    "staging": "each element's burnout and separation: time, mass, altitude, speed, angle",
    "hold_release": "time and mass at the heading hold's release",
}
"""The derived outputs by name, with what each holds."""
KERNEL_OUTPUTS = ("max_axial_acceleration", "staging", "hold_release")
"""Those measured only when asked for (physics.flight.Numerics.track_derived)."""
EVENT_QUANTITIES = ("time_s", "mass_kg", "altitude_m", "speed_mps", "flight_path_angle_deg")


def check_outputs(names: Iterable[str] | str | None) -> tuple[str, ...]:
    """The outputs asked for, in OUTPUTS' order ("all": every one); ArgumentError naming an
    unknown one."""
    if names is None:
        return ()
    given = [names] if isinstance(names, str) else list(names)
    if "all" in given:
        return tuple(OUTPUTS)
    for name in given:
        if name not in OUTPUTS:
            raise ArgumentError("outputs", f"{name!r}: choose from {', '.join(OUTPUTS)} "
                                "(or all)")
    return tuple(name for name in OUTPUTS if name in given)


def needs_kernel(names: Sequence[str]) -> bool:
    """Whether any of ``names`` is measured only on request (KERNEL_OUTPUTS)."""
    return any(name in KERNEL_OUTPUTS for name in names)


def _slug(text: str) -> str:
    return re.sub(r"[^0-9a-zA-Z]+", "_", text).strip("_").lower() or "element"


def element_slugs(config: Config) -> list[str]:
    """Each element's name as a column prefix ('Solids Liftoff' -> 'solids_liftoff'); names
    that meet in one get their element's index appended, so that no column hides another."""
    slugs = [_slug(element.name) for element in config.vehicle.elements]
    return [f"{slug}_{i}" if slugs.count(slug) > 1 else slug for i, slug in enumerate(slugs)]


def column_names(names: Sequence[str], config: Config) -> list[str]:
    """The columns of ``names``' outputs for this vehicle, in the order ``columns`` gives."""
    columns: list[str] = []
    for name in names:
        if name == "max_dynamic_pressure":
            columns += ["max_dynamic_pressure_pa", "max_dynamic_pressure_time_s"]
        elif name == "max_q_alpha":
            columns.append("max_q_alpha_kpa_deg")
        elif name == "max_angle_of_attack":
            columns.append("max_angle_of_attack_deg")
        elif name == "max_axial_acceleration":
            columns += ["max_axial_acceleration_mps2", "max_axial_acceleration_g",
                        "max_axial_acceleration_time_s"]
        elif name == "staging":
            for slug in element_slugs(config):
                for event in ("burnout", "separation"):
                    columns += [f"{slug}_{event}_{quantity}" for quantity in EVENT_QUANTITIES]
        elif name == "hold_release":
            columns += ["hold_release_time_s", "hold_release_mass_kg"]
    return columns


def columns(names: Sequence[str], config: Config, plan: FlightPlan,
            out: flight.Outputs) -> np.ndarray:
    """(N, len(column_names)) float: the outputs of a flown batch (``out`` flown with
    Numerics.track_derived where ``needs_kernel``)."""
    n = plan.size
    if needs_kernel(names) and out.segment_states.shape[1] == 0:
        raise ValueError("derived outputs asked for of a batch flown without them: fly "
                         "plan.with_derived(plan)")
    parts: list[np.ndarray] = []
    loads = out.loads
    for name in names:
        if name == "max_dynamic_pressure":
            parts += [loads[:, flight.LOAD_MAX_Q], loads[:, flight.LOAD_MAX_Q_TIME]]
        elif name == "max_q_alpha":
            parts.append(np.degrees(loads[:, flight.LOAD_MAX_Q_ALPHA]) / 1000.0)
        elif name == "max_angle_of_attack":
            parts.append(np.degrees(loads[:, flight.LOAD_MAX_ALPHA]))
        elif name == "max_axial_acceleration":
            axial = out.derived[:, flight.DERIVED_MAX_AXIAL]
            parts += [axial, axial / STANDARD_GRAVITY_MPS2,
                      out.derived[:, flight.DERIVED_MAX_AXIAL_TIME]]
        elif name == "staging":
            for e in range(plan.burnout_s.shape[1]):
                for times in (plan.burnout_s[:, e], plan.separation_s[:, e]):
                    parts += list(_event_states(plan, out, times).T)
        elif name == "hold_release":
            parts += [out.derived[:, flight.DERIVED_HOLD_RELEASE_TIME],
                      out.derived[:, flight.DERIVED_HOLD_RELEASE_MASS]]
    if not parts:
        return np.empty((n, 0))
    return np.column_stack([np.broadcast_to(np.asarray(p, dtype=float), (n,)) for p in parts])


def _event_states(plan: FlightPlan, out: flight.Outputs, times_s: np.ndarray) -> np.ndarray:
    """(N, 5) EVENT_QUANTITIES at the segment end each event time is (NaN where none: the
    event never comes, or comes after the flight ended)."""
    ends = plan.segments.end
    k = np.argmin(np.abs(ends - times_s[:, None]), axis=1)
    rows = np.arange(plan.size)
    found = np.isfinite(times_s) & (np.abs(ends[rows, k] - times_s) <= EVENT_EPS_S)
    state = np.where(found[:, None], out.segment_states[rows, k], np.nan)
    return np.column_stack([state[:, 0], state[:, 1 + MASS], state[:, 1 + ALTITUDE],
                            state[:, 1 + SPEED], np.degrees(state[:, 1 + FLIGHT_PATH_ANGLE])])


def as_table(names: Sequence[str], config: Config, values: np.ndarray) -> dict[str, Any]:
    """{column: (N,) array} of a ``columns`` matrix."""
    return {column: values[:, j] for j, column in
            enumerate(column_names(names, config))}
