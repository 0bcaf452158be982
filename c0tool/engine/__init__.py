"""The engine layer: plane Poiseuille flow run in PySPH, apart from the pure core.

``spec`` holds what travels between the layers: :class:`RunParams` (everything that
defines one engine run) and :class:`RunResult` (what one run measured). PySPH is an
optional dependency; nothing here imports it at module level.

Modules, one job each: ``kernelmap`` (c0tool kernel -> PySPH class), ``geometry`` (the
lattice particles and direct numpy sums), ``measure`` (the window's accumulators),
``pysph_run`` (the equations of both schemes and :func:`pysph_run.run`, one run),
``verify`` (the paper's c0, one checked run, a sweep), ``results`` (the results file,
format ``c0tool-verify/2``), ``search`` (which runs a tune needs, as pure functions of
the runs known), ``runner`` (where they run: this process, worker processes that a
signal can end, Dask, or a simulated clock), ``tune`` (the session and its results
file), ``fake`` (an analytic stand-in for tests), ``replay`` (the committed runs as an
engine, for benchmarks and tests).

One word for one thing: a run *passes* a tolerance (:meth:`RunResult.passes`, the one pass
rule; ``verify.judge`` words it for one run), and the layer's *verdict* is
:class:`tune.ToleranceVerdict`, what a set of runs says at one tolerance.

May import: the core, numpy, and PySPH inside functions only. Nothing of the study, the
report or the CLI: a figure of the engine's results is drawn by the caller.
"""

from .spec import RunParams, RunResult, SCHEMES, MASS_CHOICES

__all__ = ["RunParams", "RunResult", "SCHEMES", "MASS_CHOICES"]
