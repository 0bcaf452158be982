"""The engine's c0 table: per committed scene and tolerance pair, the cheapest c0 that met it.

For each finished ``c0tool tune`` results file (a *scene*), and each pair of a compaction
tolerance ``eps`` and an optional velocity tolerance ``u_err``, the table reads the runs
the search made and gives:

- the regime: ``plateau`` where the viscous limit binds up to c0x = 2 nu/h - U > 0
  (:func:`c0tool.core.timestep.viscous_crossover`; every c0 <= c0x costs the same step), else
  ``acoustic`` (the step shrinks as 1/(c0 + U) for every c0);
- the cheapest feasible run: the fewest steps per unit time 1/dt, dt = min(0.25 h/(c0 + U),
  0.125 h^2/nu); among runs of equal cost the smallest joint margin
  max(eps/eps_tol, u_err/u_err_tol);
- its cost against c0 = 10 U (by the same rule, so it needs no 10 U run), and the
  compaction and velocity error measured there;
- the smallest feasible c0 the runs show (resolved to the runs made; a scene tuned with
  ``--find cheapest`` does not search below its answer, and says so).

A run meets a pair when it is stable and complete, its compaction metric (``max``, the
default; ``p99`` or ``mean`` where the run recorded them) is <= eps, and its relative L2
velocity error against (7) is <= u_err. Scenes that differ only in the seed of their
disordered start are one row: the median over the seeds, with the range.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import asdict, dataclass
from typing import Optional

from ..core.channel import cell_reynolds
from ..core.criteria import RULE_OF_THUMB_EPS, rule_10U
from ..core.timestep import viscous_crossover, time_step
from ..engine.search import margin
from ..engine.spec import METRICS  # the metrics a tolerance may bound: the engine's, re-exported
from .calibration import Study, scene_label

__all__ = ["METRICS", "Cell", "SceneRow", "cell_at", "engine_table", "scene_physics", "steps_per_time", "tied_ranges", "table_markdown", "table_csv", "table_json"]


@dataclass(frozen=True)
class Cell:
    """One tolerance pair in one scene (several seeds: medians, with the range)."""

    eps_tol: float
    u_err_tol: Optional[float]
    feasible: bool
    cheapest_c0_over_U: Optional[float]
    cheapest_range: Optional[tuple]  # (lo, hi) over the seeds
    cost_vs_10U: Optional[float]     # steps per unit time against c0 = 10 U
    eps_at: Optional[float]
    u_err_at: Optional[float]
    smallest_c0_over_U: Optional[float]
    feasible_seeds: int
    seeds: int
    # (lowest, highest) c0 of the runs that failed between the smallest feasible c0 and the
    # cheapest (over the seeds): the feasible c0 are not one range there (Re = 1, N = 16
    # meets 0.5 % at 0.051-0.090 U, fails from 0.10 to 0.37 U and meets it above); None if none
    failed_between: Optional[tuple] = None
    # (lowest, highest) c0 of the runs that failed above the cheapest (over the seeds): a larger
    # c0 is not safe there (morris N10 Re100 at alpha 0.02 meets 1 % at 0.035-0.066 U, fails from
    # 0.15 to 10 U, meets it from 14.1 U); None if every run above the cheapest passed
    failed_above: Optional[tuple] = None
    # several seeds: the cheapest c0 that every seed ran and met (:func:`every_seed`), the one c0
    # that holds in each; the median of the seeds' own cheapest may have failed, or not been run,
    # in another seed. None for one seed, or where no c0 met it in every seed
    every_seed_c0_over_U: Optional[float] = None
    # the lowest c0 of the runs cheaper than the cheapest that met the pair alone (:func:`lone_runs`:
    # their nearest runs below and above both failed it), over the seeds; None where none did
    alone_c0_over_U: Optional[float] = None
    # (runs whose window recorded the metric, runs that went to the end) over the seeds, where
    # some did not (eps_p99 was added to the runs after the first scenes were committed); None
    # where every run recorded it. Recorded in none: ``feasible`` is None, not measured
    recorded: Optional[tuple] = None


@dataclass(frozen=True)
class SceneRow:
    """A scene (its seeds merged) and its cells."""

    scene: str
    kernel: str
    scheme: str
    N: int
    re: float
    alpha: float
    k: float
    jitter: float
    mass: str
    Re_h: float                       # U h / nu
    c0x: Optional[float]              # end of the viscous plateau, None in the acoustic regime
    regime: str                       # "plateau" | "acoustic"
    metric: str
    searched_below: bool              # the search looked below the cheapest (find smallest or map)
    sources: tuple
    cells: tuple
    lowest_c0: float = math.nan       # the lowest c0 run (the median over seeds): a smallest feasible c0
                                      # there is the bottom of the scan, no measured threshold

    @property
    def label(self) -> str:
        """The scene as the report names it (:func:`c0tool.study.calibration.scene_label`)."""
        return scene_label(self.kernel, self.N, self.re, alpha=self.alpha, k=self.k, scheme=self.scheme,
                           jitter=self.jitter, mass=self.mass)


def _num(x: float) -> Optional[float]:
    return float(x) if math.isfinite(x) else None


def scene_physics(study: Study) -> tuple[float, float]:
    """(h, nu) of a committed scene, units d = U = 1."""
    s = study.summary
    return float(s["k"]), float(s["nu"])


def steps_per_time(c0: float, h: float, nu: float) -> float:
    """Steps per unit simulated time of c0 (units of U) in a scene of (h, nu), by the real rule
    (:func:`c0tool.core.timestep.time_step`, the smaller of the acoustic and the viscous limit)."""
    return time_step(c0, 1.0, h, nu).steps_per_time()


def bands_of(study: Study, eps_tol: float, u_err_tol: Optional[float] = None, metric: str = "max") -> list[tuple]:
    """The feasible c0 of one seed as bands: each (lowest, highest) c0 of a run of consecutive
    committed runs (in c0) that met the tolerance pair, ascending. Units of U."""
    reference = study.case.get("reference", "rho0")
    out, lo, hi = [], None, None
    for r in sorted(study.results, key=lambda r: r.c0):
        if r.passes(eps_tol, u_err_tol, reference=reference, metric=metric):
            lo, hi = (r.c0 if lo is None else lo), r.c0
        elif lo is not None:
            out.append((lo, hi))
            lo = None
    return out + ([(lo, hi)] if lo is not None else [])


def tied_ranges(tied: list[float], ranges: list) -> list[tuple]:
    """The c0 that cost the same steps as the cheapest (``tied``), as (lowest, highest) within each
    feasible range or band of ``ranges``: runs that failed between two such ranges split them
    (monaghan N 16, Re 1 at 0.5 %: 0.0514 to 0.0902 U and 0.379 to 25 U, failing from 0.103 to
    0.367 U), and one sentence spanning both would hide it."""
    out = []
    for lo, hi in ranges:
        inside = [c for c in tied if lo * (1 - 1e-9) <= c <= hi * (1 + 1e-9)]
        if inside:
            out.append((min(inside), max(inside)))
    return out


def u_err_span(results) -> Optional[list]:
    """[lowest, highest] velocity error of these runs (those with a finite one), None where none:
    what acting on the c0 they ran costs in accuracy, over the seeds of a disordered start."""
    errs = [r.u_err_l2 for r in results if r is not None and math.isfinite(r.u_err_l2)]
    return [min(errs), max(errs)] if errs else None


def every_seed(seeds: list[Study], eps_tol: float, u_err_tol: Optional[float] = None,
               metric: str = "max") -> Optional[tuple]:
    """The cheapest c0 that every seed ran and met the tolerance pair in, with the seeds' runs
    there: (c0, runs), or None. Fewest steps per unit time; among equal cost, the smaller
    largest compaction. One c0 for a disordered scene has to hold in each seed measured, and
    the seeds' own cheapest (their median) may have failed, or not been run, in another."""
    h, nu = scene_physics(seeds[0])
    found = []
    for r in seeds[0].results:
        runs = [s.result_at(r.c0) for s in seeds]
        if all(x is not None and x.passes(eps_tol, u_err_tol, reference=s.case.get("reference", "rho0"), metric=metric)
               for x, s in zip(runs, seeds)):
            found.append((steps_per_time(r.c0, h, nu), max(x.compaction(seeds[0].case.get("reference", "rho0"), metric)
                                                           for x in runs), r.c0, runs))
    if not found:
        return None
    least = min(f[0] for f in found)
    _, _, c0, runs = min((f for f in found if f[0] <= least * (1 + 1e-9)), key=lambda f: (f[1], f[2]))
    return c0, runs


