"""Pydantic models of a vehicle and its mission (the paper's Table 2 and targets).

Units are SI (kg, s, N, m, m^2, Pa) except angles, which are degrees in the files and the
models, and radians only inside the physics kernels. Every model forbids unknown keys and
takes numbers strictly (a string where a number belongs is an error, not a coercion).
"""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from robust_ascent.config.messages import describe_validation_error, reject_non_finite
from robust_ascent.config.uncertainty import OneLine, Uncertainty
from robust_ascent.errors import ConfigError, DesignError
from robust_ascent.flight_end import FLIGHT_ENDS, flight_end_help
from robust_ascent.guidance import LAWS, all_law_settings, law_of
from robust_ascent.physics.flight import METHOD_NAMES
from robust_ascent.physics.propulsion import mass_flow_kgps
from robust_ascent.staging import ignition_order

if TYPE_CHECKING:  # the names as types; at run time the Literals come from the registries
    LawName = str
    FlightEndName = str
    MethodName = str
else:
    LawName = Literal[tuple(LAWS)]
    FlightEndName = Literal[tuple(FLIGHT_ENDS)]
    MethodName = Literal[METHOD_NAMES]

SEA_LEVEL_PRESSURE_PA = 101325.0
MAX_EVENT_TIME_S = 86400.0
"""Latest ignition or separation time: a day, the longest numerics.max_flight_time_s."""
_SEPARATION_OF = re.compile(r"^separation:(?P<name>.+)$")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class Element(_Strict):
    """A propulsive element: a booster, a core or a stage (eq. 3-6).

    ``ignition`` is ``"liftoff"``, a time in seconds after lift-off, or ``"separation:NAME"``
    (ignite when element NAME separates: serial staging). ``separation`` is ``"burnout"``,
    ``"t1"`` (the design's first staging time of eq. 2, as the paper's booster), ``"never"``
    (stays attached to the end), or a time in seconds. Propellant loads are fixed: the engines
    stop when the propellant is gone, mass flow being constant (eq. 1, last line).
    """

    name: OneLine = Field(min_length=1)
    engine_count: int = Field(ge=1, le=1000)
    thrust_vac_per_engine_n: float = Field(ge=1.0, le=1e9, description="N, 1 N to 1 GN")
    isp_vac_s: float = Field(ge=1.0, le=1e4, description="s, 1 to 10 000")
    nozzle_exit_area_per_engine_m2: float = Field(ge=0, le=1e3)
    gross_mass_kg: float = Field(gt=0, le=1e8, description="dry + propellant, at most 1e8 kg")
    propellant_mass_kg: float = Field(ge=0)
    ignition: float | str = "liftoff"
    separation: float | str = "burnout"

    @field_validator("ignition")
    @classmethod
    def _ignition_form(cls, value: float | str) -> float | str:
        if isinstance(value, str):
            if value != "liftoff" and not _SEPARATION_OF.match(value):
                raise ValueError(
                    "must be \"liftoff\", a time in s, or \"separation:NAME\" of another element"
                )
        elif not math.isfinite(value) or not 0 <= value <= MAX_EVENT_TIME_S:
            raise ValueError("an ignition time must be a number of seconds within "
                             f"0-{MAX_EVENT_TIME_S:g}")
        return value

    @field_validator("separation")
    @classmethod
    def _separation_form(cls, value: float | str) -> float | str:
        if isinstance(value, str):
            if value not in ("burnout", "t1", "never"):
                raise ValueError("must be \"burnout\", \"t1\", \"never\" or a time in s")
        elif not math.isfinite(value) or not 0 < value <= MAX_EVENT_TIME_S:
            raise ValueError("a separation time must be a number of seconds > 0 and at most "
                             f"{MAX_EVENT_TIME_S:g}")
        return value

    @model_validator(mode="after")
    def _masses_fit(self) -> Element:
        if self.propellant_mass_kg > self.gross_mass_kg:
            raise ValueError(
                f"propellant_mass_kg ({self.propellant_mass_kg:g}) exceeds gross_mass_kg "
                f"({self.gross_mass_kg:g}); gross mass is dry + propellant"
            )
        sea_level_thrust = (
            self.thrust_vac_per_engine_n
            - SEA_LEVEL_PRESSURE_PA * self.nozzle_exit_area_per_engine_m2
        )
        if sea_level_thrust <= 0:
            raise ValueError(
                "nozzle_exit_area_per_engine_m2 is so large that sea-level thrust "
                f"T_vac - p0 A_e = {sea_level_thrust:g} N is not positive (eq. 3)"
            )
        return self

    @property
    def ignites_after(self) -> str | None:
        """Name of the element whose separation ignites this one, if any."""
        if isinstance(self.ignition, str):
            match = _SEPARATION_OF.match(self.ignition)
            return match.group("name") if match else None
        return None

    @property
    def dry_mass_kg(self) -> float:
        return self.gross_mass_kg - self.propellant_mass_kg

    @property
    def mass_flow_kgps(self) -> float:
        """Total mass flow of the element's engines, T_vac / (Isp g0) (eq. 1, eq. 6)."""
        return mass_flow_kgps(self.engine_count * self.thrust_vac_per_engine_n, self.isp_vac_s)


