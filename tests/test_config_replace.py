"""Config editing from Python (``Config.replace``) and ``load_config``'s three inputs: an
edit is validated as a file is, and a bad one raises the one-line message that
``ascent config check`` gives the same change written in a file."""

from __future__ import annotations

import copy
import tomllib

import pytest
import tomli_w

from robust_ascent.cli import main
from robust_ascent.config import config_to_toml, default_config_text, load_config, parse_config
from robust_ascent.errors import ConfigError


@pytest.fixture(scope="module")
def config():
    return load_config()


def test_dotted_paths_tables_and_keywords(config) -> None:
    assert config.replace({"vehicle.payload_mass_kg": 500.0}).vehicle.payload_mass_kg == 500.0
    assert config.replace({"vehicle": {"payload_mass_kg": 600}}).vehicle.payload_mass_kg == 600
    edited = config.replace(numerics={"tolerance": 1e-9}, mission={"vertical_rise_s": 8.0})
    assert edited.numerics.tolerance == 1e-9 and edited.mission.vertical_rise_s == 8.0
    assert edited.vehicle == config.vehicle  # the rest as it was
    assert config.vehicle.payload_mass_kg == 0.0  # the original is untouched (frozen)
    # a list replaces the old whole; tuples are taken as lists
    elements = [e.model_dump() for e in config.vehicle.elements]
    elements[0]["name"] = "strap-on"
    renamed = config.replace({"vehicle.elements": tuple(elements)})
    assert [e.name for e in renamed.vehicle.elements] == [
        "strap-on", *(e.name for e in config.vehicle.elements[1:])]


def test_an_orbit_replaces_the_state_target(config) -> None:
    orbit = {"perigee_altitude_m": 200e3, "apogee_altitude_m": 400e3}
    edited = config.replace({"mission.target.orbit": orbit})
    assert edited.mission.target.orbit is not None


@pytest.mark.parametrize("changes, toml", [
    ({"vehicle.payload_mass_kg": -1e6}, "[vehicle]\npayload_mass_kg = -1e6\n"),
    ({"vehicle.payload_mass_kg": "heavy"}, '[vehicle]\npayload_mass_kg = "heavy"\n'),
    ({"vehicle.paylod_mass_kg": 1.0}, "[vehicle]\npaylod_mass_kg = 1.0\n"),
    ({"numerics.tolerance": float("nan")}, "[numerics]\ntolerance = nan\n"),
    ({"guidance.law": "bogus"}, '[guidance]\nlaw = "bogus"\n'),
])
def test_a_bad_edit_says_what_config_check_says(config, changes, toml, tmp_path, capsys):
    with pytest.raises(ConfigError) as info:
        config.replace(changes)
    edited = str(info.value)
    assert "\n" not in edited
    path = tmp_path / "bad.toml"
    path.write_text('base = "paper-slv"\n' + toml)
    assert main(["config", "check", str(path)]) == 2
    printed = capsys.readouterr().err.strip()
    # the same message after the source: "config: ..." and "error: config file ...: ..."
    assert edited.split(": ", 1)[1] in printed


def test_load_config_takes_a_name_or_text(config) -> None:
    assert load_config("delta-iii").vehicle.name == load_config(vehicle="delta-iii").vehicle.name
    assert load_config(config_to_toml(config)) == config
    with pytest.raises(ConfigError, match="nor is it a packaged vehicle"):
        load_config("no-such-vehicle")


@pytest.mark.parametrize("vehicle", ["paper-slv", "delta-iii"])
def test_every_field_the_fuzz_suite_sets_says_the_same(vehicle) -> None:
    """Every leaf of the packaged config outside arrays (a dotted path names it) at each of
    the fuzz suite's edge values (tests/test_fuzz.py: EDGE_VALUES), once through
    ``Config.replace`` and once written in a file: both accept it, or both raise the same
    one-line message."""
    from fuzz_support import node, paths
    from test_fuzz import EDGE_VALUES

    base = tomllib.loads(default_config_text(vehicle))
    config = parse_config(default_config_text(vehicle))
    leaves = [p for p in paths(base) if all(isinstance(part, str) for part in p)
              and not isinstance(node(base, p), dict | list)]
    assert len(leaves) >= 30
    for path in leaves:
        for value in EDGE_VALUES:
            doc = copy.deepcopy(base)
            node(doc, path[:-1])[path[-1]] = value
            try:
                from_file = parse_config(tomli_w.dumps(doc))
            except ConfigError as exc:
                with pytest.raises(ConfigError) as edited:
                    config.replace({".".join(path): value})
                assert str(edited.value) == str(exc), (path, value)
            else:
                assert config.replace({".".join(path): value}) == from_file, (path, value)
