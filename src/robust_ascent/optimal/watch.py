"""Stop IPOPT once the objective has settled on feasible iterates (an iteration callback).

The symbolic tables have corners rounded only within a small width (optimal.model), and on an
arc that rides a state limit (q at its maximum) the multipliers of neighbouring points can
alternate: IPOPT then cycles with the final mass steady to grams and the constraints met, while
its dual infeasibility stalls near 1e-4 and it never declares convergence. The watch records
every iterate that meets the constraints and bounds to ``FEASIBLE`` and stops the solve when
the last ``WINDOW`` of them agree in objective to ``STEADY``; the solve's answer is then the
best of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

FEASIBLE = 1e-8
"""Largest constraint or bound violation (scaled units) of an iterate that counts: IPOPT's
own bound relaxation (bound_relax_factor, 1e-8) lets an iterate sit that far past a bound."""
STEADY = 1e-8
"""Spread of the objective (scaled: 1e-8 of the lift-off mass, 16 g for the paper's vehicle)."""
WINDOW = 12
"""Feasible iterates in a row whose objectives must agree."""
FIRST = 10
"""Iterations before the watch looks (IPOPT's early iterates are not the answer)."""


class SettledWatch(ca.Callback):
    """An IPOPT iteration callback (``iteration_callback``) that keeps the best feasible
    iterate and asks IPOPT to stop once the objective has settled."""

    def __init__(self, nx: int, ng: int, bounds: tuple[np.ndarray, ...]) -> None:
        ca.Callback.__init__(self)
        self.nx = nx
        self.ng = ng
        self.lower_x, self.upper_x, self.lower_g, self.upper_g = bounds
        self.iteration = 0
        self.recent: list[float] = []
        self.best: tuple[float, np.ndarray] | None = None
        self.settled = False
        self.construct("settled_watch", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> Any:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def reset(self) -> None:
        self.iteration = 0
        self.recent = []
        self.best = None
        self.settled = False

    def eval(self, arg: Sequence[Any]) -> list[Any]:
        self.iteration += 1
        x = np.asarray(arg[0]).ravel()
        f = float(arg[1])
        g = np.asarray(arg[2]).ravel()
        violation = max(float(np.max(self.lower_g - g, initial=0.0)),
                        float(np.max(g - self.upper_g, initial=0.0)),
                        float(np.max(self.lower_x - x, initial=0.0)),
                        float(np.max(x - self.upper_x, initial=0.0)))
        if self.iteration <= FIRST or violation > FEASIBLE:
            self.recent = []
            return [0]
        self.recent.append(f)
        if self.best is None or f < self.best[0]:
            self.best = (f, x.copy())
        if len(self.recent) >= WINDOW:
            window = self.recent[-WINDOW:]
            if max(window) - min(window) < STEADY:
                self.settled = True
                return [1]  # IPOPT stops: 'User_Requested_Stop'
        return [0]
