"""TOML in and out, and one-line error messages that name the offending field."""

from __future__ import annotations

import difflib
import math
import tomllib
import typing
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from robust_ascent.config.models import Config
from robust_ascent.errors import ConfigError
from robust_ascent.guidance import law_named

DEFAULT_CONFIG_RESOURCE = "default.toml"
PACKAGED_VEHICLES = {"paper-slv": "default.toml", "delta-iii": "delta-iii.toml",
                     "delta-iii-gto": "delta-iii-gto.toml"}
"""Packaged configurations by vehicle name (``--vehicle NAME``); paper-slv is the default."""


MAX_MESSAGE = 800
"""Longest description of a validation error; a longer one (huge inputs, names of hundreds
of characters) is cut, so the error stays one readable line."""
MAX_INPUT = 60
"""Longest echo of an offending input value in an error message."""


def printable(text: str) -> str:
    """``text`` with line breaks and other control characters escaped (``\\n``), so that a
    file name or key holding one cannot split a one-line error message."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def read_toml(path: str | Path, prefix: str) -> dict[str, Any]:
    """A TOML file as a dict; any problem is a one-line ConfigError starting with ``prefix``."""
    file = Path(path)
    prefix = printable(prefix)
    _regular_file(file, prefix)
    try:
        return tomllib.loads(file.read_text(encoding="utf-8-sig"))
    except OSError as exc:
        raise ConfigError(f"{prefix}: cannot read it ({exc.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{prefix}: not valid TOML ({exc})") from None
    except (ValueError, RecursionError) as exc:  # a huge integer literal, or deep nesting
        raise ConfigError(f"{prefix}: not usable TOML ({_short(exc)})") from None


def _regular_file(file: Path, prefix: str) -> None:
    """A FIFO or a device would block or never end: only regular files are read."""
    try:
        if file.exists() and not file.is_file():
            raise ConfigError(f"{prefix}: not a regular file (give a TOML file)")
    except OSError as exc:  # e.g. a name too long
        raise ConfigError(f"{prefix}: cannot read it ({exc.strerror})") from None


def _short(exc: BaseException) -> str:
    return _cut(printable(str(exc) or type(exc).__name__), 120)


def _cut(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[:limit - 3] + "..."


def default_config_text(vehicle: str | None = None) -> str:
    """A packaged configuration as TOML text: the paper's vehicle and mission by default, or
    the vehicle named ``vehicle`` (PACKAGED_VEHICLES)."""
    name = "paper-slv" if vehicle is None else vehicle
    if name not in PACKAGED_VEHICLES:
        raise ConfigError(f"vehicle '{printable(name)}' is not packaged; choose one of "
                          f"{', '.join(PACKAGED_VEHICLES)} or give a config file")
    return resources.files("robust_ascent.data").joinpath(PACKAGED_VEHICLES[name]).read_text()


def load_config(path: str | Path | None = None, *, vehicle: str | None = None) -> Config:
    """Read and validate a configuration file; ``None`` gives a packaged one (``vehicle``,
    default the paper's).

    Relative aerodynamic table paths are resolved against the file's folder.
    Raises ConfigError with a one-line message on any problem.
    """
    if path is not None and vehicle is not None:
        raise ConfigError("give a config file or a packaged vehicle, not both")
    if path is None:
        source = "default config" if vehicle is None else f"packaged vehicle {vehicle}"
        return parse_config(default_config_text(vehicle), source=source)
    file = Path(path)
    shown = printable(str(file))
    _regular_file(file, f"config file {shown}")
    try:
        text = file.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise ConfigError(f"cannot read config file {shown}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"config file {shown} is not UTF-8 text (TOML files are)") from None
    config = parse_config(text, source=shown)
    table = config.vehicle.aerodynamics.table
    if _looks_like_path(table) and not Path(table).is_absolute():
        aero = config.vehicle.aerodynamics.model_copy(
            update={"table": str((file.parent / table).resolve())}
        )
        located = config.vehicle.model_copy(update={"aerodynamics": aero})
        config = config.model_copy(update={"vehicle": located})
    return config


def with_law(config: Config, name: str) -> Config:
    """``config`` flying guidance law ``name`` (``--law``): the law's own settings kept where
    they apply, the configured basic design dropped when the law changes; validated again as
    a whole (the target, the basic design and the law must fit), a one-line ConfigError if not.
    """
    law_named(name)
    try:
        guidance = config.guidance.with_law(name)
        if guidance is config.guidance:
            return config
        data = config.toml_data()
        data["guidance"] = guidance.model_dump(exclude_unset=True)
        return type(config).model_validate(data, strict=False)
    except ValidationError as exc:
        raise ConfigError(f"law '{name}': {describe_validation_error(exc, model=Config)}") \
            from None


def _looks_like_path(table: str) -> bool:
    return table.endswith(".csv") or "/" in table or "\\" in table


def parse_config(text: str, source: str = "config") -> Config:
    """Validate TOML text into a Config, raising ConfigError with a one-line message."""
    source = printable(source)
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))  # a BOM some editors write
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {_short(exc)}") from None
    except (ValueError, RecursionError) as exc:  # a huge integer literal, or deep nesting
        raise ConfigError(f"{source}: not usable TOML ({_short(exc)})") from None
    reject_non_finite(data, source)
    data = _over_base(data, source)
    if "vehicle" not in data:
        raise ConfigError(f"{source}: vehicle: required but missing; describe the vehicle, or "
                          f"start from a packaged one with base = \"paper-slv\" (or "
                          f"{', '.join(repr(v) for v in PACKAGED_VEHICLES if v != 'paper-slv')})")
    try:
        return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{source}: {describe_validation_error(exc, model=Config)}") from None


def _over_base(data: dict[str, Any], source: str) -> dict[str, Any]:
    """``base = "paper-slv"`` (a packaged vehicle): the file gives only what it changes.

    Tables merge key by key, at any depth; any other value, arrays included (the vehicle's
    elements), replaces the base's whole. Without ``base`` the file must describe its vehicle;
    the other tables default to the paper's settings, as a study file's do.
    """
    if "base" not in data:
        return data
    base = data.pop("base")
    if not isinstance(base, str) or base not in PACKAGED_VEHICLES:
        raise ConfigError(f"{source}: base: give a packaged vehicle, one of "
                          f"{', '.join(PACKAGED_VEHICLES)}")
    merged = tomllib.loads(default_config_text(base))
    _make_room_for_the_targets(merged, data)
    stack = [(merged, data)]
    while stack:  # iterative: a changed table may be nested deep
        into, changes = stack.pop()
        for key, value in changes.items():
            if isinstance(value, dict) and isinstance(into.get(key), dict):
                stack.append((into[key], value))
            else:
                into[key] = value
    return merged


STATE_TARGETS = ("altitude_m", "speed_mps", "flight_path_angle_deg", "velocity_frame")


def _make_room_for_the_targets(base: dict[str, Any], changes: dict[str, Any]) -> None:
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


def reject_non_finite(data: Any, source: str) -> None:
    """TOML allows nan and inf; no field of ours does, so say which one holds it.

    Walks the tree with a stack, not recursion: a table nested thousands deep (a dotted
    header ``[a.a.a...]``) is valid TOML."""
    stack: list[tuple[tuple[int | str, ...], Any]] = [((), data)]
    while stack:
        loc, value = stack.pop()
        if isinstance(value, dict):
            stack.extend(((*loc, k), v) for k, v in reversed(value.items()))
        elif isinstance(value, list):
            stack.extend(((*loc, i), v) for i, v in reversed(list(enumerate(value))))
        elif isinstance(value, float) and not math.isfinite(value):
            where = _cut(_path(loc), 200)
            raise ConfigError(f"{source}: {where}: {value} is not allowed; give a finite number")


def describe_validation_error(exc: ValidationError,
                              template: str = "ascent config show",
                              model: type[BaseModel] | None = None) -> str:
    """One line naming each failing field (dotted path) and what it allows; an unknown key
    gets the closest known one and the keys its table takes (when ``model``, the validated
    class, is given)."""
    parts = []
    for error in exc.errors(include_url=False):
        where = _dotted(error["loc"])
        kind = error["type"]
        if kind == "extra_forbidden":
            message = _unknown_key(error["loc"], model, template)
        elif kind == "missing":
            message = "required but missing"
        else:
            message = error["msg"].removeprefix("Value error, ")
            if "input" in error and not isinstance(error["input"], dict | list):
                message += f", got {_input(error['input'])}"
        parts.append(f"{where}: {message}" if where else message)
    return _cut(printable("; ".join(parts)), MAX_MESSAGE)


def _unknown_key(loc: tuple[int | str, ...], model: type[BaseModel] | None,
                 template: str) -> str:
    """"unknown key" with the nearest spelling and the keys its table takes, where the
    model can say; otherwise a pointer to the template."""
    known = _keys_at(model, loc[:-1]) if model is not None else None
    if not known:
        return f"unknown key (check its spelling against `{template}`)"
    key = str(loc[-1])
    near = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
    hint = f"did you mean '{near[0]}'? " if near else ""
    return _cut(f"unknown key; {hint}this table takes {', '.join(known)} (see `{template}`)",
                400)


def _keys_at(model: type[BaseModel], loc: tuple[int | str, ...]) -> list[str] | None:
    """The keys of the table at ``loc`` of ``model`` (its TOML names), or None where the
    location leaves the models (a union pydantic names, a free-form table)."""
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue  # an array of tables: its element's model is already current
        fields = getattr(current, "model_fields", None)
        if fields is None or part not in fields:
            return None
        current = _model_in(fields[part].annotation)
        if current is None:
            return None
    fields = getattr(current, "model_fields", None)
    return None if fields is None else [name for name in fields if not name.startswith("_")]


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The one pydantic model inside ``annotation`` (``X | None``, ``list[X]``, ``tuple[X,
    ...]``), or None."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    found = [m for m in map(_model_in, typing.get_args(annotation)) if m is not None]
    return found[0] if len(found) == 1 else None


def _input(value: Any) -> str:
    """The repr of an offending value, cut to MAX_INPUT characters (a 400-digit integer, a
    string of hundreds of characters)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**MAX_INPUT:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    return _cut(repr(value), MAX_INPUT)


def _dotted(loc: tuple[int | str, ...]) -> str:
    # pydantic names the union member it tried ('float', 'str', 'tuple[...]'): the field
    # path is enough
    return _path(tuple(p for p in loc if isinstance(p, int)
                       or not (p in ("float", "str", "int") or "[" in p)))


def _path(loc: tuple[int | str, ...]) -> str:
    """``("vehicle", "elements", 0, "name")`` -> ``vehicle.elements[0].name``, each key
    escaped and cut (a key may hold a line break, or be hundreds of characters)."""
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            name = _cut(printable(part), 60)
            text += f".{name}" if text else name
    return text


def config_to_toml(config: BaseModel) -> str:
    """Serialise a config model back to TOML (round-trips through parse_config)."""
    data = (config.toml_data() if isinstance(config, Config)
            else config.model_dump(mode="json", exclude_none=True))
    return tomli_w.dumps(data)