def failures_above(study: Study, c0_over_U: float, eps_tol: float, u_err_tol: Optional[float] = None,
                   metric: str = "max") -> Optional[dict]:
    """The runs of one seed above ``c0_over_U`` that fail the tolerance pair, or None if none does.

    Compaction does not always fall as c0 rises: at a small alpha the feasible c0 can be two
    bands, and a disordered start's runs near the top of its scan scatter about the tolerance.
    A user who rounds a recommended c0 up needs to know. Returns ``failed`` (the lowest and
    highest failing c0), ``count`` (failing runs) of ``runs`` (runs from the lowest to the
    highest failing c0), ``met`` (of those, the runs that met it; the rest were stopped early
    below the tolerance, before showing either), ``band_top`` (the largest c0 at or above ``c0_over_U`` below the
    first failure that passed: the end of its band) and ``again_from`` (the smallest
    passing c0 above the last failure; None if none passed there). Units of U."""
    reference = study.case.get("reference", "rho0")
    runs = sorted((r for r in study.results if r.c0 > c0_over_U * (1 + 1e-12)), key=lambda r: r.c0)
    ok = {id(r): r.passes(eps_tol, u_err_tol, reference=reference, metric=metric) for r in runs}
    # failed for sure: a run stopped early below eps_tol (asked above the tolerances it was
    # stopped for) is neither a pass nor a failure
    failed = [r.c0 for r in runs if r.fails(eps_tol, u_err_tol, reference=reference, metric=metric)]
    if not failed:
        return None
    lo, hi = failed[0], failed[-1]
    return {"failed": (lo, hi), "count": len(failed), "runs": len([r for r in runs if lo <= r.c0 <= hi]),
            "met": len([r for r in runs if ok[id(r)] and lo < r.c0 < hi]),
            "band_top": max([c0_over_U] + [r.c0 for r in runs if ok[id(r)] and r.c0 < lo]),
            "again_from": min((r.c0 for r in runs if ok[id(r)] and r.c0 > hi), default=None)}


