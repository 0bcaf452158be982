"""Figures of c0tool (matplotlib, Agg backend, deterministic output).

Each ``*_figure`` function computes what it draws from the core and returns a
matplotlib Figure; :func:`save` writes it atomically as PNG or SVG with no time stamp
or software tag in the file, so the same inputs give the same bytes. The report and the
``c0tool plot`` command draw the same figures from here.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Callable, Iterable, Optional

import numpy as np

from .compaction import Compaction
from .kernels import Kernel, get_kernel
from .lattice import support_radius
from .solve import DEFAULT_REYNOLDS, Problem, solve

#: samples over one period for a curve: enough for the fastest row, capped for drawing
PLOT_MIN_SAMPLES = 2048
PLOT_MAX_SAMPLES = 1 << 18
FORMATS = (".png", ".svg")

Progress = Optional[Callable[[int], None]]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"svg.hashsalt": "c0tool", "figure.dpi": 100, "path.simplify": True})
    return plt


def default_layers(kernel: Kernel, N: int, k: float = 1.0) -> list[int]:
    """n = 0 (the centre line) and n = N - R (the last layer whose support stays off the wall
    rows, as in the paper's Figure 4), with R the support in rows rounded up."""
    last = N - int(math.ceil(support_radius(kernel.R, k) - 1e-12))
    return [0] if last <= 0 else [0, last]


def _period_curve(c: Compaction) -> tuple[np.ndarray, np.ndarray]:
    M = min(max(PLOT_MIN_SAMPLES, c.samples_needed()), PLOT_MAX_SAMPLES)
    tau = np.arange(M + 1) / M
    return tau, c.eps(tau)


def _eps_panel(ax, kernel: Kernel, ns: Iterable[int], N: int, k: float, pressure: bool = False) -> None:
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
    ax.legend(fontsize=7)


def eps_figure(kernel: Kernel, ns: Optional[list[int]] = None, N: int = 20, k: float = 1.0):
    """eps_rho(t, n) (15) over one period T = d N^2 / U (19), one curve per layer, its exact
    mean as a dotted line and the points t = 0 and T/2 marked (the paper's Figure 4)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    _eps_panel(ax, kernel, ns or default_layers(kernel, N, k), N, k)
    ax.set_xlabel("t / T")
    fig.tight_layout()
    return fig


def eps_grid_figure(kernels: list[Kernel], N: int = 20, k: float = 1.0):
    """The eps_rho panels of several kernels side by side (the report's Figure 4)."""
    plt = _pyplot()
    cols = 2 if len(kernels) > 1 else 1
    rows = int(math.ceil(len(kernels) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.5 * rows), sharex=True, squeeze=False)
    for ax, K in zip(axes.flat, kernels):
        _eps_panel(ax, K, default_layers(K, N, k), N, k)
    for ax in axes[-1]:
        ax.set_xlabel("t / T")
    for ax in list(axes.flat)[len(kernels):]:
        ax.set_visible(False)
    fig.suptitle("Compaction eps_rho(t, n) over one period; dotted: exact mean over T")
    fig.tight_layout()
    return fig


def pressure_figure(kernel: Kernel, ns: Optional[list[int]] = None, N: int = 20, k: float = 1.0):
    """The pressure pulsation P_i(t) / (rho0 c0^2) = max(eps_rho, 0) of the cut-off linear
    EOS (13) over one period: pressure exists only in the shaded intervals."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ns = ns or default_layers(kernel, N, k)
    _eps_panel(ax, kernel, ns, N, k, pressure=True)
    ax.set_xlabel("t / T")
    fracs = ", ".join(f"n = {n}: {Compaction(kernel, n, N, k).stats().positive_fraction:.3f}" for n in ns)
    ax.set_title(f"{kernel.name}: P_i/(rho0 c0^2) by (13); fraction of T with P_i > 0: {fracs}", fontsize=9)
    fig.tight_layout()
    return fig


def kappa_eps0_figure(kernels: list[Kernel], N: int = 20, alpha: float = 0.1,
                      eps_grid: Optional[np.ndarray] = None, progress: Progress = None):
    """kappa = c0/U from (34) against the allowed compaction eps0, with the 10 U rule (4)."""
    plt = _pyplot()
    eps_grid = np.geomspace(1e-5, 0.1, 25) if eps_grid is None else np.asarray(eps_grid, dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for K in kernels:
        kap = []
        for e in eps_grid:
            kap.append(solve(Problem(K, layers=N, alpha=alpha, eps0=float(e)), with_equation=False).kappa)
            if progress:
                progress(1)
        ax.loglog(eps_grid, [np.nan if x is None else x for x in kap], label=K.name)
    ax.axhline(10.0, color="k", ls="--", lw=1, label="c0 = 10 U rule (4)")
    ax.set_xlabel("allowed compaction eps0")
    ax.set_ylabel("kappa = c0 / U")
    ax.set_title(f"c0 against the allowed compaction (k = 1, N = {N}, alpha = {alpha:g}, Re = {DEFAULT_REYNOLDS:g})",
                 fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def kappa_alpha_figure(kernels: list[Kernel], N: int = 20, eps0: Optional[float] = None,
                       alpha_grid: Optional[np.ndarray] = None, progress: Progress = None):
    """kappa = c0/U from (34) against the artificial viscosity alpha (31), at eps0 (default:
    each kernel's eps_rho(T/2), as in Table 2), with the 10 U rule (4)."""
    plt = _pyplot()
    alpha_grid = np.linspace(0.0, 0.25, 26) if alpha_grid is None else np.asarray(alpha_grid, dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for K in kernels:
        kap = []
        for a in alpha_grid:
            kap.append(solve(Problem(K, layers=N, alpha=float(a), eps0=eps0), with_equation=False).kappa)
            if progress:
                progress(1)
        ax.semilogy(alpha_grid, [np.nan if x is None else x for x in kap], label=K.name)
    ax.axhline(10.0, color="k", ls="--", lw=1, label="c0 = 10 U rule (4)")
    ax.set_xlabel("artificial viscosity alpha")
    ax.set_ylabel("kappa = c0 / U")
    which = "eps0 = eps_rho(T/2) of each kernel" if eps0 is None else f"eps0 = {eps0:g}"
    ax.set_title(f"c0 against alpha (k = 1, N = {N}, {which}, Re = {DEFAULT_REYNOLDS:g})", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def builtin_kernels(names: Optional[list[str]] = None) -> list[Kernel]:
    from .kernels import builtin_names, builtin_spec

    names = names or [n for n in builtin_names() if builtin_spec(n).available]
    return [get_kernel(n) for n in names]


def save(fig, path: Path) -> Path:
    """Write fig to path (.png or .svg by its suffix) atomically: a temporary file in the same
    folder, then os.replace, so a failed run never leaves a half-written figure."""
    plt = _pyplot()
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"{path}: the figure format must be .png or .svg")
    metadata = {"Software": None} if suffix == ".png" else {"Date": None, "Creator": None}
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=suffix, dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fig.savefig(fh, format=suffix[1:], metadata=metadata)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a figure is as readable as any file
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    finally:
        plt.close(fig)
    return path
