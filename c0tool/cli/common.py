"""What every command shares: the choices, the options, the kernel from the options, the
output helpers (JSON, the console, progress bars) and the global settings (``--json``,
``-q``). One place for each, so that a check or a flag means the same in every command.
"""

from __future__ import annotations

import json
import math
import sys
from enum import Enum
from typing import Optional

import typer

from ..core.errors import InputError

__all__ = ["OPTION_OF", "option_of", "PlotKind", "ReportFormat", "C0Rule", "EngineKernel", "Scheme", "Mass", "C0Pick",
           "Reference", "Find", "Criteria", "output_folder", "KernelOpt", "KernelExprOpt", "SupportOpt", "JsonOpt", "LayersOpt", "KOpt", "kernel_from_options", "KernelUse", "finite", "emit_json", "Settings", "settings", "wants_json", "interactive", "console", "Steps", "output_path"]


class PlotKind(str, Enum):
    """The figures of ``c0tool plot``."""

    EPS = "eps"
    PRESSURE = "pressure"
    KAPPA_EPS0 = "kappa-eps0"
    KAPPA_ALPHA = "kappa-alpha"


class ReportFormat(str, Enum):
    """The formats of ``c0tool report`` (default: both)."""

    MD = "md"
    HTML = "html"


class C0Rule(str, Enum):
    """Where ``verify``'s c0 comes from: the tool's (34) or the rule of thumb 10 U (4).
    For the engine's ``--c0-rule`` option (the verify command is wired to it separately)."""

    TOOL = "tool"
    TEN_U = "10U"


class EngineKernel(str, Enum):
    """The kernels the PySPH engine maps to PySPH classes (c0tool.engine.kernelmap)."""

    MONAGHAN = "monaghan"
    MORRIS = "morris"
    WENDLAND_C2 = "wendland-c2"


class Scheme(str, Enum):
    """The engine's SPH schemes (c0tool.engine.spec.SCHEMES)."""

    SUMMATION = "summation"
    WCSPH = "wcsph"


class Mass(str, Enum):
    """The particle mass (:data:`c0tool.core.lattice.MASS_CHOICES`, shared by solve, verify and
    tune): the paper's (11), or the one that makes the undisturbed lattice sum to rho0."""

    RHO0 = "rho0"
    LATTICE = "lattice"


class Reference(str, Enum):
    """What tune measures compaction against (c0tool.engine.tune.REFERENCES)."""

    RHO0 = "rho0"
    REST = "rest"


class Metric(str, Enum):
    """The compaction a tolerance bounds (c0tool.engine.spec.METRICS), shared by tune and table."""

    MAX = "max"
    P99 = "p99"
    MEAN = "mean"
    ABS = "abs"


class Find(str, Enum):
    """What tune searches for (c0tool.engine.search.GOALS)."""

    CHEAPEST = "cheapest"
    SMALLEST = "smallest"
    MAP = "map"


class Criteria(str, Enum):
    """Which criteria tune runs beside its search (c0tool.engine.tune.CRITERIA_CHOICES)."""

    TEN_U = "10U"
    ALL = "all"
    NONE = "none"


#: the option that sets each quantity a library error may name (c0tool.core.errors): the
#: library names the quantity, the command line says which of its options to change
OPTION_OF = {
    "kernel": "--kernel", "eps0": "--eps", "eps_tol": "--eps", "u_err_tol": "--u-err", "layers": "--layers", "layer": "--layer",
    "k": "--k", "U": "--U", "d": "--d", "p": "--p", "nu": "--nu", "re": "--re", "alpha": "--alpha",
    "gamma": "--gamma", "laplacian": "--laplacian", "jitter": "--jitter", "seed": "--seed", "mass": "--mass",
    "scheme": "--scheme", "reference": "--reference", "c0": "--c0", "ncols": "--columns",
    "window_periods": "--periods", "points": "--points", "bracket": "--bracket", "c0_min": "--c0-min",
    "c0_max": "--c0-max", "max_steps": "--max-steps", "jobs": "--jobs", "find": "--find", "criteria": "--criteria",
    "metric": "--metric",
}
#: where a command calls a quantity by another option
COMMAND_OPTION_OF = {"tune": {"window_periods": "--window"}}


def option_of(command: Optional[str], quantity: str) -> Optional[str]:
    """The option of ``command`` that sets ``quantity`` (None if it has none)."""
    return COMMAND_OPTION_OF.get(command or "", {}).get(quantity) or OPTION_OF.get(quantity)


class C0Pick(str, Enum):
    """Which c0 ``c0tool -q solve`` prints: the recommended one, or the paper's (34)."""

    RECOMMENDED = "recommended"
    PAPER = "paper"


# -- shared options ------------------------------------------------------------------------------

KernelOpt = typer.Option(None, "--kernel", help="Built-in kernel: monaghan, morris, wendland-c2, wendland-c4, composite (composite: eps_rho only, no c0 equation).")
KernelExprOpt = typer.Option(None, "--kernel-expr", help="User kernel shape f(q), q = r/h, e.g. `\"(1-q)**4*(1+4*q)\"`; normalised in 2-D.")
SupportOpt = typer.Option(None, "--support", help="Support R of --kernel-expr (the kernel is zero for q > R).")
JsonOpt = typer.Option(False, "--json", help="Print one JSON object instead of a table.")
LayersOpt = typer.Option(20, "--layers", min=1, help="Rows N in the half channel (B = N sqrt(3)/2 d).")
KOpt = typer.Option(1.0, "--k", help="Smoothing ratio k = h/d.")