class Aerodynamics(_Strict):
    """Tabulated C_D(M, alpha), C_L(M, alpha) (eq. 7-10) and their reference area S_b."""

    table: OneLine = Field(
        "atlas_slv3c", min_length=1,
        description="a packaged table name, or a path to a CSV with columns "
        "mach,alpha_deg,cd,cl (relative paths are relative to the config file)",
    )
    reference_area_m2: float = Field(gt=0, le=1e4)
    mach_interpolation: Literal["pchip", "linear"] = Field(
        "pchip",
        description="between Mach nodes: 'pchip' (C1 monotone cubic, keeps RK4's order) or "
        "'linear'; always linear in alpha",
    )


class Vehicle(_Strict):
    name: OneLine = "vehicle"
    payload_mass_kg: float = Field(0.0, ge=0, le=1e7)
    elements: tuple[Element, ...] = Field(min_length=1, strict=False)
    aerodynamics: Aerodynamics

    @model_validator(mode="after")
    def _events_resolve(self) -> Vehicle:
        names = [e.name for e in self.elements]
        duplicated = {n for n in names if names.count(n) > 1}
        if duplicated:
            raise ValueError(f"element names must be unique; repeated: {sorted(duplicated)}")
        for element in self.elements:
            parent = element.ignites_after
            if parent is not None and parent not in names:
                raise ValueError(
                    f"element '{element.name}' ignites on separation of '{parent}', "
                    f"which is not an element (elements: {names})"
                )
            if parent is not None and parent == element.name:
                raise ValueError(f"element '{element.name}' cannot ignite on its own separation")
        ignition_order(self.elements)  # ValueError naming an element on a cycle
        if not any(e.ignition in ("liftoff", 0.0) for e in self.elements):
            raise ValueError("no element ignites at lift-off: set ignition = \"liftoff\"")
        by_name = {e.name: e for e in self.elements}
        for element in self.elements:
            parent = element.ignites_after
            if parent is not None and by_name[parent].separation == "never":
                raise ValueError(
                    f"element '{element.name}' ignites on separation of '{parent}', which never "
                    "separates: give the parent a separation event"
                )
            if isinstance(element.ignition, float) and isinstance(element.separation, float) \
                    and element.separation <= element.ignition:
                raise ValueError(
                    f"element '{element.name}' separates at {element.separation:g} s, not after "
                    f"its ignition at {element.ignition:g} s"
                )
        kept = self.payload_mass_kg + sum(
            e.dry_mass_kg for e in self.elements if e.separation == "never")
        if kept <= 0:
            raise ValueError(
                "no mass is left after the last separation: give a payload_mass_kg > 0 or "
                "keep an element with dry mass attached (separation = \"never\")"
            )
        return self

    @property
    def liftoff_mass_kg(self) -> float:
        return self.payload_mass_kg + sum(e.gross_mass_kg for e in self.elements)


