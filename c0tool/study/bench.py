"""The tool's own speed and accuracy, measured (issue 6). Returns plain dicts; no printing.

Every timing is the best of a few repeats (``timeit``), reported in seconds and as a
ratio to a baseline measured in the same run, because the machine may be shared:

* ``unit``: one numpy evaluation of the kernel f(q) over 10^4 points;
* for the start-up, ``python -c "import numpy"`` (median of subprocess runs).

Accuracy is measured against a reference at 30 significant digits (mpmath), computed
independently of the double-precision paths:

* eps_rho(tau) by the direct lattice sum over every neighbour, with the kernel's exact
  shape and sigma (sympy -> mpmath);
* the mean over the period as the sum of the moving rows' line integrals
  int f(sqrt(x^2 + y^2)/k) dx (mpmath quadrature split at the kernel's breakpoints, at
  30 digits) plus the rows at rest;
* the maximum over the period: candidates from a dense double-precision scan of the
  direct sum (256 samples per cycle of the fastest row) and the tool's own answer, each
  refined at 30 digits (a root of d eps/d tau by the secant method; golden-section search
  on eps where that fails), the largest kept.
"""

from __future__ import annotations

import os
import random
import statistics
import subprocess
import sys
import time
import timeit

import numpy as np

from ..core import cache
from ..core.compaction import SAMPLES_PER_CYCLE, Compaction, layer_stats
from ..core.kernels import Kernel, builtin_names, get_kernel
from ..core.lattice import layer_rows, support_radius
from ..core.solve import default_layer
REFERENCE_DIGITS = 30


def best_time(fn, repeat: int = 5, min_total: float = 0.05) -> float:
    """Best time of one call of fn over ``repeat`` rounds (each round long enough to time)."""
    t0 = time.perf_counter()
    fn()
    once = time.perf_counter() - t0
    number = max(1, int(min_total / max(once, 1e-9)))
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def kernel_unit(K: Kernel, points: int = 10_000, repeat: int = 7) -> float:
    """Seconds of one numpy evaluation of f(q) over ``points`` points in [0, R] (the unit)."""
    q = np.random.default_rng(0).random(points) * K.R
    return best_time(lambda: K.f(q), repeat)


# -- high-precision reference --------------------------------------------------------------------

