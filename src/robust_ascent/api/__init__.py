"""The Python API: the ``ascent`` commands as functions that return result objects.

``simulate`` flies designs; ``montecarlo``, ``sensitivity``, ``optimize``, ``reproduce`` and
``optimal`` run the studies of the commands of those names. Each takes a configuration (a
Config, a packaged vehicle's name such as "delta-iii", a file's path or TOML text) and plain
keyword options, and returns an object whose ``summary`` is the command's ``--json``, with
``to_dataframe()``, ``plot()`` (matplotlib figures) and ``save(folder)`` (the files of
``--out``). Long work shows its progress (``progress=False`` silences it; in Jupyter it is
one line that counts up).

>>> from robust_ascent import api
>>> run = api.montecarlo("paper-slv", samples=200, seed=1, progress=False)  # doctest: +SKIP
>>> run.success_probability, run.to_dataframe().shape  # doctest: +SKIP

(``robust_ascent.api``, not the package itself, holds ``optimize`` and ``optimal``: those
are also the names of the package's optimisation and optimal-control subpackages.)
"""

from robust_ascent.api.progress import Progress
from robust_ascent.api.results import (
    MonteCarloRun,
    OptimalRun,
    OptimizationRun,
    ReproductionRun,
    SensitivityRun,
    SimulationRun,
)
from robust_ascent.api.runs import (
    OPTIMAL_LIMITS,
    ConfigLike,
    DesignLike,
    as_config,
    as_design,
    montecarlo,
    optimal,
    optimize,
    reproduce,
    sensitivity,
    simulate,
)
from robust_ascent.config import Config, load_config
from robust_ascent.simulate import SimulationResult, TrajectoryHistory

__all__ = ["OPTIMAL_LIMITS", "Config", "ConfigLike", "DesignLike", "MonteCarloRun",
           "OptimalRun", "OptimizationRun", "Progress", "ReproductionRun", "SensitivityRun",
           "SimulationResult", "SimulationRun", "TrajectoryHistory", "as_config", "as_design",
           "load_config", "montecarlo", "optimal", "optimize", "reproduce", "sensitivity",
           "simulate"]