class OrbitTarget(_Strict):
    """An injection orbit instead of a state: its size and shape by perigee and apogee
    altitude, or by semi-major axis and eccentricity; optionally its plane (inclination, and
    the node that fixes it in inertial space) and its argument of perigee.

    Without an argument of perigee the flight aims at the perigee (gamma = 0, the state of
    ``Config.target``). With one (and a node) the injection point is free: guidance aims at the
    orbit where the burn ends and cuts the engines at the orbit's energy (docs/model.md,
    "Orbit targets")."""

    perigee_altitude_m: float | None = Field(None, gt=0, le=1e9)
    apogee_altitude_m: float | None = Field(None, gt=0, le=1e9)
    semi_major_axis_m: float | None = Field(
        None, gt=0, le=1e10, description="m, with eccentricity (instead of perigee and "
        "apogee altitude)")
    eccentricity: float | None = Field(None, ge=0, lt=1, description="0 <= e < 1")
    inclination_deg: float | None = Field(
        None, ge=0, le=180,
        description="if given, the launch azimuth is computed from it (leave "
        "mission.launch_azimuth_deg out)")
    node_deg: float | None = Field(
        None, ge=0, lt=360, description="right ascension of the ascending node, deg: "
        "closed-loop guidance then steers into this plane (needs inclination_deg and "
        "mission.launch_right_ascension_deg)")
    argument_of_perigee_deg: float | None = Field(
        None, ge=0, lt=360, description="deg from the ascending node: the injection point "
        "is then free, and the engines cut at the orbit's energy (needs node_deg)")

    @model_validator(mode="after")
    def _ordered(self) -> OrbitTarget:
        by_altitude = (self.perigee_altitude_m, self.apogee_altitude_m)
        by_shape = (self.semi_major_axis_m, self.eccentricity)
        altitude_given = [v is not None for v in by_altitude]
        shape_given = [v is not None for v in by_shape]
        if not ((all(altitude_given) and not any(shape_given))
                or (all(shape_given) and not any(altitude_given))):
            raise ValueError("give perigee_altitude_m and apogee_altitude_m, or "
                             "semi_major_axis_m and eccentricity (one pair, both of it)")
        if (self.apogee_altitude_m is not None and self.perigee_altitude_m is not None
                and self.apogee_altitude_m < self.perigee_altitude_m):
            raise ValueError(
                f"apogee_altitude_m ({self.apogee_altitude_m:g}) is below perigee_altitude_m "
                f"({self.perigee_altitude_m:g}): did you swap them?")
        if self.node_deg is not None and self.inclination_deg is None:
            raise ValueError("node_deg needs inclination_deg (the plane is both)")
        if self.argument_of_perigee_deg is not None and self.node_deg is None:
            raise ValueError("argument_of_perigee_deg needs node_deg: it is measured from the "
                             "ascending node of a plane that guidance steers into")
        return self

    def radii_m(self, earth_radius_m: float) -> tuple[float, float]:
        """(perigee, apogee) radius, m."""
        if self.semi_major_axis_m is not None and self.eccentricity is not None:
            return (self.semi_major_axis_m * (1.0 - self.eccentricity),
                    self.semi_major_axis_m * (1.0 + self.eccentricity))
        assert self.perigee_altitude_m is not None and self.apogee_altitude_m is not None
        return (earth_radius_m + self.perigee_altitude_m,
                earth_radius_m + self.apogee_altitude_m)

    def conic(self, earth_radius_m: float) -> tuple[float, float]:
        """(semi-latus rectum p, m; eccentricity e) of the orbit: e = (r_a - r_p) / (r_a + r_p),
        p = a (1 - e^2)."""
        r_p, r_a = self.radii_m(earth_radius_m)
        e = (r_a - r_p) / (r_a + r_p)
        return 0.5 * (r_p + r_a) * (1.0 - e * e), e

    @property
    def free_injection(self) -> bool:
        """Whether the injection point is free (an argument of perigee is given)."""
        return self.argument_of_perigee_deg is not None

    def plane_normal(self) -> tuple[float, float, float] | None:
        """The plane's unit normal (the orbit's angular momentum direction) in the inertial
        frame of the node, or None without a node: (sin i sin node, -sin i cos node, cos i)."""
        if self.node_deg is None or self.inclination_deg is None:
            return None
        i = math.radians(self.inclination_deg)
        node = math.radians(self.node_deg)
        return (math.sin(i) * math.sin(node), -math.sin(i) * math.cos(node), math.cos(i))


class Target(_Strict):
    """Injection targets h_f, V_f, gamma_f; ``velocity_frame`` applies to V_f and gamma_f.

    With an ``orbit`` table the state targets are derived from it (``Config.target``):
    injection at perigee, inertial, gamma = 0.
    """

    altitude_m: float = Field(200_000.0, gt=0, le=1e9)
    speed_mps: float = Field(7800.0, gt=0, le=1e5)
    flight_path_angle_deg: float = Field(0.0, ge=-90, le=90)
    velocity_frame: Literal["inertial", "relative"] = "inertial"
    orbit: OrbitTarget | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> Target:
        state_fields = ("altitude_m", "speed_mps", "flight_path_angle_deg", "velocity_frame")
        given = [n for n in state_fields if n in self.model_fields_set]
        if self.orbit is not None and given:
            raise ValueError(
                f"give either an orbit table or the state targets, not both (remove "
                f"{', '.join(sorted(given))})")
        return self


