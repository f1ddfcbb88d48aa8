"""Configuration: pydantic models of vehicle, mission, Earth and numerics; TOML in and out."""

from robust_ascent.config.io import (
    config_to_toml,
    default_config_text,
    load_config,
    parse_config,
    with_law,
)
from robust_ascent.config.models import (
    Aerodynamics,
    Config,
    Design,
    Earth,
    Element,
    Mission,
    Numerics,
    Target,
    Vehicle,
)
from robust_ascent.config.uncertainty import UncertainParameter, Uncertainty

__all__ = [
    "Aerodynamics",
    "Config",
    "Design",
    "Earth",
    "Element",
    "Mission",
    "Numerics",
    "Target",
    "UncertainParameter",
    "Uncertainty",
    "Vehicle",
    "config_to_toml",
    "default_config_text",
    "load_config",
    "parse_config",
    "with_law",
]
