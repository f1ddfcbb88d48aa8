"""Algorithm set-ups through pymoo: the paper's binary GA, a real-coded DE, and NSGA-II."""

from __future__ import annotations

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.soo.nonconvex.de import DE
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.core.algorithm import Algorithm
from pymoo.operators.crossover.pntx import TwoPointCrossover
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.bitflip import BitflipMutation
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import BinaryRandomSampling, FloatRandomSampling

from robust_ascent.errors import ArgumentError
from robust_ascent.optimize.problems import Decoder
from robust_ascent.optimize.study import Study

ALGORITHMS: tuple[str, ...] = ("ga", "de", "nsga2")


def make_algorithm(name: str, study: Study, mode: str, lower: np.ndarray, upper: np.ndarray
                   ) -> tuple[Algorithm, Decoder | None]:
    """The pymoo algorithm object and, for the binary GA, its chromosome decoder over
    [lower, upper] (the study's bounds of the law's design variables).

    - ``ga``: the paper's binary-coded GA (study.algorithm documents its operators);
    - ``de``: real-coded differential evolution, DE/rand/1/bin, CR = 0.9, F = 0.5, plus
      pymoo's polynomial mutation of a trial vector with probability 0.1;
    - ``nsga2``: NSGA-II with SBX crossover and polynomial mutation, for ``pareto`` mode.
    """
    if name not in ALGORITHMS:
        raise ArgumentError("algorithm", f"{name}: choose one of {', '.join(ALGORITHMS)}")
    if (mode == "pareto") != (name == "nsga2"):
        raise ArgumentError("mode", "pareto goes with {algorithm} nsga2, and nsga2 with pareto",
                            ("algorithm",))
    a = study.algorithm
    if name == "ga":
        decoder = Decoder(lower, upper, a.bits_per_variable)
        return GA(
            pop_size=a.population,
            sampling=BinaryRandomSampling(),
            crossover=TwoPointCrossover(prob=a.crossover_probability),
            mutation=BitflipMutation(prob=1.0, prob_var=a.mutation_probability),
            eliminate_duplicates=True,
        ), decoder
    if name == "de":
        return DE(pop_size=a.population, sampling=FloatRandomSampling(),
                  variant="DE/rand/1/bin", CR=0.9, F=0.5, jitter=False), None
    return NSGA2(
        pop_size=a.population,
        sampling=FloatRandomSampling(),
        crossover=SBX(prob=a.crossover_probability, eta=15),
        mutation=PM(eta=20),
        eliminate_duplicates=True,
    ), None
