"""How an open-loop flight ends (``mission.flight_end``): one table, read by the configuration
(the allowed names and their help), the guidance laws (the cut-off event) and the flight plan
(the end of flight).

A row names the state event that cuts the engines (physics.events.Event and its value from the
configuration), or none, and when the flight ends without one. The closed-loop law always cuts
off on its target's inertial speed (robust_ascent.guidance). docs/extending.md shows how a row
with a new cut-off event is added. The configuration is read duck-typed (``config``: a
robust_ascent.config.Config): this module sits below it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from robust_ascent.physics.events import Event


def target_energy(config: Any) -> float:
    """Specific orbital energy v^2 / 2 - mu / r of the target state, J/kg (inertial)."""
    earth = config.earth
    mu = earth.surface_gravity_mps2 * earth.radius_m**2
    target = config.target
    return 0.5 * target.speed_mps**2 - mu / (earth.radius_m + target.altitude_m)


def _target_speed(config: Any) -> tuple[Event, float]:
    target = config.target
    kind = Event.SPEED_INERTIAL if target.velocity_frame == "inertial" else Event.SPEED_RELATIVE
    return kind, target.speed_mps


@dataclass(frozen=True)
class FlightEnd:
    """One way an open-loop flight ends.

    ``cutoff(config)`` gives the (event kind, value) that cuts the engines, watched from the
    end of the vertical rise, or is None; ``at_tf`` says whether the flight ends at the
    design's tf (else at the last engine stop, where a cut-off that was never met makes it
    'depleted'); ``coasts`` whether it goes on to tf after the engines stop.
    """

    name: str
    description: str
    cutoff: Callable[[Any], tuple[Event, float]] | None = None
    at_tf: bool = False
    coasts: bool = False
    needs_inertial_target: bool = False

    def __post_init__(self) -> None:
        if self.cutoff is not None and self.at_tf:
            raise ValueError(f"flight_end '{self.name}': a cut-off ends the flight, or the last "
                             "engine stop does; it cannot also end at tf")

    def end_time_s(self, tf_s: np.ndarray | None, last_stop_s: np.ndarray) -> np.ndarray:
        """(N,) the end of flight, from the design's tf (None: the law has none) and the last
        engine stop."""
        if tf_s is None or not self.at_tf:
            return last_stop_s
        if self.coasts:
            return np.asarray(tf_s, dtype=float).copy()
        return np.minimum(tf_s, last_stop_s)


FLIGHT_ENDS: dict[str, FlightEnd] = {}
"""The flight-end modes by name, in the order the documentation lists them."""


def _add(row: FlightEnd) -> None:
    if row.name in FLIGHT_ENDS:
        raise ValueError(f"flight_end '{row.name}' is defined twice")
    FLIGHT_ENDS[row.name] = row


def flight_end_help() -> str:
    """The ``mission.flight_end`` field's description, from the table."""
    modes = "; ".join(f"'{row.name}': {row.description}" for row in FLIGHT_ENDS.values())
    return (f"open-loop laws: {modes} ('depleted' if the propellant runs out before a cut-off). "
            "The closed-loop law always cuts off on its target.")


_add(FlightEnd("tf", "the flight ends at the design's tf, coasting if the propellant runs out "
               "first", at_tf=True, coasts=True))
_add(FlightEnd("cutoff", "at tf or when the last engine stops, whichever is first", at_tf=True))
_add(FlightEnd("speed", "engines cut at the target speed (in its velocity frame)",
               cutoff=_target_speed))
_add(FlightEnd("energy", "engines cut at the target's orbital energy", cutoff=lambda config: (
    Event.ENERGY, target_energy(config)), needs_inertial_target=True))
