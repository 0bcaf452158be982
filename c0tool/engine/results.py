"""The verify results file (format ``c0tool-verify/2``): one document, each fact once.

Layout::

    format, command, created_utc, versions {c0tool, pysph}
    definitions        what every measured quantity means (once)
    engine             kernels: c0tool name -> PySPH class (once); equations: per scheme
    sweeps[]           kernel, scheme, eps0, viscous_lattice_factor, baseline ("10 U"),
                       problem (everything independent of c0: N, k, alpha, Re, nu, p, B,
                       T, the particles), tool (the tool's solution, eq. 34),
      runs[]           label, c0, c0_over_U, c0_over_tool, c0_source, dt, dt_cfl,
                       dt_visc, dt_limit, steps, window {t_settle, t_end, periods},
                       stable, truncated, within_eps0, verdict, notes,
                       measured {...}, checks {...}, diagnostics {...}

The measurement window belongs to each run (a run's settling time depends on its c0).
Tables and ratios (steps and loop time against the 10 U run, max eps / eps0) are
derived by :func:`table_rows`, not stored. :func:`upgrade_v1` converts a format-1 file
(which stored definitions and the tool per case and each measurement three times)
without losing a number. Writing goes through :mod:`c0tool.core.fileio` (atomic).
"""

from __future__ import annotations

import datetime
import json
import math
import os

from ..core.errors import InputError
from ..core.jsonable import jsonable as _jsonable
from .kernelmap import KERNELS

__all__ = ["RESULTS_FORMAT", "V1_FORMAT", "DEFINITIONS", "results_document", "sweep_record",
           "run_record", "table_rows", "paper_run_outcome", "results_text", "load_results",
           "validate", "upgrade_v1"]

RESULTS_FORMAT = "c0tool-verify/2"
V1_FORMAT = "c0tool-verify/1"

DEFINITIONS = {
    "eps": "rho/rho0 - 1 of the interior fluid particles (support reaching no row beyond the wall row N)",
    "eps_max": "max of eps (signed) over the window: compared with eps0",
    "eps_max_rest": "max of rho/rho_rest - 1, rho_rest = rho0 (1 + eps_lattice) the rest lattice's own"
                    " density (summation scheme; rho0 for continuity density)",
    "eps_max_by_period": "max of eps in each whole period T of the window: growth or saturation",
    "eps_lattice": "rho_rest/rho0 - 1: the undisturbed lattice's summation density (eps_rho(0) with mass"
                   " rho0; 0 with mass lattice)",
    "compaction_max": "max over the window and the interior particles of |eps|",
    "compaction_mean": "mean over the window and the interior particles of |eps|",
    "u_err_l2": "||u_mean - u_(7)||_2 / ||u_(7)||_2 over all fluid particles, u_mean the window-mean"
                " velocity, u_(7) = U (1 - y^2/B^2)",
    "u_err_max": "max |u_mean - u_(7)| / U",
    "flow_rate_ratio": "sum u_mean / sum u_(7) over the fluid particles",
    "flow_rate_drift": "sum u / sum u_(7) at the last minus at the first sample of the window",
    "dt": "the step used, <= min(0.25 h/(c0 + U), 0.125 h^2/nu), shortened so that whole steps end at"
          " t_end; dt_limit names the binding limit (cfl or viscous)",
    "window": "[t_settle, t_end]: every step in it is a sample; t_end = t_settle + periods T",
    "run_time_s": "wall time of the time-stepping loop (with the per-step measurement); compile_time_s is"
                  " PySPH's code generation and build; wall_time_s the whole run",
    "checks": "density_check: max |rho_PySPH - direct numpy summation| at start and end (summation scheme;"
              " wcsph: eos_rel and arho_err instead); mass; wall_max_displacement and wall_max_speed",
}

#: measured quantities of a run record
MEASURED = ("eps_max", "eps_max_rest", "eps_min", "eps_mean", "compaction_max", "compaction_mean",
            "eps_max_by_period", "eps_lattice", "u_err_l2", "u_err_max", "flow_rate_ratio",
            "flow_rate_drift", "steps_per_time", "run_time_s", "compile_time_s", "wall_time_s")
#: keys of a RunResult's details that are checks
CHECKS = ("density_check", "mass", "wall_max_displacement", "wall_max_speed")
#: keys of a RunResult's details that do not depend on c0: they go to the sweep's problem
PROBLEM_DETAILS = ("nu", "p", "B", "tau_visc", "ncols", "n_fluid", "n_interior", "pysph_version")


def versions() -> dict:
    """Versions of what produced the numbers: c0tool, PySPH (None if absent), numpy, Python.

    Written into every results file of the engine layer (verify and tune)."""
    import platform
    from importlib import metadata

    import numpy as np

    from .. import __version__

    try:
        pysph = metadata.version("pysph")
    except metadata.PackageNotFoundError:
        pysph = None
    return {"c0tool": __version__, "pysph": pysph, "numpy": np.__version__,
            "python": platform.python_version()}


