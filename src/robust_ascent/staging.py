"""Staging events: when each element of a vehicle ignites, burns out and separates (eq. 3-6).

Vectorised over a batch: element properties come as (N, E) arrays (E elements in config
order), so that a Monte Carlo sample's dispersed mass flow moves its burnouts. The elements
themselves (config.models.Element) are read only for their event rules (``ignition``,
``separation``, ``ignites_after``): this module sits below the configuration, which uses
``ignition_order`` to validate a vehicle.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from robust_ascent.physics.propulsion import mass_flow_kgps

EVENT_EPS_S = 1e-9
"""Two event times closer than this are the same instant."""


def ignition_order(elements: Sequence[Any]) -> list[int]:
    """Indices of the elements in an order where each comes after the one that ignites it;
    ValueError naming an element on a cycle of ignitions."""
    index = {e.name: i for i, e in enumerate(elements)}
    order: list[int] = []
    visited = [0] * len(elements)  # 0 new, 1 visiting, 2 done

    def visit(i: int) -> None:
        if visited[i] == 2:
            return
        if visited[i] == 1:
            raise ValueError(f"ignition events form a cycle through element '{elements[i].name}'")
        visited[i] = 1
        parent = elements[i].ignites_after
        if parent is not None:
            visit(index[parent])
        visited[i] = 2
        order.append(i)

    for i in range(len(elements)):
        visit(i)
    return order


def element_events(elements: Sequence[Any], propellant_kg: np.ndarray,
                   mass_flow_kgps: np.ndarray, staging_time_s: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ignition, burnout and separation times (N, E) of every element; inf where none.

    ``propellant_kg`` and ``mass_flow_kgps`` are (N, E); ``staging_time_s`` (N,) is t1, "the
    time of the first staging" of eq. (2), when elements with separation = "t1" leave.
    """
    n, count = np.shape(propellant_kg)
    ign = np.full((n, count), np.inf)
    burn = np.full((n, count), np.inf)
    sep = np.full((n, count), np.inf)
    index = {e.name: i for i, e in enumerate(elements)}
    for e in ignition_order(elements):
        element = elements[e]
        parent = element.ignites_after
        if parent is not None:
            ign[:, e] = sep[:, index[parent]]
        elif element.ignition == "liftoff":
            ign[:, e] = 0.0
        else:
            ign[:, e] = float(element.ignition)
        with np.errstate(divide="ignore", invalid="ignore"):
            burn[:, e] = ign[:, e] + propellant_kg[:, e] / mass_flow_kgps[:, e]
        mode = element.separation
        if mode == "burnout":
            sep[:, e] = burn[:, e]
        elif mode == "t1":
            sep[:, e] = staging_time_s
        elif mode == "never":
            sep[:, e] = np.inf
        else:
            sep[:, e] = float(mode)
    return ign, burn, sep


def last_stop_s(burn_s: np.ndarray, sep_s: np.ndarray) -> np.ndarray:
    """(N,) when the last engine stops: the latest burnout or separation of a burning element
    (0 where none ever burns)."""
    off = np.minimum(burn_s, sep_s)
    return np.max(np.where(np.isfinite(off), off, 0.0), axis=1)


def nominal_last_stop_s(elements: Sequence[Any], staging_time_s: np.ndarray) -> np.ndarray:
    """(N,) when the nominal vehicle's last engine stops, for first-staging times t1."""
    t1 = np.atleast_1d(np.asarray(staging_time_s, dtype=float))
    propellant = np.tile([e.propellant_mass_kg for e in elements], (t1.size, 1))
    flow = np.tile([mass_flow_kgps(e.engine_count * e.thrust_vac_per_engine_n, e.isp_vac_s)
                    for e in elements], (t1.size, 1))
    _, burn, sep = element_events(elements, propellant, flow, t1)
    return last_stop_s(burn, sep)


def staged_at_t1(elements: Sequence[Any]) -> list[tuple[str, float, float]]:
    """(name, nominal burnout time s, dry mass kg) of each element that separates at t1 ("the
    time of the first staging" of eq. 2) and ignites at a known time: eq. (3)-(6) carry it,
    burnt out, until t1 when t1 comes after its burnout."""
    found = []
    for element in elements:
        if element.separation != "t1" or element.ignites_after is not None:
            continue
        ignition = 0.0 if element.ignition == "liftoff" else float(element.ignition)
        found.append((element.name, ignition + element.propellant_mass_kg
                      / element.mass_flow_kgps, element.dry_mass_kg))
    return found