class Tolerances(_Strict):
    """How far a result may miss each target and still count as reached (the study's
    feasibility and a Monte Carlo sample's success); defaults are the paper's."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)

    altitude_m: float = Field(1000.0, ge=1e-3, le=1e9, description="m, 1 mm to 1e9 m")
    speed_mps: float = Field(10.0, ge=1e-4, le=1e5, description="m/s, 1e-4 to 1e5")
    flight_path_angle_deg: float = Field(0.1, ge=1e-6, le=180, description="deg, 1e-6 to 180")
    inclination_deg: float = Field(
        0.01, ge=1e-6, le=180, description="deg, a target plane's (orbit node_deg given)")
    node_deg: float = Field(
        0.01, ge=1e-6, le=180, description="deg, a target plane's (orbit node_deg given)")


class Design(_Strict):
    """The design vector x = [t1, tf, theta1] of eq. (16)."""

    t1_s: float = Field(gt=0, le=MAX_EVENT_TIME_S)
    tf_s: float = Field(gt=0, le=MAX_EVENT_TIME_S)
    theta1_deg: float = Field(ge=-180, le=180)

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.t1_s, self.tf_s, self.theta1_deg)


class Mission(_Strict):
    launch_longitude_deg: float = Field(-80.54, ge=-180, le=360)
    launch_latitude_deg: float = Field(28.5, gt=-90, lt=90)
    launch_altitude_m: float = Field(0.0, ge=0, le=1e4, description="m, a pad: 0-10 km")
    launch_azimuth_deg: float = Field(
        90.0, ge=0, lt=360, description="clockwise from north; 90 = due east"
    )
    launch_right_ascension_deg: float | None = Field(
        None, ge=0, lt=360, description="right ascension of the launch site at lift-off "
        "(its local sidereal angle), deg: places target.orbit.node_deg")
    vertical_rise_s: float = Field(10.0, gt=0, le=600, description="t0 of eq. (2)")
    flight_end: FlightEndName = Field("tf", description=flight_end_help())
    target: Target = Target()
    tolerances: Tolerances = Field(
        default_factory=Tolerances,
        description="how far a flight may miss the target and end 'ok' (else 'off_target'); "
        "studies count success with them unless given their own")
    basic_design: Design = Design(t1_s=153.54, tf_s=365.49, theta1_deg=25.34)

    @model_validator(mode="after")
    def _azimuth_or_inclination(self) -> Mission:
        orbit = self.target.orbit
        if orbit is not None and orbit.inclination_deg is not None:
            lat = abs(self.launch_latitude_deg)
            inc = orbit.inclination_deg
            if min(inc, 180.0 - inc) < lat - 1e-9:
                raise ValueError(
                    f"target.orbit.inclination_deg = {inc:g} cannot be reached by a direct "
                    f"ascent from latitude {self.launch_latitude_deg:g} deg (needs at least "
                    f"{lat:g} deg)")
            if "launch_azimuth_deg" in self.model_fields_set:
                raise ValueError(
                    "target.orbit.inclination_deg sets the launch azimuth: remove "
                    "launch_azimuth_deg, or the inclination")
        if orbit is not None and orbit.node_deg is not None \
                and self.launch_right_ascension_deg is None:
            raise ValueError("target.orbit.node_deg needs launch_right_ascension_deg (the "
                             "launch site's right ascension at lift-off) to place the node")
        return self


class Earth(_Strict):
    """Spherical rotating Earth with inverse-square gravity (eq. 11)."""

    radius_m: float = Field(6_371_000.0, ge=1e5, le=1e8, description="m, 100 km to 100 000 km")
    surface_gravity_mps2: float = Field(9.80665, ge=0.01, le=100)
    rotation_rate_radps: float = Field(7.2921159e-5, ge=0, le=1e-2)
    atmosphere: Literal["us76", "exponential"] = Field(
        "us76", description="'us76' (U.S. Standard Atmosphere 1976) or 'exponential' "
        "(rho = sea_level_density_kgpm3 exp(-h / scale_height_m), isothermal)")
    sea_level_density_kgpm3: float = Field(
        1.225, gt=0, le=1e3, description="kg/m^3, the exponential atmosphere's rho at h = 0")
    scale_height_m: float = Field(
        7200.0, ge=100, le=1e6, description="m, the exponential atmosphere's scale height")

    @model_validator(mode="after")
    def _exponential_settings(self) -> Earth:
        if self.atmosphere != "exponential":
            # a default value is let through: a dumped configuration reloads as it was
            given = sorted(name for name in ("sea_level_density_kgpm3", "scale_height_m")
                           if getattr(self, name) != type(self).model_fields[name].default)
            if given:
                raise ValueError(f"{given[0]} is a setting of atmosphere = \"exponential\": "
                                 "remove it or set earth.atmosphere = \"exponential\"")
        return self


METHODS = METHOD_NAMES
"""The stepping methods by name, in the order of the kernel's codes (physics.flight)."""


class Numerics(_Strict):
    """How eq. (1) is integrated (docs/model.md, "Numerics"): ``method`` 'dopri5' (adaptive
    Dormand-Prince 5(4), ``tolerance`` and ``max_step_s``) or 'rk4' (fixed steps of ``step_s``).
    Either ends its steps exactly on every event."""

    method: MethodName = "dopri5"
    step_s: float = Field(
        2.0, ge=1e-3, le=60, description="RK4 step (method 'rk4'; for 'dopri5' the history's "
        "row spacing and the longest RK4 step on a guidance cycle); steps end on every event")
    tolerance: float = Field(
        1e-7, ge=1e-12, le=1e-3,
        description="relative error per step (method 'dopri5'): smaller is more accurate")
    max_step_s: float = Field(
        20.0, ge=0.01, le=600, description="longest step, s (method 'dopri5')")
    max_flight_time_s: float = Field(
        3600.0, gt=0, le=86400, description="designs whose final time exceeds this are refused"
    )
    heading_hold_above_deg: float = Field(
        89.0,
        ge=80,
        le=89.5,
        description="psi is held while gamma is above this angle (eq. 1 is singular at 90 deg)",
    )