def run_record(case) -> dict:
    """The record of one :class:`~c0tool.engine.verify.VerifyCase` (JSON-able)."""
    r = case.result
    d = r.to_dict()
    details = dict(d["details"])
    return _jsonable({
        "label": case.label, "c0": r.c0, "c0_over_U": r.c0, "c0_over_tool": case.c0_over_paper,
        "c0_source": case.c0_source, "within_eps0": case.within_eps0, "verdict": case.verdict,
        "notes": list(case.notes),
        "dt": r.dt, "dt_cfl": r.dt_cfl, "dt_visc": r.dt_visc, "dt_limit": r.dt_limit, "steps": r.steps,
        "window": {"t_settle": r.t_settle, "t_end": r.t_end, "periods": r.params.window_periods},
        "stable": r.stable, "truncated": r.truncated,
        "measured": {k: d[k] for k in MEASURED},
        "checks": {k: details.pop(k) for k in CHECKS if k in details},
        "diagnostics": {k: v for k, v in details.items() if k not in PROBLEM_DETAILS},
    })


def sweep_record(sw) -> dict:
    """The record of one :class:`~c0tool.engine.verify.Sweep`: problem once, runs after."""
    first = sw.cases[0].result
    params = first.params.to_dict()
    for key in ("c0", "t_settle"):  # per run
        params.pop(key)
    det = first.details
    problem = {**params, **{k: det[k] for k in PROBLEM_DETAILS if k in det},
               "Re": 1.0 * det["B"] / det["nu"], "T": first.T, "U": 1.0, "d": 1.0, "rho0": 1.0,
               "laplacian": sw.paper.laplacian, "h": first.params.k, "start": "parabola",
               "wall_at_B": True, "cutoff": sw.scheme == "summation"}
    return _jsonable({
        "kernel": sw.kernel, "scheme": sw.scheme, "eps0": sw.eps0,
        "viscous_lattice_factor": sw.viscous_lattice_factor, "baseline": sw.baseline.label,
        "problem": problem, "tool": sw.paper.to_dict(), "runs": [run_record(c) for c in sw.cases],
    })


def results_document(sweeps, command: str) -> dict:
    """The results file's content for :class:`~c0tool.engine.verify.Sweep` s and their command."""
    from .pysph_run import EQUATIONS

    kernels = sorted({sw.kernel for sw in sweeps})
    schemes = sorted({sw.scheme for sw in sweeps})
    return {
        "format": RESULTS_FORMAT,
        "command": command,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "versions": versions(),
        "definitions": DEFINITIONS,
        "engine": {"kernels": {k: {"name": k, **KERNELS[k], "pysph_module": "pysph.base.kernels"}
                               for k in kernels},
                   "equations": {s: EQUATIONS[s] for s in schemes}},
        "sweeps": [sweep_record(sw) for sw in sweeps],
    }


def results_text(doc: dict) -> str:
    """The results file's text (checked first: a document that fails :func:`validate` is refused)."""
    validate(doc, "the results")
    return json.dumps(_jsonable(doc), indent=1, allow_nan=False) + "\n"


# --------------------------------------------------------------------------- reading
def table_rows(sw: dict) -> list[dict]:
    """The sweep's table, derived from its runs: one row per run, ratios against the baseline."""
    base = next((r for r in sw["runs"] if r["label"] == sw.get("baseline", "10 U")), sw["runs"][-1])
    rows = []
    for r in sw["runs"]:
        m = r["measured"]
        rows.append({
            "label": r["label"], "c0": r["c0"], "c0_over_U": r["c0_over_U"], "c0_over_tool": r["c0_over_tool"],
            "compaction_max": m["compaction_max"], "compaction_mean": m["compaction_mean"],
            "eps_max": m["eps_max"], "eps_max_rest": m.get("eps_max_rest"),
            "eps_max_over_eps0": m["eps_max"] / sw["eps0"], "within_eps0": r["within_eps0"],
            "u_err_l2": m["u_err_l2"], "u_err_max": m["u_err_max"], "flow_rate_ratio": m["flow_rate_ratio"],
            "flow_rate_drift": m["flow_rate_drift"], "dt": r["dt"], "dt_limit": r["dt_limit"],
            "t_settle": r["window"]["t_settle"], "t_end": r["window"]["t_end"],
            "steps": r["steps"], "steps_vs_10U": r["steps"] / base["steps"],
            "run_time_s": m["run_time_s"], "time_vs_10U": m["run_time_s"] / base["measured"]["run_time_s"],
        })
    return rows


