"""US76 atmosphere kernel for the integrator's inner loop: O(1) table look-up, no files.

The table (built by :func:`kernel_table_from_columns`, loaded by
``robust_ascent.data.us76.load_us76_table``) holds, on the uniform grid altitude = i * spacing
from 0 m, the columns [temperature_k, ln(pressure_pa), ln(density_kgpm3), speed_of_sound_mps]
of the full model ``robust_ascent.physics.us76_model``, with p and rho above 86 km anchored to
the standard's printed values (a factor within 8e-5 of 1; tools/make_us76_table.py).
Interpolation is linear in T and a and linear in ln p and ln rho (exact for an isothermal
layer's exponential decay).
"""

from __future__ import annotations

import math

import numpy as np

from robust_ascent.physics.jit import inline_kernel

TABLE_COLUMNS = ("temperature_k", "log_pressure_pa", "log_density_kgpm3", "speed_of_sound_mps")


@inline_kernel
def atmosphere(
    altitude_m: float, table: np.ndarray, spacing_m: float
) -> tuple[float, float, float, float]:
    """(temperature K, pressure Pa, density kg/m^3, speed of sound m/s) at ``altitude_m``.

    ``table`` is float64, C-contiguous, shape (n, 4), n >= 2, on altitude = i * spacing_m.
    Below 0 m: the sea-level row. Above the last row: T and a held, ln p and ln rho
    extrapolated with the last interval's slope. NaN altitude gives NaN.
    """
    x = altitude_m / spacing_m
    last = table.shape[0] - 1
    if x < last:
        if x <= 0.0:
            return table[0, 0], math.exp(table[0, 1]), math.exp(table[0, 2]), table[0, 3]
        i = int(x)
        f = x - i
        t0 = table[i, 0]
        lp0 = table[i, 1]
        lr0 = table[i, 2]
        a0 = table[i, 3]
        return (
            t0 + f * (table[i + 1, 0] - t0),
            math.exp(lp0 + f * (table[i + 1, 1] - lp0)),
            math.exp(lr0 + f * (table[i + 1, 2] - lr0)),
            a0 + f * (table[i + 1, 3] - a0),
        )
    if x >= last:
        f = x - last
        lp = table[last, 1] + f * (table[last, 1] - table[last - 1, 1])
        lr = table[last, 2] + f * (table[last, 2] - table[last - 1, 2])
        return table[last, 0], math.exp(lp), math.exp(lr), table[last, 3]
    return math.nan, math.nan, math.nan, math.nan


def exponential_table(density_kgpm3: float, scale_height_m: float, gravity_mps2: float,
                      gas_constant_jpkgk: float = 287.053, heat_ratio: float = 1.4
                      ) -> tuple[np.ndarray, float]:
    """(kernel table, spacing_m) of an isothermal exponential atmosphere rho = rho0 exp(-h/H).

    Two rows, h = 0 and h = H: ln rho (and ln p) are linear in h, so :func:`atmosphere`'s
    interpolation and its extrapolation above the last row are exact at every altitude. The
    temperature is the one whose hydrostatic scale height is H, T = g0 H / R (246 K for
    H = 7200 m), p = rho R T (p0 = rho0 g0 H, 86.5 kPa for 1.225 kg/m^3) and a = sqrt(1.4 R T):
    an exponential density alone fixes neither, and they only matter for the Mach number
    and a nozzle's back-pressure.
    """
    temperature = gravity_mps2 * scale_height_m / gas_constant_jpkgk
    altitude = np.array([0.0, scale_height_m])
    density = density_kgpm3 * np.exp(-altitude / scale_height_m)
    pressure = density * gas_constant_jpkgk * temperature
    sound = math.sqrt(heat_ratio * gas_constant_jpkgk * temperature)
    table = kernel_table_from_columns(np.full(2, temperature), pressure, density,
                                      np.full(2, sound))
    return table, scale_height_m


def kernel_table_from_columns(
    temperature_k: np.ndarray,
    pressure_pa: np.ndarray,
    density_kgpm3: np.ndarray,
    speed_of_sound_mps: np.ndarray,
) -> np.ndarray:
    """The (n, 4) float64 C-contiguous table [T, ln p, ln rho, a] that :func:`atmosphere` reads.

    The columns are on the uniform grid altitude = i * spacing from 0 m; p and rho must be > 0.
    """
    columns = [np.asarray(c, dtype=np.float64).ravel() for c in
               (temperature_k, pressure_pa, density_kgpm3, speed_of_sound_mps)]
    n = columns[0].size
    if n < 2 or any(c.size != n for c in columns):
        raise ValueError("kernel_table_from_columns: columns need equal lengths >= 2")
    if not all(np.all(np.isfinite(c)) for c in columns):
        raise ValueError("kernel_table_from_columns: columns must be finite")
    if np.any(columns[1] <= 0.0) or np.any(columns[2] <= 0.0):
        raise ValueError("kernel_table_from_columns: pressure and density must be > 0")
    table = np.empty((n, 4), dtype=np.float64)
    table[:, 0] = columns[0]
    table[:, 1] = np.log(columns[1])
    table[:, 2] = np.log(columns[2])
    table[:, 3] = columns[3]
    return table