def kernel_from_options(name: Optional[str], expr: Optional[str], support: Optional[float], option: str = "--kernel"):
    """The kernel the options name; a bad one is an InputError that names its option."""
    from ..core.kernels import KernelError

    try:
        return _kernel_unchecked(name, expr, support)
    except KernelError as exc:
        raise InputError(f"{'--kernel-expr' if expr is not None else option}: {exc}") from None


def _kernel_unchecked(name: Optional[str], expr: Optional[str], support: Optional[float]):
    from ..core.kernels import get_kernel, user_kernel

    if name is not None and expr is not None:
        raise InputError("--kernel and --kernel-expr are mutually exclusive")
    if expr is not None:
        if support is None:
            raise InputError("--kernel-expr needs --support R")
        return user_kernel(expr, support)
    if support is not None:
        raise InputError("--support goes with --kernel-expr, not with --kernel")
    if name is None:
        raise InputError("choose a kernel with --kernel NAME or --kernel-expr EXPR --support R")
    return get_kernel(name)


class KernelUse:
    """Within this block a KernelError (a kernel that fails in use, e.g. a derivative that is
    not finite where a neighbour sits) names the option that gave the kernel."""

    def __init__(self, expr: Optional[str]):
        self.option = "--kernel-expr" if expr is not None else "--kernel"

    def __enter__(self):
        return self

    def __exit__(self, typ, exc, tb):
        from ..core.kernels import KernelError

        if isinstance(exc, KernelError):
            raise InputError(f"{self.option}: {exc}") from None
        return False


def finite(value: float, option: str, positive: bool = False) -> float:
    if not math.isfinite(value):
        raise InputError(f"{option} must be a finite number, got {value}")
    if positive and value <= 0:
        raise InputError(f"{option} must be positive, got {value}")
    return value


def emit_json(obj) -> None:
    sys.stdout.write(json.dumps(obj, indent=2, allow_nan=False) + "\n")


class Settings:
    """The global options (``c0tool --json --quiet COMMAND``), kept on the click context."""

    def __init__(self, as_json: bool = False, quiet: bool = False):
        self.json = as_json
        self.quiet = quiet


def settings(ctx: typer.Context) -> Settings:
    obj = ctx.find_root().obj
    return obj if isinstance(obj, Settings) else Settings()


def wants_json(ctx: typer.Context, local: bool) -> bool:
    return local or settings(ctx).json


def interactive(ctx: typer.Context, as_json: bool = False) -> bool:
    """Progress bars only for a person at a terminal: never with --json or --quiet, nor
    when stdout or stderr is a pipe or file (CI logs stay free of control codes)."""
    st = settings(ctx)
    return not (as_json or st.json or st.quiet) and sys.stdout.isatty() and sys.stderr.isatty()


def console():
    from ..report.render import console

    return console()


class Steps:
    """A rich progress bar on stderr over a known number of steps, or nothing at all."""

    def __init__(self, show: bool, total: int, title: str):
        self._bar = None
        if show:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                                 TimeElapsedColumn(), console=Console(stderr=True), transient=True)
            self._task = self._bar.add_task(title, total=total)
        self._started = False

    def __enter__(self):
        if self._bar:
            self._bar.start()
        return self

    def __exit__(self, *exc):
        if self._bar:
            self._bar.stop()
        return False

    def step(self, description: str | None = None) -> None:
        """Mark the start of the next stage (the first call starts the count at 0)."""
        if not self._bar:
            return
        if self._started:
            self._bar.advance(self._task)
        self._started = True
        if description:
            self._bar.update(self._task, description=description)

    def advance(self, count: int = 1) -> None:
        if self._bar:
            self._bar.advance(self._task, count)


def output_path(out: str, option: str, suffixes: tuple[str, ...]):
    """An output file the user named: its folder must exist and be writable, its suffix known."""
    import os
    from pathlib import Path

    if not out.strip():
        raise InputError(f"{option}: the file name is empty")
    path = Path(out)
    if path.suffix.lower() not in suffixes:
        raise InputError(f"{option} {out}: the file name must end in " + " or ".join(suffixes))
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        blocker = next((a for a in [folder, *folder.parents] if a.exists()), None)
        if blocker is not None and not blocker.is_dir():
            raise InputError(f"{option} {out}: {blocker} is a file, not a folder")
        raise InputError(f"{option} {out}: folder {folder} does not exist")
    if path.is_dir():
        raise InputError(f"{option} {out}: is a folder")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{option} {out}: folder {folder} is not writable")
    return path


def output_folder(out: str, option: str):
    """An output folder the user named, checked before any work: not empty, not a file
    nor under one, and writable where it will be made (its nearest existing ancestor)."""
    import os
    from pathlib import Path

    if not out.strip():
        raise InputError(f"{option}: the folder name is empty")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {out}: is a file, not a folder")
    existing = next(a for a in [path, *path.parents] if a.exists() or str(a) in ("", "."))
    if existing.exists() and not existing.is_dir():
        raise InputError(f"{option} {out}: {existing} is a file, not a folder")
    if not os.access(existing if str(existing) else Path("."), os.W_OK):
        raise InputError(f"{option} {out}: {existing} is not writable")
    return path
