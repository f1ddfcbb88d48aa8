"""Studies built on the flight model: Monte Carlo dispersion, reliability, Sobol sensitivity
and the paper's study end to end (``ascent reproduce``), with the tables and verdicts it draws.

They sit above simulate/plan and the optimiser: they fly batches through those layers and
summarise what came back; nothing below imports from here, and nothing here imports from
robust_ascent.report (which formats what the studies computed). The reproduction's modules
build on each other in one order: results (the result objects), phrasing and tables (the
rows), verdicts (the claims), guided (the closed-loop extension), reproduce (the run).
"""
