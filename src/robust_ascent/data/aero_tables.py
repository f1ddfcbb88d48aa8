"""Load aerodynamic tables C_D(M, alpha), C_L(M, alpha) (eq. 10) from CSV files."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import PchipInterpolator

from robust_ascent.errors import ConfigError
from robust_ascent.physics.aerodynamics import bracket_index

COLUMNS = ("mach", "alpha_deg", "cd", "cl")


@dataclass(frozen=True)
class AeroTable:
    """A rectilinear table: ``cd[i, j]`` and ``cl[i, j]`` at ``mach[i]``, ``alpha_deg[j]``.

    alpha_deg starts at 0: C_D is taken even and C_L odd in alpha (axisymmetric body).
    """

    mach: np.ndarray
    alpha_deg: np.ndarray
    cd: np.ndarray
    cl: np.ndarray
    source: str

    def kernel_array(self) -> np.ndarray:
        """(4, n_mach, n_alpha): C_D, C_L and their PCHIP slopes in Mach (physics.aerodynamics).

        PCHIP (Fritsch-Carlson) slopes keep the curve monotone between nodes where the data
        are, so the cubic never overshoots the table. Computed once per table: every flight
        plan (each generation, each Monte Carlo chunk) reuses it.
        """
        return self._kernel_array

    def kernel_fields(self, mach_cubic: bool) -> dict[str, Any]:
        """The table as the integrator reads it (the aerodynamic fields of physics.state.Tables),
        cubic Hermite (PCHIP) in Mach or, for ``mach_cubic`` false, linear."""
        mach_index, alpha_index = self._kernel_index
        return {"mach_grid": self.mach, "mach_index": mach_index,
                "alpha_grid_deg": self.alpha_deg, "alpha_index": alpha_index,
                "aero": self._kernel_array, "mach_cubic": bool(mach_cubic)}

    @cached_property
    def _kernel_index(self) -> tuple[np.ndarray, np.ndarray]:
        """(Mach index, alpha index): the O(1) look-up tables of
        physics.aerodynamics.bracket_index, computed once per table."""
        mach_index = bracket_index(self.mach)
        alpha_index = bracket_index(self.alpha_deg)
        for array in (mach_index, alpha_index):
            array.setflags(write=False)
        return mach_index, alpha_index

    @cached_property
    def _kernel_array(self) -> np.ndarray:
        slopes = [PchipInterpolator(self.mach, c, axis=0).derivative()(self.mach)
                  for c in (self.cd, self.cl)]
        array = np.ascontiguousarray(np.stack([self.cd, self.cl, *slopes]), dtype=np.float64)
        array.setflags(write=False)
        return array


def packaged_tables() -> list[str]:
    """Names of the aerodynamic tables shipped with the package."""
    folder = resources.files("robust_ascent.data.aero")
    return sorted(p.name.removesuffix(".csv") for p in folder.iterdir() if p.name.endswith(".csv"))


@lru_cache(maxsize=16)
def load_aero_table(name_or_path: str) -> AeroTable:
    """A packaged table by name (e.g. ``"atlas_slv3c"``) or a CSV file by path."""
    if name_or_path in packaged_tables():
        resource = resources.files("robust_ascent.data.aero").joinpath(f"{name_or_path}.csv")
        return parse_aero_csv(resource.read_text(), source=name_or_path)
    path = Path(name_or_path)
    if not path.is_file():
        raise ConfigError(
            f"vehicle.aerodynamics.table: '{name_or_path}' is neither a packaged table "
            f"({', '.join(packaged_tables())}) nor a CSV file"
        )
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"vehicle.aerodynamics.table: cannot read '{path}' as text: {exc}") \
            from None
    return parse_aero_csv(text, source=str(path))


def parse_aero_csv(text: str, source: str) -> AeroTable:
    """Parse CSV text with columns mach,alpha_deg,cd,cl (``#`` lines are comments)."""
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    where = f"vehicle.aerodynamics.table ({source})"
    if not rows or tuple(c.strip() for c in rows[0]) != COLUMNS:
        raise ConfigError(f"{where}: the header must be '{','.join(COLUMNS)}'")
    for number, row in enumerate(rows[1:], start=1):
        if len(row) != len(COLUMNS):
            raise ConfigError(f"{where}: data row {number} has {len(row)} fields, needs 4")
    try:
        values = np.array([[float(c) for c in row] for row in rows[1:]], dtype=np.float64)
    except ValueError as exc:
        raise ConfigError(f"{where}: non-numeric value ({exc})") from None
    if values.ndim != 2 or values.shape[1] != 4 or len(values) < 4:
        raise ConfigError(f"{where}: needs at least 2 Mach x 2 alpha rows of 4 numbers")
    if not np.all(np.isfinite(values)):
        raise ConfigError(f"{where}: contains NaN or infinite values")
    mach = np.unique(values[:, 0])
    alpha = np.unique(values[:, 1])
    if len(mach) * len(alpha) != len(values) or mach.size < 2 or alpha.size < 2:
        raise ConfigError(f"{where}: rows must form a full mach x alpha_deg grid, each once")
    if mach[0] < 0 or alpha[0] != 0.0:
        raise ConfigError(f"{where}: mach must be >= 0 and alpha_deg must start at 0")
    cd = np.full((mach.size, alpha.size), np.nan)
    cl = np.full_like(cd, np.nan)
    i = np.searchsorted(mach, values[:, 0])
    j = np.searchsorted(alpha, values[:, 1])
    cd[i, j] = values[:, 2]
    cl[i, j] = values[:, 3]
    if np.isnan(cd).any():
        raise ConfigError(f"{where}: rows must form a full mach x alpha_deg grid, each once")
    if (cd < 0).any():
        raise ConfigError(f"{where}: cd must be >= 0")
    if np.any(np.abs(cl[:, 0]) > 1e-12):
        raise ConfigError(f"{where}: cl must be 0 at alpha_deg = 0 (C_L is odd in alpha)")
    for array in (mach, alpha, cd, cl):
        array.setflags(write=False)
    return AeroTable(mach=mach, alpha_deg=alpha, cd=cd, cl=cl, source=source)