LAW_SETTINGS = all_law_settings()
"""The laws' own fields of ``[guidance]`` (each law names its own: GuidanceLaw.settings)."""


MAX_STEERING_POINTS = 100_000


class SteeringTable(_Strict):
    """The tabulated law's steering (``[guidance.steering]``): the thrust's pitch above the
    local horizontal and its azimuth (from north towards east, as the launch azimuth) against
    time after lift-off, flown open loop from the end of the vertical rise; before the
    table's first time its first values, after its last time its last values. The table's
    last time is the law's tf: with ``mission.flight_end = "tf"`` the engines cut there (a
    "speed" or "energy" cut-off ends the flight when it is met instead). A time given twice
    marks a jump: the rows before it end there and those after start there, interpolated
    apart (``interpolation``: a cubic spline through each run of rows, not-a-knot, or
    linear); from one row to the next the azimuth turns the short way. The optimal-control
    solve writes one from its optimum (robust_ascent.optimal.output.replay_config)."""

    time_s: list[float] = Field(min_length=2, max_length=MAX_STEERING_POINTS)
    pitch_deg: list[float] = Field(min_length=2, max_length=MAX_STEERING_POINTS)
    azimuth_deg: list[float] = Field(min_length=2, max_length=MAX_STEERING_POINTS)
    interpolation: Literal["cubic", "linear"] = "cubic"
    t1_s: float | None = Field(
        None, ge=0, le=MAX_EVENT_TIME_S, description="s: when the elements with separation = "
        "\"t1\" separate (needed where the vehicle has such elements)")

    @model_validator(mode="after")
    def _a_table(self) -> SteeringTable:
        n = len(self.time_s)
        for name in ("pitch_deg", "azimuth_deg"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} has {len(getattr(self, name))} values and time_s "
                                 f"{n}: give one per time")
        for name in ("time_s", "pitch_deg", "azimuth_deg"):
            values = getattr(self, name)
            bad = next((i for i, v in enumerate(values) if not math.isfinite(v)), None)
            if bad is not None:
                raise ValueError(f"{name}[{bad}] is {values[bad]}: give finite numbers")
        times = self.time_s
        if times[0] < 0:
            raise ValueError(f"time_s[0] = {times[0]:g} s: times are after lift-off (>= 0)")
        for i in range(1, n):
            if times[i] < times[i - 1]:
                raise ValueError(f"time_s[{i}] = {times[i]:g} s is before time_s[{i - 1}] = "
                                 f"{times[i - 1]:g} s: give the times in order")
            if i > 1 and times[i] == times[i - 1] == times[i - 2]:
                raise ValueError(f"time_s[{i}] = {times[i]:g} s is given three times: a time "
                                 "repeats at most once (a jump)")
        if times[1] == times[0] or times[-1] == times[-2]:
            raise ValueError("time_s repeats its first or last time: a jump needs rows on "
                             "both sides")
        bad = next((i for i, v in enumerate(self.pitch_deg) if abs(v) > 90.0), None)
        if bad is not None:
            raise ValueError(f"pitch_deg[{bad}] = {self.pitch_deg[bad]:g}: must be within "
                             "-90 and 90 deg")
        return self


