"""The verification study: the tool's c0 for the engine's problem, one checked run, a sweep.

* :func:`paper_c0`: the paper's c0 (34) for exactly the problem the engine runs (same N,
  k, alpha, nu, p, and the Morris Laplacian, which is the engine's viscous term), with
  the kinematic compaction function (15) of its layer. Pure; no PySPH.
* :func:`verify_case`: one engine run (:func:`c0tool.engine.pysph_run.run`) and the
  plain statement whether max(rho/rho0 - 1) of the interior stayed within eps0.
* :func:`sweep`: the same problem at c0 = f x the tool's c0 (f in :data:`SWEEP_FACTORS`)
  and at c0 = 10 U, compiled once.

Everything travels as frozen dataclasses (:class:`PaperSolution`, :class:`VerifyCase`,
:class:`Sweep`); :mod:`c0tool.engine.results` turns them into the results file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

from ..core.criteria import RULE_OF_THUMB_EPS, rule_10U
from ..core.errors import InputError
from .kernelmap import kernel_info
from .spec import RunParams, RunResult

__all__ = ["ENGINE_LAPLACIAN", "SWEEP_FACTORS", "RULE_OF_THUMB", "PaperSolution", "paper_c0",
           "VerifyCase", "verify_case", "Sweep", "sweep"]

#: multiples of the tool's c0 run by :func:`sweep` (the rule of thumb 10 U is added)
SWEEP_FACTORS = (0.5, 1.0, 2.0)
#: the rule of thumb (4): c0 = 10 U_max
RULE_OF_THUMB = rule_10U(1.0, RULE_OF_THUMB_EPS)  # c0 = 10 U, units U = 1
#: the Laplacian of the tool's c0 that matches the engine's viscous term: PySPH's
#: LaminarViscosity is the Morris-Fox-Zhu form, which has the factor 2
ENGINE_LAPLACIAN = "morris"


@dataclass(frozen=True)
class PaperSolution:
    """The tool's c0 (34) for the engine's problem, and its layer's kinematic compaction (15)."""

    c0: Optional[float]
    kappa: Optional[float]
    eps0: float
    eps0_source: str
    branch: str
    layer: int
    t_B: Optional[float]
    laplacian: str
    N: int
    k: float
    alpha: float
    U: float
    d: float
    p: float
    nu: float
    kinematic: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        import dataclasses

        return dataclasses.asdict(self)


def paper_c0(kernel: str, N: int, *, nu: float, k: float = 1.0, alpha: float = 0.1,
            eps0: float | None = None, laplacian: str = ENGINE_LAPLACIAN) -> PaperSolution:
    """The tool's c0 for the engine's problem (units d = U = 1): :func:`c0tool.core.solve.solve`.

    p follows from nu by (9) inside the solver, as in the engine.
    """
    from ..core.compaction import layer_stats
    from ..core.kernels import get_kernel
    from ..core.solve import Problem, solve

    kernel_info(kernel)
    K = get_kernel(kernel)
    sol = solve(Problem(kernel=K, k=k, layers=N, d=1.0, U=1.0, nu=nu, alpha=alpha, eps0=eps0,
                        laplacian=laplacian), with_equation=False)
    st = layer_stats(K, sol.layer, N, float(k))
    return PaperSolution(
        c0=sol.c0, kappa=sol.kappa, eps0=sol.eps0, eps0_source=sol.eps0_source, branch=sol.branch,
        layer=sol.layer, t_B=sol.t_B, laplacian=sol.laplacian, N=N, k=k, alpha=alpha, U=1.0,
        d=1.0, p=sol.p, nu=sol.nu,
        kinematic={"layer": sol.layer, "eps_0": st.eps_0, "eps_max": st.eps_max,
                   "eps_min": st.eps_min, "eps_mean": st.eps_mean,
                   "what": "eps_rho(t, n) of the tool's layer over T (15): the ideal lattice"
                           " motion (16), i.e. what an incompressible (c0 -> inf) flow gives"},
    )


def paper_solution(params: RunParams, eps0: float | None = None) -> PaperSolution:
    """:func:`paper_c0` for the problem of ``params`` (its N, k, alpha and nu)."""
    from .pysph_run import physics

    return paper_c0(params.kernel, params.N, nu=physics(params).nu, k=params.k,
                   alpha=params.alpha, eps0=eps0)


@dataclass(frozen=True)
class VerifyCase:
    """One run and what it says about eps0."""

    label: str
    c0_source: str
    result: RunResult
    eps0: float
    c0_over_paper: Optional[float]
    within_eps0: bool
    verdict: str
    notes: tuple = ()

    @property
    def c0(self) -> float:
        return self.result.params.c0