def failed_above_all(studies: list[Study], c0_over_U: float, eps_tol: float) -> Optional[dict]:
    """The runs above ``c0_over_U`` that failed eps_tol over one or several seeds (:func:`failures_above`
    merged), as solve writes ``failed_above``: ``c0_over_U`` [lowest, highest failing c0], ``count`` of
    ``runs`` (``met`` of them met it), ``band_top`` (the lowest of the seeds'), ``again_from`` (the highest; None if a seed never
    met it again) and ``again_u_err``, the velocity error of that run. None if every run above passed."""
    found = [(s, f) for s in studies if (f := failures_above(s, c0_over_U, eps_tol)) is not None]
    if not found:
        return None
    again = [f["again_from"] for _, f in found]
    top = None if None in again else max(again)
    run = None if top is None else next(r for s, f in found if f["again_from"] == top for r in s.results
                                        if math.isclose(r.c0, top, rel_tol=1e-12))
    return {"c0_over_U": [min(f["failed"][0] for _, f in found), max(f["failed"][1] for _, f in found)],
            "count": sum(f["count"] for _, f in found), "runs": sum(f["runs"] for _, f in found),
            "met": sum(f["met"] for _, f in found),
            "band_top": min(f["band_top"] for _, f in found), "again_from": top,
            "again_u_err": None if run is None else _num(run.u_err_l2)}