class Guidance(_Strict):
    """The guidance law (robust_ascent.guidance) and its settings; docs/model.md, "Guidance".

    ``design`` is the design flown when none is given, keyed by the law's design names
    (default: the mission's basic design, as far as the law shares its variables). The other
    fields are the settings of the law that names them (``GuidanceLaw.settings``):
    ``cycle_s``, ``terminal_freeze_s`` and ``handover_delay_s`` belong to 'closed-loop',
    ``steering`` (SteeringTable) to 'tabulated', which needs it.
    """

    law: LawName = "paper"
    design: dict[str, float] | None = Field(None, strict=False)
    cycle_s: float = Field(2.0, ge=0.1, le=30, description="guidance cycle (closed-loop)")
    terminal_freeze_s: float = Field(
        5.0, ge=0, le=120,
        description="stop re-solving this long before the predicted cut-off (closed-loop)")
    handover_delay_s: float = Field(
        0.0, ge=0, le=600, description="hold theta1 this long after t1 before the first "
        "guidance cycle (closed-loop)")
    cutoff_agreement_s: float = Field(
        1.0, gt=0, le=600, description="a cut-off is guidance's own ('ok') only within this "
        "of the cut-off its last solution predicted; else 'unconverged' (closed-loop)")
    radial_model: Literal["compensated", "integrated"] = Field(
        "compensated", description="'compensated': sin(theta) = A + B t + (g - v^2 / r) / a "
        "(PEG's form); 'integrated': sin(theta) = A + B t, gravity integrated along the "
        "predicted path (UPFG's form: continuous across staging; for upper stages of low "
        "thrust-to-weight) (closed-loop)")
    steering: SteeringTable | None = Field(
        None, description="the thrust's pitch and azimuth against time (tabulated)")

    @model_validator(mode="after")
    def _settings_of_the_law(self) -> Guidance:
        law = LAWS[self.law]
        missing = [n for n in law.required_settings if getattr(self, n) is None]
        if missing:
            raise ValueError(f"guidance.{missing[0]} is missing: law '{self.law}' cannot fly "
                             f"without it (give [guidance.{missing[0]}]; an optimal-control "
                             "solve writes one in its replay.toml)")
        foreign = [n for n in LAW_SETTINGS
                   if n in self.model_fields_set and n not in law.settings]
        if foreign:
            owner = next(other.name for other in LAWS.values() if foreign[0] in other.settings)
            raise ValueError(f"{foreign[0]} is a setting of law '{owner}', not of "
                             f"'{self.law}': remove it or choose law = \"{owner}\"")
        if self.design is not None:
            names = law.design_names
            if set(self.design) != set(names):
                raise ValueError(f"design must give exactly {', '.join(names)} for law "
                                 f"'{self.law}' (got {', '.join(self.design) or 'none'})")
            if not all(math.isfinite(v) for v in self.design.values()):
                raise ValueError("design values must be finite numbers")
        return self

    def with_law(self, law: str) -> Guidance:
        """These settings for another law: its own settings kept where they apply."""
        if law == self.law:
            return self
        keep = {n: getattr(self, n) for n in LAWS[law].settings if n in self.model_fields_set}
        return Guidance(law=law, **keep)


class Attitude(_Strict):
    """Attitude limits that the vehicle's control keeps whatever a law commands (docs/model.md,
    "Attitude limits"); each is off when left out."""

    max_rate_dps: float | None = Field(
        None, gt=0, le=1000, description="deg/s: a new guidance command is flown as a ramp "
        "at this rate, not a step (handover, staging, every update)")
    max_alpha_deg: float | None = Field(
        None, gt=0, le=90, description="deg: |angle of attack| at most this where the "
        "dynamic pressure is at least alpha_limit_min_q_pa")
    alpha_limit_min_q_pa: float = Field(
        0.0, ge=0, le=1e6, description="Pa: max_alpha_deg holds where q is at least this "
        "(0: everywhere)")
    max_q_alpha_kpa_deg: float | None = Field(
        None, gt=0, le=1e5, description="kPa deg: q |angle of attack| at most this")

    @model_validator(mode="after")
    def _floor_qualifies_a_limit(self) -> Attitude:
        # a default value is let through: a dumped configuration reloads as it was
        if self.alpha_limit_min_q_pa != 0.0 and self.max_alpha_deg is None:
            raise ValueError("alpha_limit_min_q_pa only qualifies max_alpha_deg: set "
                             "max_alpha_deg too, or remove it")
        return self


class OptimalControl(_Strict):
    """How ``ascent optimal`` transcribes and solves the optimal ascent (docs/model.md,
    "Optimal control"): its path limits (each off when left out) and its mesh."""

    vertical_rise: bool = Field(
        True, description="rise along the local vertical for mission.vertical_rise_s first; "
        "false: the thrust axis is free from lift-off (the Delta III benchmark)")
    max_alpha_deg: float | None = Field(
        None, gt=0, le=90, description="deg: angle of attack at most this after the rise")
    max_dynamic_pressure_kpa: float | None = Field(
        None, gt=0, le=1e4, description="kPa: dynamic pressure at most this")
    max_q_alpha_kpa_deg: float | None = Field(
        None, gt=0, le=1e5, description="kPa deg: q |angle of attack| at most this")
    max_axial_g: float | None = Field(
        None, gt=0, le=100, description="g: sensed acceleration along the axis at most this")
    intervals: int = Field(40, ge=4, le=5000, description="mesh intervals of the first mesh")
    mass_tolerance_kg: float = Field(
        1.0, gt=0, le=1e4, description="kg: the mesh is refined until the final mass moves "
        "by less than this")
    max_refinements: int = Field(4, ge=1, le=8, description="mesh refinements at most")
    time_limit_s: float = Field(120.0, gt=0, le=86400, description="s: IPOPT's limit per mesh")


STATE_TARGETS = ("altitude_m", "speed_mps", "flight_path_angle_deg", "velocity_frame")


