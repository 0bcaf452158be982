"""Figures of c0tool (matplotlib, Agg backend, deterministic output).

Each ``*_figure`` function computes what it draws from the core and returns a
matplotlib Figure; :func:`save` writes it atomically as PNG or SVG with no time stamp
or software tag in the file, so the same inputs give the same bytes. The report and the
``c0tool plot`` command draw the same figures from here.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Iterable, Optional

import numpy as np

from ..core.compaction import Compaction, layer_stats
from ..core.errors import InputError
from ..core.kernels import Kernel
from ..core.lattice import support_radius
from ..core.solve import DEFAULT_REYNOLDS
from ..core.timestep import RE_H_PLATEAU, crossover_over_U

#: samples over one period for a curve: enough for the fastest row, capped for drawing
PLOT_MIN_SAMPLES = 2048
PLOT_MAX_SAMPLES = 1 << 18
FORMATS = (".png", ".svg")

Progress = Optional[Callable[[int], None]]


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # the Agg backend and no time stamps or hash salt that vary: the same input, the same bytes
    plt.rcParams.update({"svg.hashsalt": "c0tool", "figure.dpi": 100, "path.simplify": True})
    return plt


def default_layers(kernel: Kernel, N: int, k: float = 1.0) -> list[int]:
    """n = 0 (the centre line) and n = N - R (the last layer whose support stays off the wall
    rows, as in the paper's Figure 4), with R the support in rows rounded up."""
    last = N - int(math.ceil(support_radius(kernel.R, k) - 1e-12))
    return [0] if last <= 0 else [0, last]


#: fewest samples per cycle of the fastest row for a curve that is not aliased
PLOT_MIN_PER_CYCLE = 16


def _period_curve(c: Compaction) -> tuple[np.ndarray, np.ndarray]:
    M = min(max(PLOT_MIN_SAMPLES, c.samples_needed()), PLOT_MAX_SAMPLES)
    if M < PLOT_MIN_PER_CYCLE * c.max_freq:
        # fewer samples would draw an aliased curve that is not eps_rho at all
        raise InputError(
            f"layer n = {c.n} of N = {c.N} has a row that passes {c.max_freq} times per period: too fast to "
            f"draw over one period; choose a layer nearer the centre line (--layer) or fewer --layers"
        )
    tau = np.arange(M + 1) / M
    return tau, c.eps(tau)


def eps_panel(ax, kernel: Kernel, ns: Iterable[int], N: int, k: float, pressure: bool = False) -> None:
    """One panel: eps_rho(t, n) over the period for each layer in ``ns`` with its exact mean
    (dotted) and the points t = 0, T/2, or (``pressure``) P_i/(rho0 c0^2) = max(eps_rho, 0).

    The legend goes below the axes, so that it never covers a curve."""
    for i, n in enumerate(ns):
        colour = f"C{i}"
        c = Compaction(kernel, n, N, k)
        tau, e = _period_curve(c)
        if pressure:
            P = np.maximum(e, 0.0)
            ax.plot(tau, P, color=colour, lw=1, label=f"n = {n}")
            ax.fill_between(tau, 0, P, color=colour, alpha=0.25, lw=0)
            continue
        ax.plot(tau, e, color=colour, lw=1, label=f"n = {n}")
        ax.axhline(c.mean(), color=colour, lw=0.8, ls=":", label=f"mean, n = {n}")
        ax.plot([0.0, 0.5], [float(c.eps_direct(0.0)), float(c.eps_direct(0.5))], "o", color=colour, ms=4,
                mec="k", label="t = 0, T/2" if i == 0 else None)
    ax.set_xlim(0, 1)
    ax.set_title(f"{kernel.name} (k = {k:g}, N = {N})", fontsize=10)
    ax.set_ylabel("P_i / (rho0 c0^2)" if pressure else "eps_rho = rho_i/rho0 - 1")
    _legend_below(ax, fontsize=7)


def _legend_below(ax, fontsize: float = 8, ncol: int | None = None):
    """A legend outside the axes, under them: data and legend never overlap."""
    handles, labels = ax.get_legend_handles_labels()
    ncol = ncol or min(len(labels), 5)
    return ax.legend(handles, labels, fontsize=fontsize, ncol=ncol, loc="upper center",
                     bbox_to_anchor=(0.5, -0.16), frameon=False)


def eps_figure(kernel: Kernel, ns: Optional[list[int]] = None, N: int = 20, k: float = 1.0):
    """eps_rho(t, n) (15) over one period T = d N^2 / U (19), one curve per layer, its exact
    mean as a dotted line and the points t = 0 and T/2 marked (the paper's Figure 4)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    eps_panel(ax, kernel, ns or default_layers(kernel, N, k), N, k)
    ax.set_xlabel("t / T")
    fig.tight_layout()
    return fig


def eps_grid_figure(kernels: list[Kernel], N: int = 20, k: float = 1.0, pressure: bool = False):
    """The eps_rho panels of several kernels side by side (the report's Figure 4), or with
    ``pressure`` their pressure pulsation P_i/(rho0 c0^2) = max(eps_rho, 0) by (13)."""
    plt = pyplot()
    cols = 2 if len(kernels) > 1 else 1
    rows = int(math.ceil(len(kernels) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 4.0 * rows), squeeze=False)
    for ax, K in zip(axes.flat, kernels):
        eps_panel(ax, K, default_layers(K, N, k), N, k, pressure=pressure)
        ax.set_xlabel("t / T", labelpad=1)
    for ax in list(axes.flat)[len(kernels):]:
        ax.set_visible(False)
    fig.suptitle("P_i(t) / (rho0 c0^2) by (13): pressure only while eps_rho > 0" if pressure else
                 "Compaction eps_rho(t, n) over one period; dotted: exact mean over T")
    fig.tight_layout()
    return fig


def pressure_figure(kernel: Kernel, ns: Optional[list[int]] = None, N: int = 20, k: float = 1.0):
    """The pressure pulsation P_i(t) / (rho0 c0^2) = max(eps_rho, 0) of the cut-off linear
    EOS (13) over one period: pressure exists only in the shaded intervals."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ns = ns or default_layers(kernel, N, k)
    eps_panel(ax, kernel, ns, N, k, pressure=True)
    ax.set_xlabel("t / T")
    fracs = ", ".join(f"n = {n}: {layer_stats(kernel, n, N, k).positive_fraction:.3f}" for n in ns)
    ax.set_title(f"{kernel.name}: P_i/(rho0 c0^2) by (13); fraction of T with P_i > 0: {fracs}", fontsize=9)
    fig.tight_layout()
    return fig


def _kappa_figure(kernels: list[Kernel], x: np.ndarray, kappa_of, xlabel: str, title: str, logx: bool,
                  progress: Progress):
    """kappa(x) per kernel on log axes, with the 10 U rule (4) as a reference line."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for K in kernels:
        ax.plot(x, kappa_of(K), label=K.name)  # NaN where no c0 > 0 is needed: a gap
        if progress:
            progress(1)
    ax.set_yscale("log")
    if logx:
        ax.set_xscale("log")
    ax.axhline(10.0, color="k", ls="--", lw=1, label="c0 = 10 U rule (4)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("kappa = c0 / U")
    ax.set_title(title, fontsize=10)
    _legend_below(ax, ncol=3)
    fig.tight_layout()
    return fig


def _default_Pi(N: int) -> float:
    """Pi = p d / U^2 of the default problem (Re = U B / nu = DEFAULT_REYNOLDS, d = U = 1)."""
    from ..core.solve import driving_force

    return driving_force(1.0, N, 1.0, None, None)[0]


def kappa_eps0_figure(kernels: list[Kernel], N: int = 20, alpha: float = 0.1,
                      eps_grid: Optional[np.ndarray] = None, progress: Progress = None):
    """kappa = c0/U from (34) against the allowed compaction eps0, with the 10 U rule (4).
    One vectorised sweep per kernel (:func:`c0tool.core.solve.sweep_kappa`)."""
    from ..core.solve import sweep_kappa

    eps_grid = np.geomspace(1e-5, 0.1, 25) if eps_grid is None else np.asarray(eps_grid, dtype=float)
    Pi = _default_Pi(N)
    return _kappa_figure(
        kernels, eps_grid, lambda K: sweep_kappa(K, eps_grid, [alpha], [Pi], [N]).kappa[:, 0, 0, 0],
        "allowed compaction eps0",
        f"c0 against the allowed compaction (k = 1, N = {N}, alpha = {alpha:g}, Re = {DEFAULT_REYNOLDS:g})",
        logx=True, progress=progress)


def kappa_alpha_figure(kernels: list[Kernel], N: int = 20, eps0: Optional[float] = None,
                       alpha_grid: Optional[np.ndarray] = None, progress: Progress = None):
    """kappa = c0/U from (34) against the artificial viscosity alpha (31), at eps0 (default:
    each kernel's maximal eps_rho over T, = eps_rho(T/2) at k = 1 as in Table 2), with the
    10 U rule (4). One vectorised sweep per kernel."""
    from ..core.solve import layers_to_solve, sweep_kappa

    alpha_grid = np.linspace(0.0, 0.25, 26) if alpha_grid is None else np.asarray(alpha_grid, dtype=float)
    Pi = _default_Pi(N)

    def kappa_of(K):
        e = eps0
        if e is None:  # the default of solve: the reference layer's maximal compaction
            (n,), _ = layers_to_solve(K, 1.0, N)
            e = layer_stats(K, n, N, 1.0).eps_max
        return sweep_kappa(K, [e], alpha_grid, [Pi], [N]).kappa[0, :, 0, 0]

    which = "eps0 = eps_rho(T/2) of each kernel" if eps0 is None else f"eps0 = {eps0:g}"
    return _kappa_figure(kernels, alpha_grid, kappa_of, "artificial viscosity alpha",
                         f"c0 against alpha (k = 1, N = {N}, {which}, Re = {DEFAULT_REYNOLDS:g})",
                         logx=False, progress=progress)


#: marker of each run of a verify sweep, by its label (a run of another label gets "o")
_SWEEP_MARKERS = {"0.5 x tool": "v", "1 x tool": "o", "2 x tool": "^", "10 U": "s"}


def verify_sweep_figure(doc: dict):
    """The verify sweeps (a ``c0tool-verify/2`` document) against c0: four panels.

    Top: max(rho/rho0 - 1) of the interior (log scale, each kernel's eps0 dashed) and
    the velocity error against (7); bottom: cost, as steps per unit simulated time (1/dt,
    the binding limit is why it flattens at small c0) and as the loop wall time relative
    to the 10 U run. x is c0/U on a log axis, so each kernel's line runs in the order of
    c0 and cannot zig-zag; the marker says which run a point is (0.5, 1, 2 x the tool's
    c0, 10 U), the colour which kernel. One legend for all panels sits below them.
    """
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullFormatter

    from ..engine.results import table_rows

    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    panels = [("eps_max", "max(rho/rho0 - 1), interior", True),
              ("u_err_l2", "velocity error vs (7), rel. L2", False),
              ("steps_per_time", "steps per unit time, 1/dt (U/d)", False),
              ("time_vs_10U", "loop wall time / that of 10 U", False)]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles = []
    for i, sw in enumerate(doc["sweeps"]):
        colour = colours[i % len(colours)]
        rows = sorted(table_rows(sw), key=lambda r: r["c0_over_U"])
        for r in rows:
            r["steps_per_time"] = 1.0 / r["dt"]
        xs = [r["c0_over_U"] for r in rows]
        name = sw["kernel"] if sw.get("scheme", "summation") == "summation" else f"{sw['kernel']} ({sw['scheme']})"
        for ax, (key, ylabel, logy) in zip(axes.flat, panels):
            ys = [r[key] for r in rows]
            ax.plot(xs, ys, "-", color=colour, lw=1.2)
            for x, y, r in zip(xs, ys, rows):
                ax.plot([x], [y], _SWEEP_MARKERS.get(r["label"], "o"), color=colour, ms=6,
                        mfc="white" if r.get("within_eps0") is False and key == "eps_max" else colour)
            if key == "eps_max":
                ax.axhline(sw["eps0"], color=colour, ls="--", lw=0.9)
        handles.append(Line2D([], [], color=colour, lw=1.2, label=name))
        handles.append(Line2D([], [], color=colour, ls="--", lw=0.9, label=f"eps0 ({sw['kernel']}) = {sw['eps0']:.3g}"))
    for ax, (key, ylabel, logy) in zip(axes.flat, panels):
        ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
            ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("c0 / U")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
        ax.margins(x=0.08, y=0.12)
    handles += [Line2D([], [], color="0.3", ls="none", marker=m, label=f"c0 = {lab}")
                for lab, m in _SWEEP_MARKERS.items()]
    handles.append(Line2D([], [], color="0.3", ls="none", marker="o", mfc="white",
                          label="open marker (top left): max eps > eps0"))
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("PySPH Poiseuille channel: compaction, velocity error and cost against c0", fontsize=11)
    fig.tight_layout(rect=(0, 0.1, 1, 0.97))
    return fig


def save(fig, path: Path) -> Path:
    """Write fig to path (.png or .svg by its suffix) atomically (:mod:`c0tool.core.fileio`), so a
    failed run never leaves a half-written figure; no time stamp or software tag is written."""
    from ..core.fileio import atomic_writer

    plt = pyplot()
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        if suffix not in FORMATS:
            raise InputError(f"{path}: the figure format must be .png or .svg")
        metadata = {"Software": None} if suffix == ".png" else {"Date": None, "Creator": None}
        with atomic_writer(path) as fh:
            fig.savefig(fh, format=suffix[1:], metadata=metadata)
    finally:
        plt.close(fig)
    return path


def _standing(c: dict) -> str:
    """A criterion's label in the tune figure: measured feasible, not feasible, or not run."""
    if c.get("measured") is False or c.get("feasible") is None:
        return "not run"
    return "feasible" if c["feasible"] else "not feasible"


def tune_figure(doc: dict, eps_tol: float | None = None, case: dict | None = None):
    """Speed against error from the engine: one ``c0tool tune`` result (its ``--json`` document).

    Left axis (log-log against c0/U): max(rho/rho0 - 1) and the velocity error of every
    run, the tolerances as horizontal lines, the feasible ranges of one tolerance shaded,
    its cheapest feasible c0 starred and each criterion (the paper's c0, the 10 U rule,
    Morris 1997) as a labelled vertical line; unstable or truncated runs as crosses on the
    bottom edge. Right axis: the cost, steps per unit simulated time 1/dt (the real rule,
    min of the CFL and viscous limits). The legend sits below the axes.

    ``eps_tol`` picks the tolerance whose verdict is drawn (a committed one of
    ``by_tolerance``, drawn thicker); default the headline (first) tolerance, which tune's
    own figure shows. Criteria at the same c0 (the 10 U rule and Morris 1997 often
    coincide) are drawn as one line of alternating dashes in their colours, so both show.
    """
    # longer than 60 lines and read better whole: one figure drawn layer by layer (runs, tolerances, ranges, criteria, cost axis); the layers share the axes
    plt = pyplot()
    runs = sorted(doc["runs"], key=lambda r: r["c0_over_U"])
    ok = [r for r in runs if r["stable"] and r["eps_max"] is not None]
    bad = [r for r in runs if not (r["stable"] and r["eps_max"] is not None)]
    tols = doc.get("by_tolerance") or [{"eps_tol": doc["eps_tol"], "feasible_ranges": doc["feasible_ranges"],
                                        "cheapest": doc["cheapest"], "criteria": doc["criteria"]}]
    shown = tols[0] if eps_tol is None else next((v for v in tols if math.isclose(v["eps_tol"], eps_tol)), None)
    if shown is None:
        committed = ", ".join(f"{v['eps_tol']:g}" for v in tols)
        raise ValueError(f"tolerance {eps_tol:g} is not one of the tune's ({committed})")
    fig, ax = plt.subplots(figsize=(8, 6))
    x = [r["c0_over_U"] for r in ok]
    ax.plot(x, [r["eps_max"] for r in ok], "o-", color="C0", ms=4, label="max(rho/rho0 - 1), interior")
    ax.plot(x, [r["u_err_l2"] for r in ok], "s-", color="C1", ms=4, label="velocity error vs (7), rel. L2")
    stopped = [r for r in ok if r.get("stopped_early")]
    if stopped:  # its eps is where the run stopped (past the largest tolerance): a lower bound, not a measure
        ax.plot([r["c0_over_U"] for r in stopped], [r["eps_max"] for r in stopped], "^", color="C0", mfc="w",
                ms=8, mew=1.5, zorder=4, label="stopped early: eps passed the largest tolerance (at least this)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    styles = ("--", "-.", ":", (0, (5, 1, 1, 1)))
    for i, v in enumerate(tols):
        this = v is shown
        ax.axhline(v["eps_tol"], color="C0", lw=1.8 if this else 0.8, ls=styles[i % len(styles)],
                   label=f"tolerance {v['eps_tol']:g}" + (" (the verdict drawn)" if this and len(tols) > 1 else ""))
    if doc.get("u_err_tol"):
        ax.axhline(doc["u_err_tol"], color="C1", lw=0.9, ls="--", label=f"velocity tolerance {doc['u_err_tol']:g}")
    for j, (lo, hi) in enumerate(shown["feasible_ranges"]):
        ax.axvspan(lo, hi if hi > lo else lo * 1.01, color="C2", alpha=0.12, lw=0,
                   label=f"feasible at {shown['eps_tol']:g}" if j == 0 else None)
    cheap = shown["cheapest"]
    if cheap:
        ax.plot([cheap["c0_over_U"]], [cheap["eps_max"]], "*", color="C2", ms=16, mec="k", zorder=5,
                label=f"cheapest feasible at {shown['eps_tol']:g}: c0 = {cheap['c0_over_U']:.3g} U")
    none_met = None if cheap else f"no c0 in the scan meets {shown['eps_tol']:g}"
    if none_met:  # said in the legend, in red: a note inside the axes would cover the runs drawn there
        ax.plot([], [], " ", label=none_met)
    ymin, ymax = ax.get_ylim()
    if bad:
        ax.plot([r["c0_over_U"] for r in bad], [ymin * 1.15] * len(bad), "x", color="C3", ms=8, mew=2,
                label="unstable or truncated", clip_on=False)
    from ..core.criteria import LABELS as names

    crit = [(key, c) for key, c in shown["criteria"].items() if c["c0_over_U"] is not None]
    colour = {key: f"C{4 + i}" for i, (key, _) in enumerate(shown["criteria"].items())}
    dash = 6.0
    for key, c in crit:
        same = [k for k, o in crit if math.isclose(o["c0_over_U"], c["c0_over_U"], rel_tol=1e-9)]
        n, i = len(same), same.index(key)
        # n lines at one c0: each draws its dash, then leaves room for the others' (offset i dashes)
        ls = (-i * dash, (dash, (n - 1) * dash)) if n > 1 else (0, (dash, 3.0))
        also = [names.get(k, k) for k in same if k != key]
        ax.axvline(c["c0_over_U"], color=colour[key], lw=1.6, ls=ls,
                   label=f"{names.get(key, key)}: {c['c0_over_U']:.3g} U, "
                         f"{_standing(c)}"
                         + (f" (= {', '.join(also)})" if also else ""))
    ax.set_ylim(ymin, ymax)
    ax.set_xlabel("c0 / U")
    ax.set_ylabel("compaction and velocity error")
    ax.grid(True, which="both", alpha=0.25)
    cost = ax.twinx()
    # the rule's dt, not the run's: the engine shortens dt to end on a whole step, by parts in
    # 10^5 that differ from run to run, and on a plateau of equal cost the log axis would zoom in on them
    from ..core.timestep import time_step

    steps = [time_step(r["c0_over_U"], 1.0, doc["k"], doc["nu"]).steps_per_time() for r in ok]
    cost.plot(x, steps, color="0.45", lw=1.5, alpha=0.8, label="cost: steps per unit time 1/dt")
    cost.set_yscale("log")
    if max(steps) < min(steps) * 1.05:  # one cost for every run: show it as the flat line it is,
        # at the height of the left axis that is farthest from every tolerance line and run drawn
        # there, so that it is not read as one of them (it sat on the 2 % line), its value the one tick
        lo, hi = (math.log(v) for v in ax.get_ylim())
        marks = [math.log(v["eps_tol"]) for v in tols] + [math.log(v) for r in ok for v in (r["eps_max"], r["u_err_l2"])
                                                          if v is not None and v > 0]
        marks = [(m - lo) / (hi - lo) for m in marks]
        at = max((0.06 + 0.02 * i for i in range(45)), key=lambda f: min((abs(f - m) for m in marks), default=1.0))
        flat, span_ = math.log(min(steps)), math.log(1.5 ** 2)  # the right axis spans a factor 2.25 in all
        cost.set_ylim(math.exp(flat - at * span_), math.exp(flat + (1 - at) * span_))
        cost.set_yticks([min(steps)], [f"{min(steps):.3g}"])
        cost.minorticks_off()
    cost.set_ylabel("steps per unit simulated time (1/dt)", color="0.35")
    where = f"Re = {doc['re']:.3g}" if doc.get("re") else f"nu = {doc['nu']:.3g}"
    from ..study.calibration import setup_words

    case = case or {}  # what the summary does not repeat: the disordered start and the mass
    variant = "".join(", " + w for w in setup_words(jitter=case.get("jitter") or 0.0, mass=case.get("mass", "rho0"),
                                                    seed=case.get("seed", 0)))
    ax.set_title(f"{doc['kernel']} ({doc.get('scheme', 'summation')}), N = {doc['layers']}, {where}, "
                 f"alpha = {doc['alpha']:g}, k = {doc['k']:g}{variant}: speed against error", fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    h2, l2 = cost.get_legend_handles_labels()
    legend = fig.legend(handles + h2, labels + l2, loc="lower center", ncol=2, fontsize=8, frameon=False)
    for t in legend.get_texts():
        if t.get_text() == none_met:
            t.set_color("C3")
    fig.tight_layout(rect=(0, 0.2, 1, 1))
    return fig


def engine_table_figure(rows, eps_tols=(0.005, 0.01, 0.02)):
    """The engine's c0 table in one figure: the cheapest feasible c0/U against Re_h = U h/nu.

    One line per kernel and compaction tolerance over the ideal scenes (summation scheme,
    lattice start, mass rho0, alpha = 0.1, k = 1; no velocity tolerance); the viscous
    plateau's end c0x = 2 nu/h - U = (2/Re_h - 1) U as a dashed curve, and the regime
    boundary Re_h = 2 (c0x = 0) as a vertical line: to its left every c0 up to c0x costs the
    same step, to its right the step shrinks with every larger c0.
    """
    import math

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.8, 4.6))
    ideal = [r for r in rows if r.scheme == "summation" and not r.jitter and r.mass == "rho0"
             and math.isclose(r.alpha, 0.1) and math.isclose(r.k, 1.0)]
    markers = {"monaghan": "o", "morris": "s", "wendland-c2": "^"}
    styles = {0.005: ":", 0.01: "-", 0.02: "--"}
    kernels = sorted({r.kernel for r in ideal})
    xs, ys, banded, empty = [], [], [], []
    for i, kernel in enumerate(kernels):
        drawn = False
        for eps in eps_tols:
            pts = []
            for r in sorted((r for r in ideal if r.kernel == kernel), key=lambda r: r.Re_h):
                cell = next((c for c in r.cells if math.isclose(c.eps_tol, eps) and c.u_err_tol is None), None)
                if cell and cell.feasible:
                    pts.append((r.Re_h, cell.cheapest_c0_over_U))
                    if cell.failed_above:  # a band: larger c0 of that scan failed (not c0_up's range)
                        banded.append((r.Re_h, cell.cheapest_c0_over_U, f"C{i}", markers.get(kernel, "o")))
            if pts:
                drawn = True
                xs += [p[0] for p in pts]
                ys += [p[1] for p in pts]
                ax.plot(*zip(*pts), ls=styles.get(eps, "-"), marker=markers.get(kernel, "o"), color=f"C{i}",
                        label=f"{kernel}, eps {eps * 100:g} %")
        if not drawn:  # said in the legend, lest a missing kernel read as not run
            n = len([r for r in ideal if r.kernel == kernel])
            empty.append(f"{kernel}: none feasible ({n} scene{'s' if n != 1 else ''}, "
                         f"{min(eps_tols) * 100:g} to {max(eps_tols) * 100:g} %)")
    if banded:  # ringed: a c0 with failures above it, which the next scene need not share
        ax.scatter([b[0] for b in banded], [b[1] for b in banded], s=150, facecolors="none",
                   edgecolors=[b[2] for b in banded], linewidths=1.3, zorder=5)
        ax.scatter([], [], s=150, facecolors="none", edgecolors="0.3", linewidths=1.3,
                   label="ringed: larger c0 failed there (a band)")
    for text in empty:
        ax.plot([], [], " ", label=text)
    lo, hi = (min(xs) / 1.5, max(xs) * 1.5) if xs else (0.1, 20.0)
    floor = min(ys) / 3 if ys else 1e-2
    # c0x falls to 0 at Re_h = 2: drawn down to a third of the lowest measured c0
    end = RE_H_PLATEAU * (1 - 5e-4)
    grid = [x for x in (lo * (min(hi, end) / lo) ** (j / 200) for j in range(201))
            if crossover_over_U(x, signed=True) >= floor]
    if grid:
        ax.plot(grid, [crossover_over_U(x, signed=True) for x in grid], color="0.4", ls=(0, (5, 3)), lw=1.2,
                label=f"c0x = ({RE_H_PLATEAU:g}/Re_h - 1) U, end of the viscous plateau")
    ax.axvline(RE_H_PLATEAU, color="0.2", lw=1.0)
    ax.text(RE_H_PLATEAU * 1.025, 0.97, f"Re_h = {RE_H_PLATEAU:g}: c0x = 0", transform=ax.get_xaxis_transform(),
            va="top", fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("Re_h = U h / nu")
    ax.set_ylabel("cheapest feasible c0 / U")
    ax.set_ylim(bottom=floor)
    ax.set_title("Cheapest feasible c0 against Re_h (the engine's c0 table)", fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    return fig