#: a run met a tolerance alone where its nearest runs below and above, each within this factor in
#: c0, both failed it for sure (further away, the scan did not sample what lies between)
LONE_WITHIN = 2.0


def lone_runs(study: Study, eps_tol: float, u_err_tol: Optional[float] = None, metric: str = "max") -> set:
    """The ids of the runs of a scan that met the tolerance pair alone: between two runs, each within
    :data:`LONE_WITHIN` of it, that failed it for sure (monaghan N 24, Re 100 met 1 % at 6.57 U, and
    6.32 and 6.81 U failed, one more period at its last rise passing 1 %). A c0 that met a tolerance
    in one run between failures is no c0 to rely on. The lowest run of a scan counts so where the
    run above it failed (morris N 24, Re 10 met 1 % at 0.0109 U, its lowest, rising 0.79, 0.89,
    0.98 % over the periods, and 0.0155 and 0.0221 U failed); the highest does not (above the
    runs that met a tolerance at the top of a scan, larger c0 compress less)."""
    reference = study.case.get("reference", "rho0")
    runs = sorted(study.results, key=lambda r: r.c0)

    def fails(r):
        return r.fails(eps_tol, u_err_tol, reference=reference, metric=metric)

    def close(a, b):  # b within LONE_WITHIN above a
        return b.c0 <= a.c0 * LONE_WITHIN

    out = {id(r) for lo, r, hi in zip(runs, runs[1:], runs[2:])
           if r.passes(eps_tol, u_err_tol, reference=reference, metric=metric) and fails(lo) and fails(hi)
           and close(lo, r) and close(r, hi)}
    if (len(runs) > 1 and runs[0].passes(eps_tol, u_err_tol, reference=reference, metric=metric) and fails(runs[1])
            and close(runs[0], runs[1])):
        out.add(id(runs[0]))
    return out


