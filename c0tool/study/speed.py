"""Speed against error: what the committed ``c0tool tune`` studies say, case by case.

Each finished study (:func:`c0tool.study.calibration.load_studies`) is one scene (kernel, N, Re,
alpha, scheme, start) scanned over c0 in the engine. For a tolerance this module reads
off, per scene: the cheapest feasible c0 (fewest steps per unit simulated time, the real
rule dt = min(CFL h/(c0 + U), 0.125 h^2/nu)), the smallest feasible c0, and the measured
result and cost of the paper's c0 (34), the 10 U rule and Morris-Fox-Zhu 1997, each a run
of the same scan. Then it asks whether a simple rule predicts the smallest feasible c0:
a factor on the paper's c0, or a fixed c0/U, each fitted on one part of the scenes (the
training set) and checked on the rest. Pure: no files are read here.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Optional

from ..core.timestep import binding
from .calibration import Study, scene_label

__all__ = ["SceneVerdict", "scene_verdicts", "RuleCheck", "rule_checks",
           "STUDY_TOLERANCES", "plan_status"]

@dataclass(frozen=True)
class CriterionResult:
    """One criterion's c0 in a scene, as the engine measured it."""

    c0_over_U: Optional[float]
    feasible: bool
    eps_max: Optional[float]
    u_err_l2: Optional[float]
    steps_vs_cheapest: Optional[float]
    stopped_early: bool = False  # the run stopped past the largest tolerance: eps_max is a lower bound
    unstable: bool = False  # the run blew up (or was truncated): its numbers are not a compaction


@dataclass(frozen=True)
class SceneVerdict:
    """One committed scene at one tolerance."""

    source: str
    kernel: str
    layers: int
    re: float
    alpha: float
    k: float
    scheme: str
    jitter: float
    mass: str
    ideal: bool
    window_periods: float
    runs: int
    eps_tol: float
    cheapest: Optional[dict]  # c0_over_U, eps_max, u_err_l2, steps
    smallest_feasible: Optional[float]  # c0/U
    smallest_at_scan_bottom: bool  # the smallest feasible c0 is the lowest c0 scanned: only an upper bound
    feasible_ranges: list
    cheapest_limit: Optional[str]  # the dt limit that binds at the cheapest c0
    cheapest_eps_rest: Optional[float]  # its max compaction against the rest lattice's density
    cheapest_growth: Optional[float]  # the rise of its running max eps in the last period of the window
    closest: Optional[dict]
    criteria: dict  # name -> CriterionResult
    seed: int = 0  # of a disordered start (each seed is its own file and verdict)

    @property
    def label(self) -> str:
        return scene_label(self.kernel, self.layers, self.re, alpha=self.alpha, k=self.k, scheme=self.scheme,
                           jitter=self.jitter, mass=self.mass, seed=self.seed if self.jitter else None)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["label"] = self.label
        return d


def _run_at(summary: dict, c0_over_U: Optional[float]) -> Optional[dict]:
    if c0_over_U is None:
        return None
    return next((r for r in summary["runs"] if math.isclose(r["c0_over_U"], c0_over_U, rel_tol=1e-12)), None)


def _full(st: Study, cheapest: Optional[dict], key: str) -> Optional[float]:
    run = st.run_at(cheapest["c0_over_U"]) if cheapest else None
    return None if run is None else run.get(key)


def _limit(run: Optional[dict]) -> Optional[str]:
    """The dt limit that binds at a run (:func:`c0tool.core.timestep.binding`: the tie at c0x,
    which the run's own record counts as cfl, named as such), so that a cheapest c0 at c0x is on
    the plateau."""
    return None if run is None else binding(run.get("dt_cfl"), run.get("dt_visc"), run["dt_limit"])


def _growth(st: Study, cheapest: Optional[dict]) -> Optional[float]:
    """Rise of the running maximum over the last period: 0 when the compaction has saturated."""
    run = st.run_at(cheapest["c0_over_U"]) if cheapest else None
    per = [x for x in (run or {}).get("eps_max_by_period") or [] if x is not None]
    if len(per) < 2:
        return None
    return max(per) - max(per[:-1])


def scene_verdicts(studies: list[Study], eps_tol: float = 0.01) -> list[SceneVerdict]:
    """Per finished study, the verdict at the committed tolerance equal to ``eps_tol``.

    Studies that did not scan this tolerance are left out. Sorted: ideal scenes first,
    then by kernel, N, Re, alpha.
    """
    out = []
    for st in studies:
        v = next((t for t in st.summary["by_tolerance"] if math.isclose(t["eps_tol"], eps_tol)), None)
        if v is None:
            continue
        s, c = st.summary, st.case
        crits = {}
        for name, cv in v["criteria"].items():
            run = _run_at(s, cv["c0_over_U"])
            crits[name] = CriterionResult(cv["c0_over_U"], bool(cv["feasible"]),
                                          run["eps_max"] if run else None, run["u_err_l2"] if run else None,
                                          cv["steps_vs_cheapest"], bool(run and run.get("stopped_early")),
                                          bool(run and not run.get("stable", True)))
        cheap_run = _run_at(s, v["cheapest"]["c0_over_U"]) if v["cheapest"] else None
        out.append(SceneVerdict(
            source=st.source, kernel=s["kernel"], layers=s["layers"], re=st.re, alpha=s["alpha"], k=s["k"],
            scheme=s.get("scheme", "summation"), jitter=float(c.get("jitter") or 0.0), mass=c.get("mass", "rho0"),
            seed=int(c.get("seed") or 0), ideal=st.ideal, window_periods=s.get("window_periods"),
            runs=s.get("runs_used", len(s["runs"])),
            eps_tol=v["eps_tol"], cheapest=v["cheapest"],
            smallest_feasible=min((lo for lo, _ in v["feasible_ranges"]), default=None),
            smallest_at_scan_bottom=bool(v["feasible_ranges"]) and math.isclose(
                min(lo for lo, _ in v["feasible_ranges"]), min(r["c0_over_U"] for r in s["runs"]), rel_tol=1e-12),
            feasible_ranges=v["feasible_ranges"], cheapest_limit=_limit(st.run_at(v["cheapest"]["c0_over_U"]) if v["cheapest"] else None) or (
                cheap_run["dt_limit"] if cheap_run else None),
            cheapest_eps_rest=_full(st, v["cheapest"], "eps_max_rest"),
            cheapest_growth=_growth(st, v["cheapest"]),
            closest=v.get("closest"), criteria=crits))
    out.sort(key=lambda r: (not r.ideal, r.kernel, r.layers, r.re, -r.alpha, r.scheme, r.jitter, r.mass))
    return out