def paper_run_outcome(sw: dict) -> tuple[str | None, bool | None]:
    """(its verdict sentence, within_eps0) of the sweep's run at the paper's c0 ("1 x tool"),
    if it was run (the results file's key stays ``tool``)."""
    r = next((r for r in sw["runs"] if r["label"] == "1 x tool"), None)
    return (r["verdict"], r["within_eps0"]) if r else (None, None)


_SWEEP_NEED = ("kernel", "scheme", "eps0", "problem", "tool", "runs")
_RUN_NEED = ("label", "c0", "c0_over_U", "dt", "dt_limit", "steps", "window", "within_eps0",
             "verdict", "measured", "checks")
_MEASURED_NEED = ("eps_max", "compaction_max", "compaction_mean", "u_err_l2", "u_err_max",
                  "flow_rate_ratio", "flow_rate_drift", "run_time_s")


def validate(doc, where: str) -> dict:
    """``doc`` if it is a format-2 results document, else :class:`InputError` naming ``where``."""
    if not isinstance(doc, dict) or doc.get("format") != RESULTS_FORMAT:
        found = doc.get("format") if isinstance(doc, dict) else None
        hint = " (format 1: convert it with c0tool.engine.results.upgrade_v1)" if found == V1_FORMAT else ""
        raise InputError(f"{where}: not a c0tool verify results file of format {RESULTS_FORMAT!r}{hint}")
    sweeps = doc.get("sweeps")
    if not isinstance(sweeps, list) or not sweeps:
        raise InputError(f"{where}: no sweeps in the results file")
    for i, sw in enumerate(sweeps):
        if not isinstance(sw, dict) or any(k not in sw for k in _SWEEP_NEED):
            raise InputError(f"{where}: sweep {i} lacks one of {', '.join(_SWEEP_NEED)}")
        if not isinstance(sw["runs"], list) or not sw["runs"]:
            raise InputError(f"{where}: sweep {i} has no runs")
        for j, r in enumerate(sw["runs"]):
            if not isinstance(r, dict) or any(k not in r for k in _RUN_NEED):
                raise InputError(f"{where}: run {j} of sweep {i} lacks one of {', '.join(_RUN_NEED)}")
            if not isinstance(r["measured"], dict) or any(k not in r["measured"] for k in _MEASURED_NEED):
                raise InputError(f"{where}: run {j} of sweep {i}: measured lacks one of {', '.join(_MEASURED_NEED)}")
            w = r["window"]
            if not (isinstance(w, dict) and "t_settle" in w and "t_end" in w):
                raise InputError(f"{where}: run {j} of sweep {i}: window lacks t_settle or t_end")
    for key in ("command", "definitions", "engine"):
        if key not in doc:
            raise InputError(f"{where}: the results file lacks {key!r}")
    return doc


def load_results(path) -> dict | None:
    """The results file at ``path`` (None if absent); :class:`InputError` naming it if invalid."""
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the results file ({exc})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    return validate(doc, path)


# --------------------------------------------------------------------------- format 1
#: format-1 run parameters that depend on c0 (the rest of a run's params is the problem)
_V1_PER_RUN = ("c0", "t_settle", "t_end", "window", "dt", "dt_cfl", "dt_visc")


def _v1_run(case: dict) -> dict:
    run, prm = case["run"], case["run"]["params"]
    window = float(prm["t_end"]) - float(prm["t_settle"])
    periods = window / float(prm["T"])
    whole = int(math.floor(periods * (1 + 1e-12)))
    eps_lat = run["eps_lattice"]
    dc = run["density_check"]
    diag_keys = ("t_compaction_max", "u_err_l2_interior", "u_err_max_interior", "profile_fit",
                 "u_err_l2_end", "u_err_max_end", "v_max_end", "au_initial_interior", "n_samples",
                 "t_final")
    return {
        "label": case["label"], "c0": case["c0"], "c0_over_U": case["c0_over_U"],
        "c0_over_tool": case["c0_over_tool"], "c0_source": case["c0_source"],
        "within_eps0": case["within_eps0"], "verdict": case["verdict"], "notes": list(case["notes"]),
        "dt": prm["dt"], "dt_cfl": prm["dt_cfl"], "dt_visc": prm["dt_visc"],
        "dt_limit": "viscous" if prm["dt_visc"] < prm["dt_cfl"] else "cfl", "steps": run["steps"],
        "window": {"t_settle": prm["t_settle"], "t_end": prm["t_end"], "periods": periods},
        "stable": run["stable"], "truncated": run["truncated"],
        "measured": {
            **{k: run[k] for k in ("eps_max", "eps_min", "eps_mean", "compaction_max", "compaction_mean",
                                   "u_err_l2", "u_err_max", "flow_rate_ratio", "flow_rate_drift",
                                   "run_time_s", "compile_time_s", "wall_time_s")},
            # derived: rho_rest is one constant, so max(rho/rho_rest) = (1 + eps_max)/(1 + eps_lattice)
            "eps_max_rest": (1.0 + run["eps_max"]) / (1.0 + eps_lat) - 1.0,
            # format 1 measured one window of `periods` periods: its max is that period's max
            "eps_max_by_period": [run["eps_max"]] if whole == 1 and periods < 1 + 1e-9 else [],
            "eps_lattice": eps_lat, "steps_per_time": 1.0 / prm["dt"],
        },
        "checks": {
            "density_check": {"start": {"fluid": dc["fluid_start"], "wall": dc["wall_start"]},
                              "end": {"fluid": dc["fluid_end"], "wall": dc["wall_end"]}, "what": dc["what"]},
            "mass": run["mass"], "wall_max_displacement": run["wall_max_displacement"],
            "wall_max_speed": run["wall_max_speed"],
        },
        "diagnostics": {**{k: run[k] for k in diag_keys},
                        "eps_initial": [run["eps_initial_min"], run["eps_initial_max"]]},
    }