def make_room_for_the_targets(base: dict[str, Any], changes: dict[str, Any]) -> None:
    """A target is a state or an orbit, a direction an azimuth or an inclination: what the
    file gives of one replaces the base's other, which a partial file could not remove."""
    new_mission = changes.get("mission")
    base_mission = base.get("mission")
    if not isinstance(new_mission, dict) or not isinstance(base_mission, dict):
        return
    new_target = new_mission.get("target")
    base_target = base_mission.get("target")
    if isinstance(new_target, dict) and isinstance(base_target, dict):
        if "orbit" in new_target:
            for key in STATE_TARGETS:
                if key not in new_target:
                    base_target.pop(key, None)
        elif any(key in new_target for key in STATE_TARGETS):
            base_target.pop("orbit", None)
    orbit = new_target.get("orbit") if isinstance(new_target, dict) else None
    if isinstance(orbit, dict) and "inclination_deg" in orbit:
        base_mission.pop("launch_azimuth_deg", None)
    if "launch_azimuth_deg" in new_mission and isinstance(base_target, dict):
        base_orbit = base_target.get("orbit")
        if isinstance(base_orbit, dict):
            base_orbit.pop("inclination_deg", None)


def merge_tables(into: dict[str, Any], changes: dict[str, Any]) -> None:
    """``changes`` into ``into``: tables merge key by key, at any depth; any other value,
    arrays included (the vehicle's elements), replaces the old whole."""
    stack = [(into, changes)]
    while stack:  # iterative: a changed table may be nested deep
        table, given = stack.pop()
        for key, value in given.items():
            if isinstance(value, dict) and isinstance(table.get(key), dict):
                stack.append((table[key], value))
            else:
                table[key] = value


def _nested(changes: dict[str, Any]) -> dict[str, Any]:
    """Dotted keys (``"vehicle.payload_mass_kg"``) as nested tables, merged in order."""
    out: dict[str, Any] = {}
    for key, value in changes.items():
        if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
            raise ConfigError(f"config: {key!r}: give a field's dotted path, such as "
                              "'vehicle.payload_mass_kg'")
        *parents, last = key.split(".")
        table: dict[str, Any] = {}
        leaf = table
        for part in parents:
            leaf[part] = {}
            leaf = leaf[part]
        leaf[last] = _plain(value)
        merge_tables(out, table)
    return out