class _Reference:
    """eps_rho(tau, n) and its tau-derivative at REFERENCE_DIGITS digits (mpmath)."""

    def __init__(self, K: Kernel, n: int, N: int, k: float):
        import mpmath
        import sympy as sp

        self.mp = mpmath
        self.K, self.n, self.N, self.k = K, n, N, k
        with mpmath.workdps(REFERENCE_DIGITS + 10):
            self.f = sp.lambdify(K.q, K.shape, "mpmath")
            self.df = sp.lambdify(K.q, K.dshape, "mpmath")
            self.R = mpmath.mpf(sp.N(K.R_exact, REFERENCE_DIGITS + 10).__str__())
            sigma = mpmath.mpf(sp.N(K.sigma_exact, REFERENCE_DIGITS + 10).__str__())
            self.kk = mpmath.mpf(k)  # the double k, exactly
            self.H = self.R * self.kk
            self.scale = mpmath.sqrt(3) / 2 * sigma / self.kk**2
            self.breaks = [mpmath.mpf(sp.N(sp.nsimplify(b), REFERENCE_DIGITS + 10).__str__()) for b in K.breakpoints]
        self.rows = layer_rows(n, N, support_radius(K.R, k))

    def _row_particles(self, row, shift):
        mp = self.mp
        y2 = mp.mpf(3) / 4 * row.l * row.l
        base = mp.mpf(row.offset) + shift
        X = mp.sqrt(max(self.H**2 - y2, 0))
        for j in range(int(mp.floor(-X - base)) - 1, int(mp.ceil(X - base)) + 2):
            x = base + j
            r2 = x * x + y2
            if r2 <= self.H**2:
                yield x, r2

    def _shift(self, row, tau):
        mp = self.mp
        s = row.freq * tau
        return s - mp.floor(s)

    def eps(self, tau) -> "mpmath.mpf":
        mp = self.mp
        with mp.workdps(REFERENCE_DIGITS + 10):
            tau = mp.mpf(tau)
            total = mp.mpf(0)
            for row in self.rows:
                for _, r2 in self._row_particles(row, self._shift(row, tau)):
                    total += self.f(mp.sqrt(r2) / self.kk)
            return self.scale * total - 1

    def deps(self, tau) -> "mpmath.mpf":
        """d eps / d tau = scale sum_l c_l sum_j f'(r/h) x / (k r)."""
        mp = self.mp
        with mp.workdps(REFERENCE_DIGITS + 10):
            tau = mp.mpf(tau)
            total = mp.mpf(0)
            for row in self.rows:
                if row.freq == 0:
                    continue
                for x, r2 in self._row_particles(row, self._shift(row, tau)):
                    if r2 > 0:
                        r = mp.sqrt(r2)
                        total += row.freq * self.df(r / self.kk) * x / (self.kk * r)
            return self.scale * total

    def mean(self) -> "mpmath.mpf":
        """Rows at rest by their sum at tau = 0; moving rows by their line integral."""
        mp = self.mp
        with mp.workdps(REFERENCE_DIGITS + 10):
            total = mp.mpf(0)
            for row in self.rows:
                if row.freq == 0:
                    for _, r2 in self._row_particles(row, mp.mpf(0)):
                        total += self.f(mp.sqrt(r2) / self.kk)
                    continue
                y2 = mp.mpf(3) / 4 * row.l * row.l
                if self.H**2 <= y2:
                    continue
                X = mp.sqrt(self.H**2 - y2)
                cuts = sorted({mp.mpf(0), X} | {mp.sqrt((self.kk * b) ** 2 - y2) for b in self.breaks
                                                 if (self.kk * b) ** 2 > y2})
                integral = mp.quad(lambda x: self.f(mp.sqrt(x * x + y2) / self.kk), cuts)
                total += 2 * integral  # the integrand is even in x
            return self.scale * total - 1

    def maximum(self, guesses) -> tuple["mpmath.mpf", "mpmath.mpf"]:
        """(t_max, eps_max), each guess (tau0, half-width) refined at high precision."""
        mp = self.mp
        best = None
        with mp.workdps(REFERENCE_DIGITS + 10):
            for t0, w in guesses:
                t = None
                try:
                    cand = mp.findroot(self.deps, (mp.mpf(t0) - w / 4, mp.mpf(t0) + w / 4), solver="secant",
                                       tol=mp.mpf(10) ** (-2 * REFERENCE_DIGITS))
                    if abs(cand - t0) <= w:
                        t = cand
                except (ValueError, ZeroDivisionError):
                    pass
                if t is None:
                    t = self._golden(mp.mpf(t0) - w, mp.mpf(t0) + w)
                v = self.eps(t)
                if best is None or v > best[1]:
                    best = (t - mp.floor(t), v)
        return best

    def _golden(self, a, b):
        mp = self.mp
        g = (mp.sqrt(5) - 1) / 2
        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = self.eps(c), self.eps(d)
        while b - a > mp.mpf(10) ** (-REFERENCE_DIGITS // 2 - 3):
            if fc > fd:
                b, d, fd = d, c, fc
                c = b - g * (b - a)
                fc = self.eps(c)
            else:
                a, c, fc = c, d, fd
                d = a + g * (b - a)
                fd = self.eps(d)
        return (a + b) / 2


def _time_error(t: float, t_ref) -> float:
    """|t - t_ref| on the circle tau mod 1, up to the mirror tau -> 1 - tau: eps_rho is
    even in tau (every row sum g_l is even in its shift), so maxima come in twins and
    the tool reports the earlier one."""
    d = [abs(float(t) - float(x)) % 1.0 for x in (t_ref, 1 - t_ref)]
    return min(min(x, 1.0 - x) for x in d)


def eps_accuracy(K: Kernel, *, k: float = 1.0, N: int = 20, n: int | None = None,
                 samples_per_cycle=(4, 8, 16, 32, 64), mean_samples=(16, 64, 256, 1024, 4096, 16384),
                 repeat: int = 3) -> dict:
    """Time against error of eps_max (sampling density of the period search, with and
    without refinement) and eps_mean (periodic trapezoid rule with M samples, and the
    tool's exact line-integral mean), against the 30-digit reference."""
    n = default_layer(K, N, k)[0] if n is None else n
    c = Compaction(K, n, N, k)
    ref = _Reference(K, n, N, k)
    t0 = time.perf_counter()
    ref_mean = ref.mean()
    # candidates for the reference maximum: a dense scan of the direct sum, and the tool's answer
    M = max(4096, 256 * c.max_freq)
    tau = np.arange(M) / M
    e = c.eps_direct(tau)
    local = np.nonzero((e >= np.roll(e, 1)) & (e >= np.roll(e, -1)))[0]
    top = local[np.argsort(e[local])[::-1][:4]]
    t_tool, _ = c.maximum(c.samples_needed())
    guesses = [(float(tau[i]), 1.0 / M) for i in top] + [(t_tool, 1.0 / M)]
    ref_t, ref_max = ref.maximum(guesses)
    ref_seconds = time.perf_counter() - t0

    def err(v, r):
        return float(abs(ref.mp.mpf(v) - r))

    rows_max = []
    for spc in samples_per_cycle:
        samples = c.samples_needed(spc, min_samples=0)
        t_raw, e_raw = c.maximum(samples, refine=False)
        t_ref, e_ref = c.maximum(samples)
        rows_max.append({
            "samples_per_cycle": spc, "samples": samples,
            "seconds_sampled": best_time(lambda: c.maximum(samples, refine=False), repeat),
            "error_sampled": err(e_raw, ref_max),
            "seconds_refined": best_time(lambda: c.maximum(samples), repeat),
            "error_refined": err(e_ref, ref_max),
            "t_error_refined": _time_error(t_ref, ref_t),
        })
    rows_mean = []
    for M in mean_samples:
        taus = np.arange(M) / M
        rows_mean.append({"method": "trapezoid", "samples": M,
                          "seconds": best_time(lambda: float(np.mean(c.eps(taus))), repeat),
                          "error": err(float(np.mean(c.eps(taus))), ref_mean)})
    rows_mean.append({"method": "exact line integrals (tool)", "samples": None,
                      "seconds": best_time(c.mean, repeat), "error": err(c.mean(), ref_mean)})
    return {
        "kernel": K.name, "k": k, "N": N, "layer": n, "max_freq": c.max_freq,
        "tool_samples_per_cycle": SAMPLES_PER_CYCLE,
        "reference": {"digits": REFERENCE_DIGITS, "eps_mean": str(ref_mean)[:REFERENCE_DIGITS + 3],
                      "eps_max": str(ref_max)[:REFERENCE_DIGITS + 3], "t_max": str(ref_t)[:REFERENCE_DIGITS + 3],
                      "seconds": ref_seconds},
        "max": rows_max, "mean": rows_mean,
    }


# -- solve and assembly ------------------------------------------------------------------------

def solve_timing(K: Kernel, *, N: int = 20, repeat: int = 3) -> dict:
    """Seconds of one numeric ``solve`` (cold: period search included, no cache; warm:
    the layer statistics known) and of the symbolic assembly of F_A - F_B (sympy: the
    sums and F_A - F_B, then the text collected by W'(r); first calls after clearing
    sympy's cache) and of the same text from the disk cache."""
    from ..core.assembly import equation_text, symbolic_imbalance
    from ..core.solve import Problem, arrangements, exact_equation_text, layers_to_solve, solve

    P = Problem(kernel=K, layers=N)

    def cold():
        layer_stats.cache_clear()
        with cache.disabled():
            solve(P, with_equation=False)

    t_cold = best_time(cold, repeat, min_total=0.0)
    layer_stats.cache_clear()
    solve(P, with_equation=False)
    t_warm = best_time(lambda: solve(P, with_equation=False), repeat)
    (n,), _ = layers_to_solve(K, 1.0, N)
    arr = arrangements(K, n, N, 1.0)
    nA, nB = arr.neighbours_A, arr.neighbours_B
    # sympy remembers results (its cache): time the first call after clearing it
    from sympy.core.cache import clear_cache

    clear_cache()
    t0 = time.perf_counter()
    expr, sym, _ = symbolic_imbalance(nA, nB)
    t_sym = time.perf_counter() - t0
    t0 = time.perf_counter()
    equation_text(expr, sym["W'"])
    t_text = time.perf_counter() - t0
    exact_equation_text(nA, nB, 1.0, "seed", True)  # fills the cache
    t_text_cached = best_time(lambda: exact_equation_text(nA, nB, 1.0, "seed", True), repeat)
    return {"kernel": K.name, "N": N, "layer": n,
            "solve_numeric_cold_s": t_cold, "solve_numeric_warm_s": t_warm,
            "symbolic_imbalance_s": t_sym, "equation_text_s": t_text, "equation_text_cached_s": t_text_cached}


# -- sweep -------------------------------------------------------------------------------------

def default_grid():
    """10 eps0 x 10 alpha x 100 Pi x 10 N = 10^5 points."""
    return (np.geomspace(1e-4, 0.1, 10), np.linspace(0.0, 0.25, 10), np.geomspace(1e-5, 1.0, 100),
            np.array([10, 12, 15, 20, 30, 40, 60, 100, 300, 1000]))


def sweep_throughput(K: Kernel, grid=None, *, k: float = 1.0, repeat: int = 3) -> dict:
    """Seconds of a sweep of kappa over the grid: the per-N sums (cold: no cache; warm:
    the layer statistics cached) and the coefficients and roots for every point."""
    from ..core.solve import sweep_kappa, sweep_sums

    eps0, alpha, Pi, N = grid if grid is not None else default_grid()
    points = eps0.size * alpha.size * Pi.size * N.size

    def cold():
        layer_stats.cache_clear()
        with cache.disabled():
            sweep_sums(K, N, k)

    t_sums_cold = best_time(cold, 1, min_total=0.0)
    layer_stats.cache_clear()
    sweep_sums(K, N, k)  # the disk cache is now filled (where it can be written)
    layer_stats.cache_clear()
    t_sums_disk = best_time(lambda: (layer_stats.cache_clear(), sweep_sums(K, N, k)), repeat, min_total=0.0)
    sums = sweep_sums(K, N, k)
    t_roots = best_time(lambda: sweep_kappa(K, eps0, alpha, Pi, N, k=k, sums=sums), repeat)
    sw = sweep_kappa(K, eps0, alpha, Pi, N, k=k, sums=sums)
    return {"kernel": K.name, "k": k, "points": points,
            "grid": {"eps0": eps0.size, "alpha": alpha.size, "Pi": Pi.size, "N": N.size},
            "sums_cold_s": t_sums_cold, "sums_from_cache_s": t_sums_disk, "roots_s": t_roots,
            "total_warm_s": t_sums_disk + t_roots, "points_per_s": points / t_roots,
            "branches": {b: int(np.count_nonzero(sw.branch == i)) for i, b in enumerate(("none", "root", "magnitude"))}}


# -- eps_rho throughput -------------------------------------------------------------------------

def eps_throughput(K: Kernel, *, points: int = 10_000, N: int = 20, n: int = 10, repeat: int = 7) -> dict:
    """eps_rho over ``points`` times against one kernel evaluation over as many points."""
    c = Compaction(K, n, N, 1.0)
    rng = np.random.default_rng(0)
    tau = rng.random(points)
    q = rng.random(points) * K.R
    c.eps(tau)  # fits the row interpolants once (set-up, not part of the timing)
    t_kernel = best_time(lambda: K.f(q), repeat)
    t_eps = best_time(lambda: c.eps(tau), repeat)
    t_direct = best_time(lambda: c.eps_direct(tau), repeat)
    return {"kernel": K.name, "points": points, "layer": n, "N": N,
            "kernel_eval_s": t_kernel, "eps_rho_s": t_eps, "eps_rho_direct_s": t_direct,
            "ratio_eps_to_kernel": t_eps / t_kernel, "ratio_direct_to_kernel": t_direct / t_kernel,
            "max_abs_difference_fast_vs_direct": float(np.max(np.abs(c.eps(tau) - c.eps_direct(tau))))}


# -- start-up ------------------------------------------------------------------------------------

STARTUP_COMMAND = ("solve", "--kernel", "morris", "--eps", "0.01", "--json")


#: the start-up target: a warm solve within this multiple of ``python -c "import numpy"``
STARTUP_TARGET = 2.0


def _new_question() -> tuple[str, ...]:
    """STARTUP_COMMAND with an eps0 no run has asked (a random one in [0.01, 0.011))."""
    eps = 0.01 * (1 + 0.1 * random.random())
    i = STARTUP_COMMAND.index("--eps")
    return (*STARTUP_COMMAND[:i + 1], f"{eps:.15g}", *STARTUP_COMMAND[i + 2:])


def startup(runs: int = 10, python: str | None = None, bytecode: bool = True) -> dict:
    """Median wall time of ``c0tool solve --kernel morris --eps 0.01 --json`` (warm cache)
    against ``python -c "import numpy"``, both as subprocesses started here.

    The command runs as ``python -m c0tool`` with this process's environment (and this
    copy of c0tool first on the path); one run before the timed ones fills the cache.
    With bytecode=True, PYTHONDONTWRITEBYTECODE is dropped from the environment, so that
    the modules run from compiled bytecode as an installed tool does (pip compiles on
    install); with False the environment is left as it is.

    Also timed, interleaved with them: the same command with an eps0 not asked before
    (``new_question_s``), whose engine answer is computed rather than read from the memo
    of answers given (:mod:`c0tool.study.answer`); the layer's statistics still come from
    the cache.
    """
    python = python or sys.executable
    # the folder that holds this copy of the c0tool package (this file is c0tool/study/bench.py)
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)

    def wall(cmd):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=root)
        dt = time.perf_counter() - t0
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed: {proc.stderr.decode(errors='replace').strip()}")
        return dt

    tool = [python, "-m", "c0tool", *STARTUP_COMMAND]
    numpy_cmd = [python, "-c", "import numpy"]
    # for the record: the floor that the command line library sets (typer parses options)
    floor_cmd = [python, "-c", "import numpy, typer"]
    wall(tool)  # warm-up: fills the cache
    base, times, floor, fresh = [], [], [], []
    for i in range(runs):  # interleaved, so that a busy spell hits all four
        base.append(wall(numpy_cmd))
        times.append(wall(tool))
        floor.append(wall(floor_cmd))
        # a question not asked before (another eps0 each run): the layer's statistics come from
        # the cache, the engine's answer is computed (c0tool.study.answer keeps only answers given)
        fresh.append(wall([python, "-m", "c0tool", *_new_question()]))
    b, t = statistics.median(base), statistics.median(times)
    return {"command": "c0tool " + " ".join(STARTUP_COMMAND), "runs": runs, "import_numpy_s": b,
            "solve_json_s": t, "ratio": t / b, "target_ratio": STARTUP_TARGET,
            "new_question_s": statistics.median(fresh),
            "new_question_ratio_paired_median": statistics.median(x / y for x, y in zip(fresh, base)),
            # each solve run against the numpy run just before it: robust to a drifting machine
            "ratio_paired_median": statistics.median(x / y for x, y in zip(times, base)),
            "import_numpy_typer_s": statistics.median(floor),
            "bytecode": bytecode or not os.environ.get("PYTHONDONTWRITEBYTECODE"),
            "cache_dir": str(cache.cache_dir()) if cache.cache_dir() else None}


