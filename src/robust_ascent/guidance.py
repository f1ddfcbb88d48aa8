"""Guidance laws as seen from the model side: a registry of laws that own their design vectors.

The compiled integrator knows a law by its integer code, a row of parameters and a row of
guidance state (physics/guidance.py, physics/peg.py). A law here is the single source of its
name, design variables (names, units, default bounds, defaults), settings and validity rules,
and answers the flight plan in one call, ``flight()``: the parameter rows, the times where its
pitch changes form (so that integration steps end on them), the first staging time, the
final time and the armed cut-off. Everything else is derived from the registry ``LAWS``: the
configuration's allowed ``guidance.law`` names and settings checks, the CLI's ``--law``
choices, the optimiser's bounds and decoding, Monte Carlo and the reports. A new law is a
class here and a branch in physics/guidance.py (docs/extending.md).

The configuration is read duck-typed (``config``: a robust_ascent.config.Config): this module
sits below it, so that the configuration can take its lists from the registry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from robust_ascent.errors import DesignError
from robust_ascent.flight_end import FLIGHT_ENDS, target_energy
from robust_ascent.physics import guidance as kernel
from robust_ascent.physics import peg
from robust_ascent.physics.events import Event
from robust_ascent.physics.flight import CUTOFF_ARMED_AT, CUTOFF_KIND, CUTOFF_SIZE, CUTOFF_VALUE
from robust_ascent.staging import nominal_last_stop_s


@dataclass(frozen=True)
class DesignVariable:
    """One design variable: its name (with unit suffix), unit, default bounds, meaning, and the
    value flown when no design is given (None: the mission's basic design of that name,
    ``mission.basic_design``)."""

    name: str
    unit: str
    lower: float
    upper: float
    description: str
    default: float | None = None


_T1 = DesignVariable("t1_s", "s", 100.0, 200.0, "end of eq. (2)'s first arc (first staging)")
_TF = DesignVariable("tf_s", "s", 300.0, 400.0, "end of the pitch program (eq. 2)")
_THETA1 = DesignVariable("theta1_deg", "deg", 20.0, 30.0, "pitch at t1 (eq. 2)")
_THETAF = DesignVariable("thetaf_deg", "deg", -30.0, 10.0, "pitch at tf", default=0.0)


@dataclass(frozen=True)
class LawFlight:
    """What a law tells the flight plan of N designs (``GuidanceLaw.flight``)."""

    designs: np.ndarray  # (N, law.size), validated
    code: int  # the kernel's law code (physics.guidance)
    parameters: np.ndarray  # (N, PARAMETER_SIZE) the kernel's parameter rows, zero-padded
    pitch_events_s: np.ndarray  # (N, E) where the pitch changes form: steps end on them
    staging_time_s: np.ndarray  # (N,) t1, "the time of the first staging" (eq. 2)
    final_time_s: np.ndarray | None  # (N,) tf of the pitch program; None: none (closed loop)
    cutoff: np.ndarray  # (N, CUTOFF_SIZE) the armed cut-off (physics.flight.CUTOFF_*)

    @property
    def has_cutoff(self) -> bool:
        """True where a cut-off condition ends the flight (then P(success) is the measure)."""
        return bool(np.any(self.cutoff[:, CUTOFF_KIND] != Event.NONE))


class GuidanceLaw:
    """A pitch law: its design variables and settings, their checks, and its flight."""

    name: str = ""
    code: int = -1
    variables: tuple[DesignVariable, ...] = ()
    settings: tuple[str, ...] = ()
    """Fields of the config's ``[guidance]`` table that belong to this law."""
    closed_loop: bool = False
    """Re-solved on a guidance cycle (physics.guidance.runs_guidance_cycle names its code): the
    plan gives it the nominal vehicle's burns."""
    needs_inertial_target: bool = False
    required_settings: tuple[str, ...] = ()
    """Settings the law cannot fly without (the configuration says so when one is missing)."""
    summary: str = ""

    @property
    def design_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def size(self) -> int:
        return len(self.variables)

    def default_bounds(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return (tuple(v.lower for v in self.variables), tuple(v.upper for v in self.variables))

    def design_dict(self, row: Any) -> dict[str, float]:
        """A design row as the JSON ``design`` object, keyed by the law's names."""
        return {name: float(value) for name, value in zip(self.design_names, row, strict=True)}

    def describe_design(self, row: Any) -> str:
        """'t1 = 153.54 s, tf = 365.49 s, theta1 = 25.34 deg' for titles and tables."""
        if not self.variables:
            return "no design variables"
        return ", ".join(f"{v.name.rsplit('_', 1)[0]} = {float(x):g} {v.unit}"
                         for v, x in zip(self.variables, row, strict=True))

    def as_designs(self, designs: object) -> np.ndarray:
        """Designs as a float array (N, size), rows in the order of ``design_names``."""
        array = np.asarray(designs, dtype=np.float64)
        if array.ndim == 1:
            array = array[None, :]
        if array.ndim != 2 or array.shape[1] != self.size:
            raise DesignError(
                f"law '{self.name}' takes designs [{', '.join(self.design_names)}]; got shape "
                f"{array.shape}")
        return array

    def basic_design(self, config: Any) -> np.ndarray:
        """The design flown when none is given: ``guidance.design``, else the law's default."""
        given = config.guidance.design
        if given is not None:
            return np.array([given[n] for n in self.design_names], dtype=float)
        return self.default_design(config)

    def default_design(self, config: Any) -> np.ndarray:
        """Each variable's default, or the mission's basic design of its name."""
        basic = config.mission.basic_design
        values = []
        for v in self.variables:
            if v.default is None and not hasattr(basic, v.name):
                raise DesignError(f"law '{self.name}': design variable {v.name} has no default "
                                  "and mission.basic_design none of that name; give it one "
                                  "(DesignVariable.default) or set guidance.design")
            values.append(getattr(basic, v.name) if v.default is None else v.default)
        return np.array(values, dtype=float)

    # --- validity -------------------------------------------------------------------------
    def rules(self, designs: np.ndarray, config: Any) -> list[tuple[np.ndarray, str, str]]:
        """(bad rows mask, variable name, what is allowed) for each validity rule."""
        return []

    def validate(self, designs: np.ndarray, config: Any) -> None:
        """Raise DesignError naming the first design (and variable) the law cannot fly."""
        names = self.design_names
        for j, name in enumerate(names):
            bad = np.flatnonzero(~np.isfinite(designs[:, j]))
            if bad.size:
                raise DesignError(
                    f"design {bad[0]}: {name} is {designs[bad[0], j]}; give a number")
        for bad, name, allowed in self.rules(designs, config):
            idx = np.flatnonzero(bad)
            if idx.size:
                value = designs[idx[0], names.index(name)]
                where = f"design {idx[0]}: " if len(designs) > 1 else ""
                raise DesignError(f"{where}{name} = {value:g} {allowed}")

    def check_bounds(self, lower: tuple[float, ...], upper: tuple[float, ...],
                     config: Any) -> str | None:
        """The first problem that makes some design inside [lower, upper] unflyable, or None.

        Every rule here is monotone in each variable, so the box's corners decide.
        """
        n = self.size
        if len(lower) != n or len(upper) != n:
            return (f"bounds have {len(lower)} and {len(upper)} values; law '{self.name}' has "
                    f"{n} design variables ({', '.join(self.design_names)})")
        corners = np.array(np.meshgrid(*zip(lower, upper, strict=True), indexing="ij"))
        corners = corners.reshape(n, -1).T
        for bad, name, allowed in self.rules(corners, config):
            if np.any(bad):
                corner = corners[int(np.flatnonzero(bad)[0])]
                where = ", ".join(f"{n} = {v:g}" for n, v in zip(self.design_names, corner,
                                                                  strict=True))
                return (f"the bounds allow designs law '{self.name}' cannot fly: at ({where}) "
                        f"{name} {allowed}; narrow the bounds")
        return None

    # --- the flight -----------------------------------------------------------------------
    def flight(self, designs: object, config: Any) -> LawFlight:
        """Everything the flight plan needs from this law for ``designs`` (rows of
        ``design_names``): DesignError naming the first design it cannot fly."""
        x = self.as_designs(designs)
        self.validate(x, config)
        return LawFlight(
            designs=x, code=self.kernel_code(config),
            parameters=_padded(self._parameters(x, config), self.name),
            pitch_events_s=self._pitch_events_s(x, config),
            staging_time_s=self._staging_time_s(x, config),
            final_time_s=self._final_time_s(x, config),
            cutoff=np.ascontiguousarray(self._cutoff(x, config)))

    def kernel_code(self, config: Any) -> int:
        """The kernel's code for this law flown with ``config`` (physics.guidance)."""
        return self.code

    def steering_rows(self, config: Any) -> np.ndarray:
        """The batch's steering table (physics.guidance.STEER_*): one row of zeros for a law
        that flies none."""
        return np.zeros((1, kernel.STEERING_COLUMNS))

    def _parameters(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """(N, P) the kernel's parameter rows (physics.guidance)."""
        raise NotImplementedError

    def _pitch_events_s(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """(N, E) times where the pitch changes form."""
        raise NotImplementedError

    def _staging_time_s(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """(N,) t1, "the time of the first staging" (eq. 2): when elements with separation =
        "t1" leave. The design's t1_s; a law without one must say its own where the vehicle
        has such elements."""
        if "t1_s" in self.design_names:
            return designs[:, self.design_names.index("t1_s")]
        staged = [e.name for e in config.vehicle.elements if e.separation == "t1"]
        if staged:
            raise DesignError(f"law '{self.name}' has no t1_s, but element '{staged[0]}' "
                              "separates at t1: give that element a separation time, or give "
                              "the law a _staging_time_s")
        return np.full(designs.shape[0], np.inf)

    def _final_time_s(self, designs: np.ndarray, config: Any) -> np.ndarray | None:
        """tf of the pitch program (its tf_s), or None where the law has none: the flight
        then ends at the last engine stop, or at its cut-off."""
        if "tf_s" not in self.design_names:
            return None
        return designs[:, self.design_names.index("tf_s")]

    def _cutoff(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """(N, CUTOFF_SIZE) the armed cut-off. Open-loop laws take it from
        ``mission.flight_end`` (robust_ascent.flight_end), watched from the end of the
        vertical rise."""
        out = np.zeros((designs.shape[0], CUTOFF_SIZE))
        row = FLIGHT_ENDS[config.mission.flight_end]
        if row.cutoff is not None:
            kind, value = row.cutoff(config)
            out[:, CUTOFF_KIND] = kind
            out[:, CUTOFF_VALUE] = value
        out[:, CUTOFF_ARMED_AT] = config.mission.vertical_rise_s
        return out


LAWS: dict[str, GuidanceLaw] = {}
"""The guidance laws by name, in the order they are defined: the one list every other module
takes its names from."""


def registered(cls: type[GuidanceLaw]) -> type[GuidanceLaw]:
    """Class decorator: put an instance of the law in LAWS under its name."""
    if cls.name in LAWS:
        raise ValueError(f"guidance law '{cls.name}' is registered twice")
    # a law's kernel code is its own, or its parent's (a variant of the same kernel law)
    taken = {law.code: law.name for law in LAWS.values() if type(law) not in cls.__mro__}
    taken[kernel.CLOSED_LOOP_3D] = "closed-loop (out of plane)"
    if cls.code in taken:
        raise ValueError(f"guidance law '{cls.name}': kernel code {cls.code} is taken by "
                         f"'{taken[cls.code]}'; give it a code of its own (physics/guidance.py)")
    LAWS[cls.name] = cls()
    return cls


def _padded(rows: np.ndarray, name: str) -> np.ndarray:
    """Parameter rows zero-padded to the kernel's width (physics.guidance.PARAMETER_SIZE)."""
    rows = np.asarray(rows, dtype=float)
    if rows.shape[1] > kernel.PARAMETER_SIZE:
        raise ValueError(f"law '{name}' has {rows.shape[1]} kernel parameters; the kernel "
                         f"takes at most {kernel.PARAMETER_SIZE} (physics.guidance)")
    out = np.zeros((rows.shape[0], kernel.PARAMETER_SIZE))
    out[:, :rows.shape[1]] = rows
    return out


def _first_arc_rules(designs: np.ndarray, config: Any, names: tuple[str, ...]
                     ) -> list[tuple[np.ndarray, str, str]]:
    t0 = config.mission.vertical_rise_s
    t1 = designs[:, names.index("t1_s")]
    theta1 = designs[:, names.index("theta1_deg")]
    return [
        (t1 <= t0, "t1_s", f"must be greater than the vertical rise t0 = {t0:g} s"),
        ((theta1 < 0) | (theta1 > 90), "theta1_deg", "must be within 0-90 deg"),
    ]


def _tf_rules(designs: np.ndarray, config: Any, names: tuple[str, ...]
              ) -> list[tuple[np.ndarray, str, str]]:
    t1 = designs[:, names.index("t1_s")]
    tf = designs[:, names.index("tf_s")]
    limit = config.numerics.max_flight_time_s
    return [
        (tf <= t1, "tf_s", "must be greater than t1_s"),
        (tf > limit, "tf_s", f"exceeds numerics.max_flight_time_s = {limit:g} s"),
    ]


@registered
class PaperPitchProgram(GuidanceLaw):
    """Eq. (2): design x = [t1_s, tf_s, theta1_deg] (eq. 16), t0 from the mission."""

    name = "paper"
    code = kernel.PAPER_PITCH
    variables: tuple[DesignVariable, ...] = (_T1, _TF, _THETA1)
    summary = "eq. (2): quadratic to theta1 at t1, then linear to 0 at tf"

    def rules(self, designs: np.ndarray, config: Any) -> list[tuple[np.ndarray, str, str]]:
        names = self.design_names
        return _first_arc_rules(designs, config, names) + _tf_rules(designs, config, names)

    def _parameters(self, designs: np.ndarray, config: Any) -> np.ndarray:
        n = designs.shape[0]
        return np.stack(
            [np.full(n, config.mission.vertical_rise_s), designs[:, 0], designs[:, 1],
             np.radians(designs[:, 2])], axis=1)

    def _pitch_events_s(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """t0, t1, tf: where eq. (2) changes form."""
        n = designs.shape[0]
        return np.stack([np.full(n, config.mission.vertical_rise_s), designs[:, 0],
                         designs[:, 1]], axis=1)


PAPER_PITCH_PROGRAM = LAWS["paper"]


@registered
class PaperFinalPitch(PaperPitchProgram):
    """Eq. (2) with the final pitch theta_f a design variable: [t1_s, tf_s, theta1_deg,
    thetaf_deg]; linear from theta1 at t1 to theta_f at tf (continued past tf)."""

    name = "paper-final-pitch"
    code = kernel.PAPER_FINAL_PITCH
    variables: tuple[DesignVariable, ...] = (_T1, _TF, _THETA1, _THETAF)
    summary = "eq. (2) with a free final pitch theta_f at tf"

    def rules(self, designs: np.ndarray, config: Any) -> list[tuple[np.ndarray, str, str]]:
        thetaf = designs[:, 3]
        return [*super().rules(designs, config),
                ((thetaf <= -90) | (thetaf >= 90), "thetaf_deg",
                 "must be within -90 and 90 deg (exclusive)")]

    def _parameters(self, designs: np.ndarray, config: Any) -> np.ndarray:
        return np.column_stack([super()._parameters(designs, config),
                                np.radians(designs[:, 3])])


@registered
class LinearTangent(PaperFinalPitch):
    """Eq. (2)'s first arc to t1, then tan(theta) linear in time from tan(theta1) at t1 to
    tan(theta_f) at tf (the vacuum-optimal law); design [t1_s, tf_s, theta1_deg, thetaf_deg]."""

    name = "linear-tangent"
    code = kernel.LINEAR_TANGENT
    variables: tuple[DesignVariable, ...] = (
        _T1, _TF, DesignVariable("theta1_deg", "deg", 15.0, 40.0, "pitch at t1"),
        DesignVariable("thetaf_deg", "deg", -40.0, 10.0, "pitch at tf", default=0.0))
    summary = "eq. (2)'s first arc, then tan(theta) linear in time"

    def rules(self, designs: np.ndarray, config: Any) -> list[tuple[np.ndarray, str, str]]:
        theta1 = designs[:, 2]
        return [*super().rules(designs, config),
                (theta1 >= 90, "theta1_deg", "must be below 90 deg (tan(theta) is linear)")]


@registered
class ClosedLoop(GuidanceLaw):
    """Eq. (2)'s first arc to t1 (open loop), then explicit guidance (physics/peg.py) to the
    mission's target, with engine cut-off at the target's inertial speed; design
    [t1_s, theta1_deg]. The cut-off time is an output."""

    name = "closed-loop"
    code = kernel.CLOSED_LOOP
    variables: tuple[DesignVariable, ...] = (
        _T1, DesignVariable("theta1_deg", "deg", 15.0, 40.0, "pitch at t1 (eq. 2)"))
    settings = ("cycle_s", "terminal_freeze_s", "handover_delay_s", "cutoff_agreement_s",
                "radial_model")
    closed_loop = True
    needs_inertial_target = True
    summary = "eq. (2)'s first arc, then PEG-family explicit guidance with cut-off on target"

    def _t1(self, designs: np.ndarray) -> np.ndarray:
        return designs[:, self.design_names.index("t1_s")]

    def rules(self, designs: np.ndarray, config: Any) -> list[tuple[np.ndarray, str, str]]:
        t1 = self._t1(designs)
        delay = config.guidance.handover_delay_s
        with np.errstate(invalid="ignore"):
            stop = nominal_last_stop_s(config.vehicle.elements, t1)
        return [*_first_arc_rules(designs, config, self.design_names),
                (t1 + delay >= stop, "t1_s",
                 f"(+ handover_delay_s = {delay:g} s) must come before the last engine stops "
                 f"({np.nanmin(stop):.2f} s): guidance needs thrust to steer")]

    def _parameters(self, designs: np.ndarray, config: Any) -> np.ndarray:
        n = designs.shape[0]
        settings = config.guidance
        target = config.target
        gamma = math.radians(target.flight_path_angle_deg)
        p = np.zeros((n, peg.CL_SIZE))
        p[:, peg.CL_T0] = config.mission.vertical_rise_s
        t1 = self._t1(designs)
        p[:, peg.CL_T1] = t1
        p[:, peg.CL_THETA1] = np.radians(designs[:, self.design_names.index("theta1_deg")])
        p[:, peg.CL_HANDOVER] = t1 + settings.handover_delay_s
        p[:, peg.CL_TARGET_RADIUS] = config.earth.radius_m + target.altitude_m
        p[:, peg.CL_TARGET_RADIAL_SPEED] = target.speed_mps * math.sin(gamma)
        p[:, peg.CL_TARGET_HORIZONTAL_SPEED] = target.speed_mps * math.cos(gamma)
        p[:, peg.CL_CYCLE] = settings.cycle_s
        p[:, peg.CL_FREEZE] = settings.terminal_freeze_s
        p[:, peg.CL_AGREEMENT] = settings.cutoff_agreement_s
        rate = config.attitude.max_rate_dps
        p[:, peg.CL_RATE_LIMIT] = 0.0 if rate is None else math.radians(rate)
        p[:, peg.CL_GRAVITY_INTEGRATED] = float(settings.radial_model == "integrated")
        orbit = config.mission.target.orbit
        normal = None if orbit is None else orbit.plane_normal()
        if normal is not None:
            p[:, peg.CL_NORMAL_X:peg.CL_NORMAL_Z + 1] = normal
            p[:, peg.CL_SIDEREAL_OFFSET] = config.sidereal_offset_rad
            if orbit.free_injection:
                p[:, peg.CL_ORBIT] = 1.0
                p[:, peg.CL_SEMI_LATUS], p[:, peg.CL_ECCENTRICITY] = orbit.conic(
                    config.earth.radius_m)
                p[:, peg.CL_PERIGEE_ARGUMENT] = math.radians(orbit.argument_of_perigee_deg)
        return p

    def kernel_code(self, config: Any) -> int:
        """CLOSED_LOOP_3D where the target has a plane (an orbit with a node): guidance then
        steers out of the launch plane."""
        orbit = config.mission.target.orbit
        if orbit is not None and orbit.plane_normal() is not None:
            return kernel.CLOSED_LOOP_3D
        return self.code

    def _pitch_events_s(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """t0, t1 and the handover."""
        n = designs.shape[0]
        t1 = self._t1(designs)
        return np.stack([np.full(n, config.mission.vertical_rise_s), t1,
                         t1 + config.guidance.handover_delay_s], axis=1)

    def _cutoff(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """Guidance cuts the engines at the target's inertial speed, watched from handover;
        at the orbit's energy where the injection point is free."""
        out = np.zeros((designs.shape[0], CUTOFF_SIZE))
        orbit = config.mission.target.orbit
        if orbit is not None and orbit.free_injection:
            out[:, CUTOFF_KIND] = Event.ENERGY
            out[:, CUTOFF_VALUE] = target_energy(config)
        else:
            out[:, CUTOFF_KIND] = Event.SPEED_INERTIAL
            out[:, CUTOFF_VALUE] = config.target.speed_mps
        out[:, CUTOFF_ARMED_AT] = self._t1(designs) + config.guidance.handover_delay_s
        return out


_ARC_NODES = peg.ARC_MAX_NODES  # the kernel's table holds this many
_ARC_FRACTIONS = tuple(k / (_ARC_NODES + 1) for k in range(1, _ARC_NODES + 1))
# (lower, upper) pitch of each node, deg: wide around eq. (2)'s arcs and the tabulated optimum
_ARC_BOUNDS_DEG = ((50.0, 90.0), (45.0, 85.0), (35.0, 80.0), (30.0, 70.0), (25.0, 60.0),
                   (20.0, 55.0), (15.0, 50.0))
_BASIC_THETA1_DEG = 25.4  # the eq. (2) arc (t1 free) that the node defaults lie on


def _arc_node(k: int) -> DesignVariable:
    f = _ARC_FRACTIONS[k]
    default = (90.0 - _BASIC_THETA1_DEG) * (1.0 - f) ** 2 + _BASIC_THETA1_DEG
    return DesignVariable(f"theta_n{k + 1}_deg", "deg", *_ARC_BOUNDS_DEG[k],
                          f"pitch at t0 + {k + 1} (t1 - t0) / {_ARC_NODES + 1}",
                          default=round(default, 2))


@registered
class ClosedLoopTabulated(ClosedLoop):
    """``closed-loop`` with a tabulated first arc: the pitch at seven equally spaced times
    of [t0, t1] (k/8 of it) and at t1 are design variables, linear in time between them (and
    from 90 deg at t0); design [t1_s, theta_n1_deg ... theta_n7_deg, theta1_deg]. The
    defaults lie on an eq. (2) arc (theta1 25.4 deg)."""

    name = "closed-loop-tabulated"
    variables: tuple[DesignVariable, ...] = (
        _T1, *(_arc_node(k) for k in range(_ARC_NODES)),
        DesignVariable("theta1_deg", "deg", 15.0, 40.0, "pitch at t1"))
    summary = ("a tabulated first arc (pitch at seven times of it and at t1), then "
               "PEG-family explicit guidance with cut-off on target")

    def _node_columns(self) -> list[int]:
        return [j for j, name in enumerate(self.design_names) if name.startswith("theta_n")]

    def rules(self, designs: np.ndarray, config: Any) -> list[tuple[np.ndarray, str, str]]:
        return [*super().rules(designs, config),
                *(((designs[:, j] < 0) | (designs[:, j] > 90), self.design_names[j],
                   "must be within 0-90 deg") for j in self._node_columns())]

    def _parameters(self, designs: np.ndarray, config: Any) -> np.ndarray:
        p = super()._parameters(designs, config)
        p[:, peg.CL_ARC_NODES] = len(_ARC_FRACTIONS)
        p[:, peg.CL_ARC_PITCH:peg.CL_ARC_PITCH + len(_ARC_FRACTIONS)] = np.radians(
            designs[:, self._node_columns()])
        return p

    def _pitch_events_s(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """t0, t1, the handover and the nodes (kinks of the arc)."""
        t0 = config.mission.vertical_rise_s
        t1 = self._t1(designs)
        nodes = np.stack([t0 + f * (t1 - t0) for f in _ARC_FRACTIONS], axis=1)
        return np.column_stack([super()._pitch_events_s(designs, config), nodes])


def steering_table_rows(time_s: Any, pitch_deg: Any, azimuth_deg: Any,
                        interpolation: str = "cubic") -> np.ndarray:
    """The kernel's steering rows (physics.guidance.STEER_*) of a pitch and azimuth table:
    each run of times between jumps (a time given twice) interpolated on its own, by a
    not-a-knot cubic spline (scipy's CubicSpline; a line through two points, a parabola
    through three) or linearly. The azimuth (from north towards east, deg) becomes the
    kernel's (from east towards north, rad), unwrapped: from one row to the next it turns
    the short way."""
    t = np.asarray(time_s, dtype=float)
    values = np.stack([np.radians(np.asarray(pitch_deg, dtype=float)),
                       np.radians(90.0 - np.asarray(azimuth_deg, dtype=float))])
    jumps = np.flatnonzero(np.diff(t) == 0.0) + 1
    rows = []
    for run in np.split(np.arange(t.size), jumps):
        tr = t[run]
        block = np.zeros((run.size - 1, kernel.STEERING_COLUMNS))
        block[:, kernel.STEER_START] = tr[:-1]
        block[:, kernel.STEER_END] = tr[1:]
        # an azimuth across north (359 then 1 deg) turns by 2 deg, not through the south
        for column, y in ((kernel.STEER_PITCH, values[0, run]),
                          (kernel.STEER_AZIMUTH, np.unwrap(values[1, run]))):
            if interpolation == "cubic":
                coefficients = CubicSpline(tr, y, bc_type="not-a-knot").c
            else:
                coefficients = np.zeros((4, run.size - 1))
                coefficients[2] = np.diff(y) / np.diff(tr)
                coefficients[3] = y[:-1]
            block[:, column:column + 4] = coefficients.T
        rows.append(block)
    return np.ascontiguousarray(np.concatenate(rows))


@registered
class Tabulated(GuidanceLaw):
    """Open loop: the thrust's pitch and azimuth tabulated against time
    (``guidance.steering``, a SteeringTable), flown with yaw from the end of the vertical
    rise; no design variables. The flight ends at the table's last time; elements with
    separation = "t1" leave at the table's t1_s. An optimum of ``ascent optimal``, replayed
    (and dispersed by ``ascent montecarlo``), is its purpose."""

    name = "tabulated"
    code = kernel.TABULATED
    variables: tuple[DesignVariable, ...] = ()
    settings = ("steering",)
    required_settings = ("steering",)
    summary = "open loop: pitch and azimuth tabulated against time (an optimum, replayed)"

    @staticmethod
    def _table(config: Any) -> Any:
        table = config.guidance.steering
        if table is None:
            raise DesignError("law 'tabulated' flies guidance.steering, which this "
                              "configuration does not give")
        return table

    def validate(self, designs: np.ndarray, config: Any) -> None:
        super().validate(designs, config)
        table = self._table(config)
        limit = config.numerics.max_flight_time_s
        if table.time_s[-1] > limit:
            raise DesignError(f"guidance.steering ends at {table.time_s[-1]:g} s, after "
                              f"numerics.max_flight_time_s = {limit:g} s: raise that limit")

    def steering_rows(self, config: Any) -> np.ndarray:
        table = self._table(config)
        return steering_table_rows(table.time_s, table.pitch_deg, table.azimuth_deg,
                                   table.interpolation)

    def _parameters(self, designs: np.ndarray, config: Any) -> np.ndarray:
        return np.zeros((designs.shape[0], 0))

    def _pitch_events_s(self, designs: np.ndarray, config: Any) -> np.ndarray:
        """t0, the table's ends and its jumps."""
        t = np.asarray(self._table(config).time_s, dtype=float)
        jumps = t[1:][np.diff(t) == 0.0]
        times = np.concatenate([[config.mission.vertical_rise_s, t[0], t[-1]], jumps])
        return np.tile(times, (designs.shape[0], 1))

    def _staging_time_s(self, designs: np.ndarray, config: Any) -> np.ndarray:
        t1 = self._table(config).t1_s
        staged = [e.name for e in config.vehicle.elements if e.separation == "t1"]
        if t1 is None and staged:
            raise DesignError(f"element '{staged[0]}' separates at t1: give guidance.steering's "
                              "t1_s (the time it separates)")
        return np.full(designs.shape[0], np.inf if t1 is None else t1)

    def _final_time_s(self, designs: np.ndarray, config: Any) -> np.ndarray | None:
        return np.full(designs.shape[0], self._table(config).time_s[-1])


def law_named(name: str) -> GuidanceLaw:
    """The registered law called ``name``; DesignError listing the laws otherwise."""
    try:
        return LAWS[name]
    except KeyError:
        raise DesignError(f"guidance law '{name}' is not known; choose one of "
                          f"{', '.join(LAWS)}") from None


def law_of(config: Any) -> GuidanceLaw:
    """The law the configuration's ``[guidance]`` table chooses."""
    return LAWS[config.guidance.law]


def all_law_settings() -> tuple[str, ...]:
    """Every law's own settings of the ``[guidance]`` table, in registry order."""
    return tuple(dict.fromkeys(name for law in LAWS.values() for name in law.settings))