def _plain(value: Any) -> Any:
    """Mappings as dicts and tuples as lists, at any depth: what a TOML file would give."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


class Config(_Strict):
    """A whole run configuration: the vehicle, its mission, the Earth model and numerics."""

    vehicle: Vehicle
    mission: Mission = Mission()
    guidance: Guidance = Guidance()
    attitude: Attitude = Attitude()
    earth: Earth = Earth()
    numerics: Numerics = Numerics()
    uncertainty: Uncertainty = Field(default_factory=Uncertainty)
    optimal: OptimalControl = OptimalControl()

    def replace(self, changes: dict[str, Any] | None = None, /, **tables: Any) -> Config:
        """A new configuration with ``changes`` applied, validated as a whole as a config file
        is: keys are dotted paths (``{"vehicle.payload_mass_kg": 500.0}``) or tables
        (``{"vehicle": {"payload_mass_kg": 500.0}}``); tables merge key by key, any other
        value (the list of elements included) replaces the old; keyword arguments are
        top-level tables (``replace(numerics={"tolerance": 1e-9})``). A state target given
        replaces an orbit and the other way round, as in a file over ``base``. Raises
        ConfigError with the one-line message ``ascent config check`` gives such a file."""
        given = _nested({**(changes or {}), **tables})
        reject_non_finite(given, "config")
        data = self.toml_data()
        make_room_for_the_targets(data, given)
        merge_tables(data, given)
        try:
            return type(self).model_validate(data)
        except ValidationError as exc:
            raise ConfigError(f"config: {describe_validation_error(exc, model=Config)}") \
                from None

    def toml_data(self) -> dict[str, Any]:
        """The configuration as TOML-ready data, without the settings that do not apply (the
        closed-loop settings of another law, the state targets beside an orbit, the launch
        azimuth beside a target inclination), so that it reloads to the same Config."""
        data = self.model_dump(mode="json", exclude_none=True)
        own = law_of(self).settings
        for name in LAW_SETTINGS:
            if name not in own:
                data["guidance"].pop(name, None)
        if self.attitude.max_alpha_deg is None:  # the q floor qualifies that limit only
            data["attitude"].pop("alpha_limit_min_q_pa")
        if not data["attitude"]:
            del data["attitude"]
        if self.earth.atmosphere != "exponential":
            for name in ("sea_level_density_kgpm3", "scale_height_m"):
                data["earth"].pop(name)
        orbit = self.mission.target.orbit
        if orbit is not None:
            data["mission"]["target"] = {"orbit": data["mission"]["target"]["orbit"]}
            if orbit.inclination_deg is not None:
                data["mission"].pop("launch_azimuth_deg", None)
        return data

    @property
    def mu_m3ps2(self) -> float:
        """Gravitational parameter g0 r0^2 of eq. (11)."""
        return self.earth.surface_gravity_mps2 * self.earth.radius_m**2

    @property
    def target(self) -> Target:
        """The injection state targets (h, V, gamma), derived from an orbit target if given:
        perigee altitude, perigee speed sqrt(mu (2 / r_p - 1 / a)), gamma 0, inertial."""
        target = self.mission.target
        orbit = target.orbit
        if orbit is None:
            return target
        r_p, r_a = orbit.radii_m(self.earth.radius_m)
        speed = math.sqrt(self.mu_m3ps2 * (2.0 / r_p - 2.0 / (r_p + r_a)))
        return Target(altitude_m=r_p - self.earth.radius_m, speed_mps=speed,
                      flight_path_angle_deg=0.0, velocity_frame="inertial")

    @property
    def sidereal_offset_rad(self) -> float:
        """Inertial longitude of a point less its longitude at lift-off: the launch site's
        right ascension less its longitude (0 when no right ascension is given)."""
        ra = self.mission.launch_right_ascension_deg
        if ra is None:
            return 0.0
        return math.radians(ra - self.mission.launch_longitude_deg)

    @property
    def launch_azimuth_deg(self) -> float:
        """The mission's launch azimuth or, with a target inclination, its analytic estimate:
        the inertial azimuth asin(cos i / cos lat), corrected for the launch site's eastward
        speed at the target's perigee speed (Vallado, Fundamentals of Astrodynamics, 4th ed.,
        sec. 6.4); ``plan.target_azimuth_deg`` refines it on the nominal flight."""
        mission = self.mission
        orbit = mission.target.orbit
        if orbit is None or orbit.inclination_deg is None:
            return mission.launch_azimuth_deg
        lat = math.radians(mission.launch_latitude_deg)
        ratio = math.cos(math.radians(orbit.inclination_deg)) / math.cos(lat)
        beta = math.asin(max(-1.0, min(1.0, ratio)))
        v_orbit = self.target.speed_mps
        v_site = self.earth.rotation_rate_radps * self.earth.radius_m * math.cos(lat)
        beta_rel = math.atan2(v_orbit * math.sin(beta) - v_site, v_orbit * math.cos(beta))
        return math.degrees(beta_rel) % 360.0

    @model_validator(mode="after")
    def _perigee_above_the_surface(self) -> Config:
        """First of the checks: the others read the perigee state (``target``)."""
        orbit = self.mission.target.orbit
        if orbit is not None and orbit.semi_major_axis_m is not None:
            r_p, _ = orbit.radii_m(self.earth.radius_m)
            if r_p <= self.earth.radius_m:
                raise ValueError(
                    f"mission.target.orbit: semi_major_axis_m (1 - eccentricity) = {r_p:.0f} m "
                    f"puts the perigee below the surface (earth.radius_m = "
                    f"{self.earth.radius_m:.0f} m)")
        return self

    @model_validator(mode="after")
    def _basic_design_flies(self) -> Config:
        """The design flown by default passes the law's own checks (the one copy of them)."""
        law = law_of(self)
        where = "guidance.design" if self.guidance.design is not None else "mission.basic_design"
        try:
            law.validate(law.as_designs(law.basic_design(self)), self)
        except DesignError as exc:
            raise ValueError(f"{where}: {exc}") from None
        return self

    @model_validator(mode="after")
    def _laws_take_the_target(self) -> Config:
        if self.target.velocity_frame == "relative":
            law = law_of(self)
            end = self.mission.flight_end
            what = (f"law '{law.name}'" if law.needs_inertial_target else
                    f"flight_end = \"{end}\"" if FLIGHT_ENDS[end].needs_inertial_target else None)
            if what is not None:
                raise ValueError(f"{what} needs an inertial target: set mission.target."
                                 "velocity_frame = \"inertial\"")
        return self

    @model_validator(mode="after")
    def _uncertain_elements_exist(self) -> Config:
        names = [e.name for e in self.vehicle.elements]
        for i, parameter in enumerate(self.uncertainty.parameters):
            unknown = [n for n in parameter.elements if n not in names]
            if unknown:
                raise ValueError(
                    f"uncertainty.parameters[{i}].elements: {unknown} are not elements "
                    f"(elements: {names})"
                )
        return self

    @model_validator(mode="after")
    def _lifts_off(self) -> Config:
        thrust = sum(
            e.engine_count
            * (e.thrust_vac_per_engine_n - SEA_LEVEL_PRESSURE_PA * e.nozzle_exit_area_per_engine_m2)
            for e in self.vehicle.elements
            if e.ignition in ("liftoff", 0.0)
        )
        weight = self.vehicle.liftoff_mass_kg * self.earth.surface_gravity_mps2
        if thrust <= weight:
            raise ValueError(
                f"lift-off thrust {thrust:.6g} N does not exceed weight {weight:.6g} N "
                "(thrust-to-weight must be > 1): add thrust or remove mass"
            )
        return self