def upgrade_v1(doc: dict, where: str = "the results") -> dict:
    """A format-1 results document as format 2, every number kept once.

    Format 1 stored, per sweep, ``rows`` (a table), ``cases`` (each with its own copy of
    ``definitions``, ``tool``, ``problem``, ``measured`` and the engine's ``run`` dict) and
    a sweep-level ``problem`` that was the first case's (its window is that case's, not
    the sweep's). Here the run parameters identical in every case of a sweep form its
    ``problem``; those that differ (c0, dt, the window) stay with each run; the PySPH
    classes and kernel mapping move to the top. ``rows``, the sweep verdict and
    ``B_eff_over_B`` are derived and are not copied (:func:`table_rows` rebuilds the rows).
    Raises :class:`InputError` if the document is not format 1 or the cases disagree on
    what format 2 stores once.
    """
    # longer than 60 lines and read better whole: one mapping from format 1 to 2, field by field
    if not isinstance(doc, dict) or doc.get("format") != V1_FORMAT:
        raise InputError(f"{where}: not a format-1 verify results file")
    kernels, classes, sweeps = {}, None, []
    for sw in doc["sweeps"]:
        cases = sw["cases"]
        prms = [c["run"]["params"] for c in cases]
        problem = {}
        for key in prms[0]:
            if key in _V1_PER_RUN or key == "classes":
                continue
            vals = [p[key] for p in prms]
            if any(v != vals[0] for v in vals):
                raise InputError(f"{where}: sweep {sw['kernel']}: parameter {key!r} differs between cases")
            problem[key] = vals[0]
        for c in cases:
            if c["run"]["params"]["classes"] != prms[0]["classes"] or c["tool"] != sw["tool"]:
                raise InputError(f"{where}: sweep {sw['kernel']}: cases disagree on the engine or the tool")
        # the kernel class is the one entry of the equations that differs per sweep: it is
        # the kernel mapping's (checked), stored there
        mapping = cases[0]["run"]["kernel_mapping"]
        eqs = {k: v for k, v in prms[0]["classes"].items() if k != "kernel"}
        if prms[0]["classes"].get("kernel") != f"{mapping['pysph_module']}.{mapping['pysph_class']}":
            raise InputError(f"{where}: sweep {sw['kernel']}: its kernel class is not its kernel mapping's")
        classes = classes or eqs
        if eqs != classes:
            raise InputError(f"{where}: the sweeps ran different equations")
        kernels[sw["kernel"]] = mapping
        problem.update(laplacian=cases[0]["problem"]["laplacian"], scheme="summation", kernel=sw["kernel"],
                       window_periods=1.0, mass="rho0", jitter=0.0, seed=0,
                       re=cases[0]["problem"]["Re"])
        sweeps.append({
            "kernel": sw["kernel"], "scheme": "summation", "eps0": sw["eps0"],
            "viscous_lattice_factor": sw["viscous_lattice_factor"], "baseline": "10 U",
            "problem": problem, "tool": sw["tool"], "runs": [_v1_run(c) for c in cases],
        })
    defs = dict(DEFINITIONS)
    return {
        "format": RESULTS_FORMAT,
        "command": doc["command"],
        "created_utc": doc["created_utc"],
        "versions": {"c0tool": None, "pysph": doc.get("pysph_version")},
        "upgraded_from": {"format": V1_FORMAT, "definitions": doc["sweeps"][0]["cases"][0]["definitions"],
                          # format 1 measured one period; today's verify measures 3 by default
                          "command_today": doc["command"].replace(" --out ", " --periods 1.0 --out ", 1)},
        "definitions": defs,
        "engine": {"kernels": kernels, "equations": {"summation": classes}},
        "sweeps": sweeps,
    }