@dataclass(frozen=True)
class RuleCheck:
    """A one-parameter rule for the smallest feasible c0, fitted on some scenes, checked on others.

    ``factor`` is the fitted constant (geometric mean of measured / base over the training
    scenes); ``train`` and ``test`` list (label, measured, predicted) in c0/U; ``*_error``
    is the largest |log(predicted / measured)| as a factor (1 = exact).
    """

    name: str
    formula: str
    factor: Optional[float]
    train: list
    test: list
    train_error: Optional[float]
    test_error: Optional[float]

    def as_dict(self) -> dict:
        return asdict(self)


def _fit(name: str, formula: str, base, train: list[SceneVerdict], test: list[SceneVerdict]) -> RuleCheck:
    # a scene whose smallest feasible c0 is the bottom of its scan has no measured threshold
    usable = lambda rs: [r for r in rs if r.smallest_feasible and not r.smallest_at_scan_bottom and base(r)]  # noqa: E731
    train, test = usable(train), usable(test)
    if not train:
        return RuleCheck(name, formula, None, [], [], None, None)
    logf = sum(math.log(r.smallest_feasible / base(r)) for r in train) / len(train)
    factor = math.exp(logf)

    def rows(rs):
        return [(r.label, r.smallest_feasible, factor * base(r)) for r in rs]

    def worst(rs):
        return max((math.exp(abs(math.log(p / m))) for _, m, p in rows(rs)), default=None)

    return RuleCheck(name, formula, factor, rows(train), rows(test), worst(train), worst(test))


def rule_checks(verdicts: list[SceneVerdict], train_layers: int = 16) -> list[RuleCheck]:
    """Fit each candidate rule on the ideal scenes with N = ``train_layers`` and check it on
    the other ideal scenes (other N, Re and alpha: the rule must carry over).

    Candidates: ``c0 = f x`` the paper's c0 (34) for the tolerance, and ``c0 = f U`` (a
    fixed Mach number, what the 10 U rule is with f = 10).
    """
    ideal = [r for r in verdicts if r.ideal]
    train = [r for r in ideal if r.layers == train_layers]
    test = [r for r in ideal if r.layers != train_layers]
    paper = lambda r: r.criteria["paper"].c0_over_U if "paper" in r.criteria else None  # noqa: E731
    return [
        _fit("factor on the paper's c0", "c0 = f x c0_paper(eps0)", paper, train, test),
        _fit("fixed Mach number", "c0 = f U", lambda r: 1.0, train, test),
    ]


# ------------------------------------------------------------------------------ the study
#: the tolerances of the committed study (one scan serves all three): the committed plan's
STUDY_TOLERANCES = (0.005, 0.01, 0.02)


def plan_status(studies: list[Study], plan=None, unfinished=()) -> list[dict]:
    """Each scene of the plan (default: the committed one) with ``done`` (a finished study of
    that case is committed), the ``c0tool tune`` command that runs it alone, and ``expected_s`` for a scene left to run
    (:func:`c0tool.study.walltime.expected_tune_time`: its kernel's tunes at its N and Re, else the
    kernel, N and Re fit, else the tunes at its N), None where no tune at its N is committed (a
    larger N takes longer; how much is not measured), and ``spent_s``, what the sessions of its
    unfinished results file (one of ``unfinished``: :func:`c0tool.study.calibration.unfinished_scans`)
    took so far."""
    from pathlib import Path

    from ..engine.tune import TuneCase
    from .plan import committed_plan_path, load_plan
    from .run import scene_command
    from .walltime import expected_tune_time, setup_key

    plan = plan if plan is not None else load_plan(committed_plan_path())
    finished = {Path(s.source).stem for s in studies}
    spent = {Path(s.source).stem: s.summary.get("tune_wall_time_s") for s in unfinished}
    out = []
    for i in range(len(plan.scenes)):
        case = TuneCase(**plan.case_arguments(i))
        done = case.name() in finished
        took = None if done else expected_tune_time(case.N, re=case.re, studies=studies, kernel=case.kernel,
                                                    setup=setup_key(case.scheme, case.alpha, case.k, case.jitter, case.mass))
        out.append({"case": case.name(), "kernel": case.kernel, "N": case.N, "k": case.k, "mass": case.mass, "done": done,
                    "command": scene_command(plan, i, "reports/tune"),
                    "expected_s": took["median_s"] if took and took["same_N"] else None,
                    "spent_s": None if done else spent.get(case.name()),
                    "expected_basis": took["basis"] if took else None, "fit_error": took["fit_error"] if took else None})
    return out
