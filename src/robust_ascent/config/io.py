"""TOML in and out: configuration files read, validated and written (their one-line
errors: config.messages)."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from robust_ascent.config.messages import (
    describe_validation_error,
    printable,
    reject_non_finite,
    short_error,
)
from robust_ascent.config.models import Config, make_room_for_the_targets, merge_tables
from robust_ascent.errors import ConfigError
from robust_ascent.guidance import law_named

DEFAULT_CONFIG_RESOURCE = "default.toml"
PACKAGED_VEHICLES = {"paper-slv": "default.toml", "delta-iii": "delta-iii.toml",
                     "delta-iii-gto": "delta-iii-gto.toml"}
"""Packaged configurations by vehicle name (``--vehicle NAME``); paper-slv is the default."""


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
        raise ConfigError(f"{prefix}: not usable TOML ({short_error(exc)})") from None


def _regular_file(file: Path, prefix: str) -> None:
    """A FIFO or a device would block or never end: only regular files are read."""
    try:
        if file.exists() and not file.is_file():
            raise ConfigError(f"{prefix}: not a regular file (give a TOML file)")
    except OSError as exc:  # e.g. a name too long
        raise ConfigError(f"{prefix}: cannot read it ({exc.strerror})") from None


def default_config_text(vehicle: str | None = None) -> str:
    """A packaged configuration as TOML text: the paper's vehicle and mission by default, or
    the vehicle named ``vehicle`` (PACKAGED_VEHICLES)."""
    name = "paper-slv" if vehicle is None else vehicle
    if name not in PACKAGED_VEHICLES:
        raise ConfigError(f"vehicle '{printable(name)}' is not packaged; choose one of "
                          f"{', '.join(PACKAGED_VEHICLES)} or give a config file")
    return resources.files("robust_ascent.data").joinpath(PACKAGED_VEHICLES[name]).read_text()


def load_config(path: str | Path | None = None, *, vehicle: str | None = None) -> Config:
    """Read and validate a configuration: a file, a packaged vehicle's name
    (``load_config("delta-iii")``, as ``vehicle=``; a file of that name wins) or TOML text
    (a string with a line break); ``None`` gives a packaged one (``vehicle``, default the
    paper's).

    Relative aerodynamic table paths are resolved against the file's folder (the working
    folder for text). Raises ConfigError with a one-line message on any problem.
    """
    if path is not None and vehicle is not None:
        raise ConfigError("give a config file or a packaged vehicle, not both")
    if isinstance(path, str) and "\n" in path:
        return parse_config(path, source="config text")
    if isinstance(path, str) and path in PACKAGED_VEHICLES and not Path(path).exists():
        path, vehicle = None, path
    if path is None:
        source = "default config" if vehicle is None else f"packaged vehicle {vehicle}"
        return parse_config(default_config_text(vehicle), source=source)
    file = Path(path)
    shown = printable(str(file))
    _regular_file(file, f"config file {shown}")
    try:
        text = file.read_text(encoding="utf-8-sig")
    except OSError as exc:
        hint = (f" (nor is it a packaged vehicle: {', '.join(PACKAGED_VEHICLES)})"
                if isinstance(exc, FileNotFoundError) and not file.suffix else "")
        raise ConfigError(f"cannot read config file {shown}: {exc.strerror}{hint}") from None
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
        raise ConfigError(f"{source}: not valid TOML: {short_error(exc)}") from None
    except (ValueError, RecursionError) as exc:  # a huge integer literal, or deep nesting
        raise ConfigError(f"{source}: not usable TOML ({short_error(exc)})") from None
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
    make_room_for_the_targets(merged, data)
    merge_tables(merged, data)
    return merged


def config_to_toml(config: BaseModel) -> str:
    """Serialise a config model back to TOML (round-trips through parse_config)."""
    data = (config.toml_data() if isinstance(config, Config)
            else config.model_dump(mode="json", exclude_none=True))
    return tomli_w.dumps(data)