# -- everything ----------------------------------------------------------------------------------

def run_steps(kernels=None, with_startup: bool = True) -> int:
    """How many times :func:`run` calls ``step`` (for a progress bar)."""
    return len(builtin_names(solvable=True) if kernels is None else kernels) + 1 + int(with_startup)


def run(kernels=None, *, ks=(1.0, 1.2), with_startup: bool = True, repeat: int = 3,
        step=None) -> dict:
    """All measurements for the given built-in kernels. k = 1 is the paper's case (the
    maximum at T/2); at k = 1.2 it lies between samples for monaghan, morris and
    wendland-c2, which is where the sampling density of the search matters.
    ``step(description)`` is called before each of the run_steps() stages."""
    from ..core.solve import check_solvable

    for name in kernels:  # bench times the c0 solve too: refuse a kernel without one before any work
        check_solvable(get_kernel(name))
    step = step or (lambda description: None)
    out = {"unit": {}, "accuracy": [], "solve": [], "sweep": [], "eps_rho": None, "startup": None}
    kernels = builtin_names(solvable=True) if kernels is None else kernels
    for name in kernels:
        step(f"bench {name}")
        K = get_kernel(name)
        out["unit"][name] = kernel_unit(K)
        for k in ks:
            out["accuracy"].append(eps_accuracy(K, k=k, repeat=repeat))
        out["solve"].append(solve_timing(K, repeat=repeat))
        out["sweep"].append(sweep_throughput(K, repeat=repeat))
    step("bench eps_rho throughput")
    out["eps_rho"] = eps_throughput(get_kernel("morris"))
    if with_startup:
        step("bench start-up")
        out["startup"] = startup()
    return out