def judge(res: RunResult, eps0: float, c0_label: str) -> tuple[bool, str]:
    """(within, sentence): did the run meet eps0, by the one pass rule
    (:meth:`RunResult.passes <c0tool.engine.spec.RunResult.passes>`: complete, stable and
    max(rho/rho0 - 1) <= eps0)?"""
    within = res.passes(eps0)
    eps_max = res.eps_max
    ratio = eps_max / eps0
    if not res.stable or res.truncated:  # an unfinished run meets nothing, whatever it measured so far
        how = "became unstable" if not res.stable else "was cut at its step cap"
        text = f"with {c0_label} the run {how}: it does not meet eps0 = {eps0:.3g}"
    elif within:
        text = (f"with {c0_label} the measured compaction stayed within eps0: "
                f"max(rho/rho0 - 1) = {eps_max:.3g} <= eps0 = {eps0:.3g} ({ratio:.2f} eps0)")
    else:
        text = (f"with {c0_label} the measured compaction did NOT stay within eps0: "
                f"max(rho/rho0 - 1) = {eps_max:.3g} > eps0 = {eps0:.3g} ({ratio:.2f} eps0)")
    return within, text


def verify_case(params: RunParams, paper: PaperSolution, *, label: str = "",
                c0_source: str = "given --c0", build_dir=None) -> VerifyCase:
    """Run ``params`` in the engine and compare its max(rho/rho0 - 1) with the tool's eps0.

    The allowed compaction is a bound on compression: with the cut-off EOS (13)
    rho < rho0 carries no pressure, and the undisturbed lattice itself has
    rho/rho0 - 1 = eps(0) < 0 for most kernels.
    """
    from .pysph_run import run

    res = run(params, build_dir=build_dir)
    c0_label = f"c0 = {params.c0:.4g} U"
    ratio = params.c0 / paper.c0 if paper.c0 else None
    if ratio is not None:
        c0_label += f" ({ratio:.3g} x the tool's c0)"
    within, text = judge(res, paper.eps0, c0_label)
    notes = []
    if res.truncated or not res.stable:
        within = False
        notes.append("the run did not complete (truncated or unstable): the numbers are partial")
    return VerifyCase(label=label or f"c0 = {params.c0:.4g} U", c0_source=c0_source, result=res,
                      eps0=paper.eps0, c0_over_paper=ratio, within_eps0=within, verdict=text,
                      notes=tuple(notes))


@dataclass(frozen=True)
class Sweep:
    """The runs of one problem at several c0: factors x the tool's c0, then 10 U (last)."""

    kernel: str
    scheme: str
    paper: PaperSolution
    eps0: float
    cases: tuple  # of VerifyCase; the 10 U baseline is the last
    viscous_lattice_factor: float

    @property
    def baseline(self) -> VerifyCase:
        return self.cases[-1]

    @property
    def at_tool(self) -> Optional[VerifyCase]:
        return next((c for c in self.cases if c.label == "1 x tool"), None)


def sweep(base: RunParams, *, factors=SWEEP_FACTORS, eps0: float | None = None, build_dir=None,
          step: Callable[[str], None] | None = None) -> Sweep:
    """The problem of ``base`` (its c0 is ignored) at c0 = f x the tool's c0 and at 10 U.

    ``step(description)`` is called before each of the len(factors) + 1 runs. All runs
    share one PySPH build (one compile). Cost is compared as steps and as the wall time
    of the time-stepping loop, as ratios to the 10 U run of the same sweep (measured in
    one process, one after the other; only the ratios compare between sweeps).
    """
    from .geometry import lattice_viscous_factor
    from .pysph_run import shared_build

    paper = paper_solution(base, eps0)
    if paper.c0 is None:
        raise InputError("the tool needs no c0 > 0 for this problem (no imbalance): nothing to sweep")
    step = step or (lambda description: None)
    plan = [(f"{f:g} x tool", float(f) * paper.c0, "the tool's c0 (34)" if f == 1 else f"{f:g} x the tool's c0")
            for f in factors]
    plan.append(("10 U", RULE_OF_THUMB, "rule of thumb c0 = 10 U (4)"))
    cases = []
    with shared_build(build_dir) as bd:
        for label, c0, source in plan:
            step(f"{base.kernel}: c0 = {label}")
            cases.append(verify_case(base.replace(c0=c0), paper, label=label, c0_source=source,
                                     build_dir=bd))
    return Sweep(kernel=base.kernel, scheme=base.scheme, paper=paper, eps0=paper.eps0, cases=tuple(cases),
                 viscous_lattice_factor=lattice_viscous_factor(base.kernel, base.k))