def cell_at(study: Study, eps_tol: float, u_err_tol: Optional[float] = None, metric: str = "max",
            physics: Optional[tuple[float, float]] = None, prefer: Optional[float] = None) -> dict:
    """The cell of one seed at any tolerance pair, from its runs: ``feasible``, and where it is,
    the cheapest run's ``c0`` (U), its ``cost_vs_10U``, the ``eps`` and ``u_err`` it measured,
    the ``smallest`` feasible c0, ``failed_between`` and ``failed_above`` (:func:`failures_above`),
    and ``same_cost``, the c0 of the runs it was chosen among (as cheap: the viscous limit binds)
    as :func:`tied_ranges` of the bands.

    The cost is that of the scene's own time step, or of ``physics`` = (h, nu) in units of d
    and U d: the run of this scan that is cheapest in another scene (a nearest case's runs,
    ranked by the scene a user asked about). Among runs of equal cost the one with the smallest
    joint margin is taken, except that ``prefer`` (a c0: the compaction-only cell's) is kept
    where it is one of them, so that a column with a velocity tolerance names the same c0 as
    the column without one wherever that c0 meets both."""
    h, nu = scene_physics(study) if physics is None else physics
    reference = study.case.get("reference", "rho0")
    # the engine's one pass rule and joint margin (RunResult.passes, search.margin)
    met = [r for r in study.results if r.passes(eps_tol, u_err_tol, reference=reference, metric=metric)]
    if not met:
        return {"feasible": False}
    # the cheapest among the runs that did not meet it alone; where every run that met it did so
    # alone, no c0 to rely on: not feasible, the lone runs named
    lone = lone_runs(study, eps_tol, u_err_tol, metric)
    ok = [r for r in met if id(r) not in lone]
    if not ok:
        return {"feasible": False, "alone": min(r.c0 for r in met)}
    cost = {id(r): steps_per_time(r.c0, h, nu) for r in ok}
    least = min(cost.values())
    tied = [r for r in ok if cost[id(r)] <= least * (1 + 1e-9)]
    kept = [r for r in tied if prefer is not None and math.isclose(r.c0, prefer, rel_tol=1e-12)]
    best = kept[0] if kept else min(tied, key=lambda r: margin(r, eps_tol, u_err_tol, reference, metric))
    ten = steps_per_time(rule_10U(1.0, RULE_OF_THUMB_EPS), h, nu)
    smallest = min(r.c0 for r in met)
    skipped = [r.c0 for r in met if id(r) in lone and steps_per_time(r.c0, h, nu) < least * (1 - 1e-9)]
    failed = [r.c0 for r in study.results if smallest < r.c0 < best.c0
              and r.fails(eps_tol, u_err_tol, reference=reference, metric=metric)]
    above = failures_above(study, best.c0, eps_tol, u_err_tol, metric)
    return {"feasible": True, "c0": best.c0, "cost_vs_10U": least / ten,
            "eps": _num(best.compaction(reference, metric)), "u_err": _num(best.u_err_l2),
            "smallest": smallest, "failed_between": (min(failed), max(failed)) if failed else None,
            "failed_above": above["failed"] if above else None, "alone": min(skipped) if skipped else None,
            "same_cost": tied_ranges([r.c0 for r in tied], bands_of(study, eps_tol, u_err_tol, metric))}


def _median(values):
    return statistics.median(values) if values else None


def recorded(studies: list[Study], metric: str) -> Optional[tuple]:
    """(runs that recorded ``metric``, runs that went to the end) over ``studies``, or None where
    every such run recorded it."""
    from ..engine.spec import METRICS

    done = [r for s in studies for r in s.results if r.complete]
    have = sum(math.isfinite(getattr(r, METRICS[metric])) for r in done)
    return None if have == len(done) else (have, len(done))


def _merged_cell(seeds: list[Study], eps_tol: float, u_err_tol: Optional[float], metric: str) -> Cell:
    alone = [cell_at(s, eps_tol, None, metric) for s in seeds] if u_err_tol is not None else [{}] * len(seeds)
    cells = [cell_at(s, eps_tol, u_err_tol, metric, prefer=a.get("c0")) for s, a in zip(seeds, alone)]
    good = [c for c in cells if c["feasible"]]
    c0s = [c["c0"] for c in good]
    got = recorded(seeds, metric)
    return Cell(eps_tol=eps_tol, u_err_tol=u_err_tol,
                feasible=None if got is not None and got[0] == 0 else len(good) == len(cells), recorded=got,
                cheapest_c0_over_U=_median(c0s), cheapest_range=(min(c0s), max(c0s)) if len(c0s) > 1 else None,
                cost_vs_10U=_median([c["cost_vs_10U"] for c in good]), eps_at=_median([c["eps"] for c in good]),
                u_err_at=_median([c["u_err"] for c in good if c["u_err"] is not None]),
                smallest_c0_over_U=_median([c["smallest"] for c in good]),
                feasible_seeds=len(good), seeds=len(cells),
                failed_between=_hull([c["failed_between"] for c in good if c["failed_between"]]),
                failed_above=_hull([c["failed_above"] for c in good if c["failed_above"]]),
                alone_c0_over_U=min((c["alone"] for c in cells if c.get("alone")), default=None),
                every_seed_c0_over_U=(both[0] if len(seeds) > 1 and (both := every_seed(seeds, eps_tol, u_err_tol, metric))
                                      else None))


