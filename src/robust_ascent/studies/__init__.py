"""Studies built on the flight model: Monte Carlo dispersion, reliability, Sobol sensitivity
and the paper's study end to end (``ascent reproduce``), with the verdicts it draws.

They sit above simulate/plan and the optimiser: they fly batches through those layers and
summarise what came back; nothing below imports from here.
"""
