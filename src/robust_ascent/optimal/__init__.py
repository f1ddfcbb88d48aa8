"""Optimal control of the ascent (``ascent optimal``): the free-steering optimum by multi-phase
Radau collocation on CasADi and IPOPT, the upper bound every guided design is measured against
(docs/model.md, "Optimal control"). Needs the optional extra ``robust-ascent[optimal]``.

    from robust_ascent import load_config
    from robust_ascent.optimal import solve_optimal
    result = solve_optimal(load_config(vehicle="delta-iii-gto"))   # 7 529.7 kg
"""

from robust_ascent.optimal.solve import (
    OptimalError,
    OptimalResult,
    OptimalSettings,
    solve_optimal,
)

__all__ = ["OptimalError", "OptimalResult", "OptimalSettings", "solve_optimal"]