def _hull(spans: list) -> Optional[tuple]:
    """The smallest interval holding every (lo, hi) of ``spans``, None for none."""
    return (min(a for a, _ in spans), max(b for _, b in spans)) if spans else None


def _seedless(study: Study) -> tuple:
    c = study.case
    return tuple((k, c.get(k)) for k in ("kernel", "scheme", "N", "re", "nu", "alpha", "k", "jitter", "mass",
                                         "reference", "window_periods", "ncols"))


def engine_table(studies: list[Study], eps_tols=(0.005, 0.01, 0.02), u_err_tols=(None, 0.01, 0.02, 0.05),
                 metric: str = "max") -> list[SceneRow]:
    """One row per scene (seeds merged), cells for every (eps, u_err) pair, in file order."""
    if metric not in METRICS:
        from ..core.errors import InputError

        raise InputError.about("metric", f"must be one of {', '.join(METRICS)}, got {metric!r}")
    groups: dict[tuple, list[Study]] = {}
    for s in studies:
        groups.setdefault(_seedless(s), []).append(s)
    rows = []
    for seeds in groups.values():
        first = seeds[0]
        h, nu = scene_physics(first)
        c0x = viscous_crossover(1.0, h, nu)
        c = first.case
        name = first.source.rsplit("/", 1)[-1].removesuffix(".json")
        if c.get("jitter"):
            name = _without_seed(name)
        rows.append(SceneRow(
            scene=name, kernel=c["kernel"], scheme=c["scheme"], N=int(c["N"]), re=first.re, alpha=float(c["alpha"]),
            k=float(c["k"]), jitter=float(c.get("jitter") or 0.0), mass=c.get("mass", "rho0"), Re_h=cell_reynolds(nu, h),
            c0x=c0x, regime="plateau" if c0x is not None else "acoustic", metric=metric,
            searched_below=all(s.case.get("find", "map") != "cheapest" for s in seeds),
            sources=tuple(s.source for s in seeds),
            lowest_c0=statistics.median(min(r["params"]["c0"] for r in s.runs) for s in seeds if s.runs)
            if any(s.runs for s in seeds) else math.nan,
            cells=tuple(_merged_cell(seeds, e, u, metric) for e in eps_tols for u in u_err_tols)))
    return rows


def at_bottom(row: SceneRow, cell: Cell) -> bool:
    """The smallest feasible c0 is the lowest c0 run: no failing run below it, no threshold."""
    return (cell.smallest_c0_over_U is not None and math.isfinite(row.lowest_c0)
            and cell.smallest_c0_over_U <= row.lowest_c0 * (1 + 1e-9))


def _without_seed(name: str) -> str:
    """``..._j0.02s1_...`` -> ``..._j0.02_...``: the scene of every seed."""
    import re

    return re.sub(r"(_j[0-9.]+)s\d+", r"\1", name)


# -- output --------------------------------------------------------------------------------------

COLUMNS = ("scene", "regime", "c0x/U", "Re_h", "metric", "eps", "u_err", "cheapest c0/U", "seed range",
           "met in every seed c0/U", "cost vs 10 U", "eps there", "u err there", "smallest feasible c0/U", "seeds")


def _g(x, fmt=".3g") -> str:
    return "" if x is None else format(x, fmt)


def runs_at(span: tuple, unit: str = "") -> str:
    """'runs at 0.147 to 10 U', or 'the run at 10 U' for one c0."""
    lo, hi = (format(x, ".3g") for x in span)
    return f"the run at {lo}{unit}" if lo == hi else f"runs at {lo} to {hi}{unit}"


