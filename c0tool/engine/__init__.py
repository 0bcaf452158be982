"""The engine layer: plane Poiseuille flow run in PySPH, apart from the pure core.

``spec`` holds what travels between the layers: :class:`RunParams` (everything that
defines one engine run) and :class:`RunResult` (what one run measured). PySPH is an
optional dependency; nothing here imports it at module level.

Modules, one job each: ``kernelmap`` (c0tool kernel -> PySPH class), ``geometry`` (the
lattice particles and direct numpy sums), ``measure`` (the window's accumulators),
``pysph_run`` (the equations of both schemes and :func:`pysph_run.run`, one run),
``verify`` (the paper's c0, one checked run, a sweep), ``results`` (the results file,
format ``c0tool-verify/2``), ``tune`` (the search for the cheapest feasible c0, its
runners and results file), ``fake`` (an analytic stand-in for tests).

May import: the core, numpy, and PySPH inside functions only. Nothing of the study, the
report or the CLI: a figure of the engine's results is drawn by the caller.
"""

from .spec import RunParams, RunResult, SCHEMES, MASS_CHOICES

__all__ = ["RunParams", "RunResult", "SCHEMES", "MASS_CHOICES"]
