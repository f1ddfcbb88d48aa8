"""robust-ascent: robust optimum ascent trajectories of a satellite launch vehicle.

Implements and extends "Robust Optimum Trajectory Design of a Satellite Launch Vehicle in the
Presence of Uncertainties": the 3-DOF model of eq. (1)-(11), batched and compiled.

The Python API is ``robust_ascent.api`` (every command as a function, with result objects);
``load_config`` and ``simulate`` are here as well.

Importing the package is cheap: ``load_config``, ``simulate``, ``api`` and their types load numpy,
scipy, numba and pydantic on first use (PEP 562), so that the ``ascent`` command can take
Ctrl-C before any of them loads (robust_ascent.entry).
"""

from __future__ import annotations

import sys

from robust_ascent.version import __version__ as __version__

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing (mypy reads the name)
if TYPE_CHECKING:
    from typing import Any

    from robust_ascent import api
    from robust_ascent.config import Config, load_config
    from robust_ascent.simulate import SimulationResult, simulate

__all__ = ["Config", "SimulationResult", "api", "load_config", "simulate"]


def __getattr__(name: str) -> Any:
    """The face's names, loaded on first use (they pull in the numerical libraries)."""
    if name in ("Config", "load_config"):
        # deferred: every command imports the face before it can take Ctrl-C
        from robust_ascent.config import Config, load_config

        globals().update(Config=Config, load_config=load_config)
    elif name in ("SimulationResult", "simulate"):
        # deferred: every command imports the face before it can take Ctrl-C
        from robust_ascent.simulate import SimulationResult, simulate

        globals().update(SimulationResult=SimulationResult, simulate=simulate)
    elif name == "api":
        import robust_ascent.api  # deferred: as above (it binds sys.modules) # noqa: F401

        globals().update(api=sys.modules["robust_ascent.api"])
    else:
        raise AttributeError(f"module 'robust_ascent' has no attribute {name!r}")
    return globals()[name]


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:
    from types import ModuleType
else:
    ModuleType = type(sys)  # types.ModuleType, without loading types


class _Face(ModuleType):
    """The package's module object. Importing the submodule ``simulate`` binds it as an
    attribute of the package; the face keeps the function of that name there instead, as
    the eager ``from robust_ascent.simulate import simulate`` did."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "simulate" and isinstance(value, ModuleType):
            value = value.simulate
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Face