def table_rows(rows: list[SceneRow]) -> list[list[str]]:
    """Every cell as one line of text fields (Markdown and CSV share them)."""
    out = []
    for r in rows:
        for c in r.cells:
            if c.feasible:
                cheapest = _g(c.cheapest_c0_over_U, ".4g")
                if c.failed_above:
                    cheapest += f" ({runs_at(c.failed_above)} above it failed)"
                if c.alone_c0_over_U and c.alone_c0_over_U < c.cheapest_c0_over_U:
                    cheapest += f" (not {_g(c.alone_c0_over_U, '.4g')}, which met it alone between failures)"
            elif c.feasible is None:
                cheapest = f"not measured ({r.metric} not recorded in its runs)"
            elif c.feasible_seeds:
                cheapest = f"{_g(c.cheapest_c0_over_U, '.4g')} ({c.feasible_seeds} of {c.seeds} seeds)"
            else:
                cheapest = "none feasible"
                if c.alone_c0_over_U:
                    cheapest += f" (only {_g(c.alone_c0_over_U, '.4g')} met it, alone between failures)"
            if c.recorded is not None and c.recorded[0]:
                cheapest += f" ({r.metric} recorded in {c.recorded[0]} of its {c.recorded[1]} runs)"
            smallest = _g(c.smallest_c0_over_U, ".4g") if r.searched_below else (
                f"<= {_g(c.smallest_c0_over_U, '.4g')} (not searched below)" if c.smallest_c0_over_U else "")
            if c.smallest_c0_over_U is not None and at_bottom(r, c):
                smallest += " (bottom of the scan)"
            if c.failed_between:
                smallest += f" ({runs_at(c.failed_between)} failed)"
            out.append([r.scene, r.regime, _g(r.c0x, ".3g") or "-", _g(r.Re_h, ".3g"), r.metric, f"{c.eps_tol:g}",
                        "-" if c.u_err_tol is None else f"{c.u_err_tol:g}", cheapest,
                        "" if c.cheapest_range is None else f"{c.cheapest_range[0]:.4g}-{c.cheapest_range[1]:.4g}",
                        "" if c.seeds < 2 else (_g(c.every_seed_c0_over_U, ".4g") or "none"),
                        _g(c.cost_vs_10U), _g(c.eps_at), _g(c.u_err_at), smallest, str(c.seeds)])
    return out


def table_markdown(rows: list[SceneRow]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "|".join("---" for _ in COLUMNS) + "|"]
    lines += ["| " + " | ".join(cells) + " |" for cells in table_rows(rows)]
    return "\n".join(lines) + "\n"


def table_csv(rows: list[SceneRow]) -> str:
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    w.writerows(table_rows(rows))
    return buf.getvalue()


def table_json(rows: list[SceneRow]) -> dict:
    return {"definitions": {
        "cheapest_c0_over_U": "the feasible run with the fewest steps per unit time (dt = min(0.25 h/(c0 + U), "
                              "0.125 h^2/nu)); ties: the smallest max(eps/eps_tol, u_err/u_err_tol)",
        "cost_vs_10U": "steps per unit time of the cheapest against c0 = 10 U, by the same rule",
        "c0x": "2 nu/h - U, the end of the viscous plateau (null: the acoustic limit binds for every c0)",
        "seeds": "scenes that differ only in the seed of the disordered start: medians over the seeds",
        "failed_between": "the lowest and highest c0 of the runs that failed between the smallest feasible c0 "
                          "and the cheapest (the feasible c0 are not one range there), or null",
        "failed_above": "the lowest and highest c0 of the runs above the cheapest that failed (a larger c0 is "
                        "not safe there), or null",
        "every_seed_c0_over_U": "several seeds: the cheapest c0 that every seed ran and met the tolerance pair in "
                                "(null: none, or one seed); the median cheapest may have failed in another seed",
        "alone_c0_over_U": "the lowest c0 of the runs cheaper than the cheapest that met the tolerance pair alone "
                           "(their nearest runs below and above, within a factor 2, both failed it): not taken as the "
                           "cheapest, or null",
        "recorded": "[runs that recorded the metric, runs that went to the end], where some did not (null: all "
                    "did); where none did, feasible is null: not measured"},
        "scenes": [asdict(r) for r in rows]}
