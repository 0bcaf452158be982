"""The compaction function eps_rho(t, n) of a particle in plane shear flow (paper sec. 3).

A particle i of layer n has the density (11), self term included,

    rho_i(t) = m sum_j W(r_ij(t), h),      m = (sqrt(3)/2) d^2 rho0,

and the compaction (15)

    eps_rho(t, n) = rho_i(t) / rho0 - 1 = (sqrt(3)/2) (sigma / k^2) sum_j f(r_ij / h) - 1,

with h = k d and W = sigma f(q) / h^2. The neighbours come row by row: row n + l holds
particles at x = (j + offset + s_l(t)) d, y = l dy, shifted by s_l = c_l t/T (units of
d) with the row's integer frequency c_l (see :mod:`c0tool.core.lattice`). Each row's
contribution

    g_l(s) = sum_j f( sqrt((j + offset + s)^2 + y_l^2) / k )

is a 1-periodic, even function of the shift alone. That is what makes the tool fast and
exact: g_l is evaluated either directly (the reference) or from a piecewise Chebyshev
interpolant fitted once per row shape, on pieces between the shifts where a neighbour
crosses a kernel breakpoint (there g_l is analytic, so the fit reaches round-off with a
few dozen terms; the fit is checked against the direct sum and the row falls back to
direct evaluation where it does not reach round-off). The mean over a period is exact:
a moving row sweeps its shift uniformly |c_l| times, so its mean is the line integral
int f(sqrt(x^2 + y_l^2)/k) dx; rows at rest (c_l = 0) keep their value.

Time is measured as tau = t / T throughout, T = d N^2 / U (19); eps_rho is 1-periodic
in tau and depends neither on d nor on U.

The mass (11) makes the undisturbed lattice sum to rho0 (1 + eps_rho(0)), not rho0. A
user who sets the mass from the initial summation instead (``mass = "lattice"``, the
engine's ``--mass lattice``) divides every density by that rest value:
:func:`with_mass` gives eps_rho against rho0 for either choice.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .errors import InputError
from .lattice import MASS_CHOICES


def with_mass(eps: float, eps_rest: float, mass: str) -> float:
    """eps_rho against rho0 with the particle mass ``mass`` (see :data:`MASS_CHOICES`).

    ``eps`` and ``eps_rest`` are eps_rho with the mass (11): at some instant and of the
    undisturbed lattice (t = 0). With the lattice mass every density is divided by
    1 + eps_rest, so the result is (1 + eps) / (1 + eps_rest) - 1.

    >>> with_mass(0.0296, 0.0293, "rho0")
    0.0296
    >>> round(with_mass(0.0296, 0.0293, "lattice"), 6)
    0.000291
    """
    if mass == "rho0":
        return eps
    if mass == "lattice":
        return (1.0 + eps) / (1.0 + eps_rest) - 1.0
    raise InputError(f"--mass must be one of {', '.join(MASS_CHOICES)}, got {mass!r}")
from .kernels import SUPPORT_RTOL, Kernel, KernelError
from .lattice import SQRT3_2, Row, layer_rows, support_radius

#: evaluation chunk (points) for long time series, to bound memory
_CHUNK = 1 << 15
#: how finely a sign change of eps is located, in t/T (the positive fraction's resolution)
_ROOT_XTOL = 1e-15
#: samples per cycle of the layer's fastest row when searching the period
SAMPLES_PER_CYCLE = 64
#: at most this many samples in a period search; beyond it the layer is refused
MAX_SAMPLES = 1 << 24
#: shifts this close (units of d) to a jump of a row sum are evaluated by direct summation
JUMP_BAND = 1e-7


class RowSum:
    """g(s) = sum_j f(sqrt((j + offset + s)^2 + y2) / k) for one row, s in units of d.

    Only the particles that can enter the closed support r <= H for some shift are
    kept (``x0``: their x positions at s = 0).
    """

    def __init__(self, kernel: Kernel, y2: float, offset: float, k: float):
        self.kernel, self.y2, self.offset, self.k = kernel, y2, offset, k
        H = support_radius(kernel.R, k)
        X = math.sqrt(max(H * H * (1 + 2 * SUPPORT_RTOL) - y2, 0.0))
        lo = math.ceil(-X - 1.0 - offset - 1e-12)
        hi = math.floor(X - offset + 1e-12)
        self.x0 = offset + np.arange(lo, hi + 1, dtype=float)
        self._cheb = None

    # -- reference evaluation --------------------------------------------------------
    def direct(self, s) -> np.ndarray:
        """g(s) by direct summation over the row's particles."""
        s = np.mod(np.asarray(s, dtype=float), 1.0)
        x = self.x0[:, None] + s.reshape(1, -1)
        q = np.sqrt(x * x + self.y2) / self.k
        return self.kernel.f(q).sum(axis=0).reshape(s.shape)

    def direct_derivative(self, s) -> np.ndarray:
        """dg/ds = sum_j f'(q) x / (k r), by direct summation (rows with y != 0 only)."""
        s = np.mod(np.asarray(s, dtype=float), 1.0)
        x = self.x0[:, None] + s.reshape(1, -1)
        r = np.sqrt(x * x + self.y2)
        with np.errstate(invalid="ignore", divide="ignore"):
            terms = self.kernel.df(r / self.k) * np.where(r > 0, x / r, 0.0) / self.k
        return terms.sum(axis=0).reshape(s.shape)

    def mean(self) -> float:
        """int_0^1 g(s) ds = int_R f(sqrt(x^2 + y2)/k) dx (adaptive quadrature, split at kinks)."""
        from scipy.integrate import quad

        edges = self._crossings_x()
        if not edges:
            return 0.0
        f = self.kernel.f
        total = 0.0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # round-off notices; the tolerance is checked in tests
            for a, b in zip(edges[:-1], edges[1:]):
                val, _ = quad(
                    lambda x: float(f(np.array(math.sqrt(x * x + self.y2) / self.k))),
                    a, b, epsabs=1e-15, epsrel=1e-14, limit=200,
                )
                total += val
        return total

    def _crossings_x(self) -> list[float]:
        """x positions (units of d) where the distance to the particle crosses a kernel edge."""
        radii = [self.k * b for b in self.kernel.breakpoints] + [support_radius(self.kernel.R, self.k)]
        xs = set()
        for rho in radii:
            if rho * rho > self.y2:
                xb = math.sqrt(rho * rho - self.y2)
                xs.update((-xb, xb))
        xs = sorted(xs)
        if xs and xs[0] < 0 < xs[-1]:
            xs = sorted(set(xs) | {0.0})
        return xs

    # -- fast evaluation ----------------------------------------------------------------
    def __call__(self, s) -> np.ndarray:
        """g(s), from the interpolant where it reached round-off, else directly."""
        if self._cheb is None:
            self._cheb = _PiecewiseChebyshev.fit(self.direct, self._crossings_s())
        if self._cheb is False:
            return self.direct(s)
        s = np.mod(np.asarray(s, dtype=float), 1.0)
        out = self._cheb(s)
        jumps = self.jump_shifts()
        if jumps.size:
            # at a jump a particle sits on the closed edge r = H (or on a breakpoint where the
            # kernel jumps): the pieces give one-sided limits there, the sum the value itself
            dist = np.abs(s[..., None] - jumps)
            near = np.min(np.minimum(dist, 1.0 - dist), axis=-1) <= JUMP_BAND
            if near.any():
                out = np.array(out, dtype=float)
                out[near] = self.direct(s[near])
        return out

    def jump_shifts(self) -> np.ndarray:
        """Shifts in [0, 1) where g jumps: a particle on an edge where the kernel is not
        continuous (the support edge of a kernel with f(R) != 0, or a jump between pieces)."""
        if getattr(self, "_jumps", None) is None:
            cuts = self._crossings_s()[:-1]  # 1 is 0 again
            value = self.direct(cuts)
            right = self.direct(cuts + 2 * JUMP_BAND)
            left = self.direct(np.mod(cuts - 2 * JUMP_BAND, 1.0))
            scale = max(1.0, float(np.max(np.abs(value), initial=0.0)))
            # a continuous g moves by |g'| 2 JUMP_BAND off the cut; a jump moves by f at the edge
            tol = 1e-5 * scale
            self._jumps = cuts[(np.abs(right - value) > tol) | (np.abs(left - value) > tol)]
        return self._jumps

    def _crossings_s(self) -> np.ndarray:
        """Shifts in [0, 1] at which some particle of the row crosses a kernel edge."""
        cuts = [0.0, 1.0]
        for xb in self._crossings_x():
            if xb == 0.0:
                continue
            s = xb - self.x0
            cuts.extend(s[(s > 0) & (s < 1)])
        cuts = np.unique(np.array(cuts))
        keep = np.concatenate([[True], np.diff(cuts) > 1e-12])
        return cuts[keep]


class _PiecewiseChebyshev:
    """Chebyshev interpolant on pieces [e_i, e_{i+1}], checked against the function."""

    DEGREES = (16, 24, 32, 48)
    MAX_SPLITS = 6

    def __init__(self, edges: np.ndarray, coeffs: np.ndarray):
        self.edges = edges
        self.coeffs = coeffs  # (pieces, degree + 1)
        self.mid = 0.5 * (edges[1:] + edges[:-1])
        self.half = 0.5 * (edges[1:] - edges[:-1])

    @classmethod
    def fit(cls, fn, edges: np.ndarray):
        pieces = []
        stack = [(a, b, 0) for a, b in zip(edges[:-1], edges[1:])][::-1]
        while stack:
            a, b, depth = stack.pop()
            c = _fit_piece(fn, a, b, cls.DEGREES)
            if c is not None:
                pieces.append((a, b, c))
            elif depth < cls.MAX_SPLITS:
                m = 0.5 * (a + b)
                stack.extend([(m, b, depth + 1), (a, m, depth + 1)])
            else:
                return False  # not smooth between the known edges: evaluate directly
        deg = max(len(c) for _, _, c in pieces)
        table = np.zeros((len(pieces), deg))
        for i, (_, _, c) in enumerate(pieces):
            table[i, : len(c)] = c
        e = np.array([pieces[0][0]] + [b for _, b, _ in pieces])
        return cls(e, table)

    def __call__(self, s: np.ndarray) -> np.ndarray:
        idx = np.clip(np.searchsorted(self.edges, s, side="right") - 1, 0, len(self.mid) - 1)
        u = (s - self.mid[idx]) / self.half[idx]
        c = self.coeffs[idx]
        # Clenshaw recurrence, vectorised over the points
        b1 = np.zeros_like(u)
        b2 = np.zeros_like(u)
        two_u = 2.0 * u
        for j in range(c.shape[-1] - 1, 0, -1):
            b1, b2 = two_u * b1 - b2 + c[..., j], b1
        return u * b1 - b2 + c[..., 0]


def _fit_piece(fn, a: float, b: float, degrees) -> np.ndarray | None:
    """Chebyshev coefficients of fn on [a, b] that reproduce it to round-off, or None."""
    from numpy.polynomial import chebyshev as C

    probe = a + (b - a) * (0.5 + 0.5 * np.cos(np.linspace(0.03, math.pi - 0.03, 41) * 1.0001))
    exact = fn(probe)
    scale = max(1.0, float(np.max(np.abs(exact))))
    for n in degrees:
        nodes = np.cos(math.pi * (np.arange(n) + 0.5) / n)  # first kind: never on the edges
        vals = fn(0.5 * (a + b) + 0.5 * (b - a) * nodes)
        coeffs = C.chebfit(nodes, vals, n - 1)
        u = (probe - 0.5 * (a + b)) / (0.5 * (b - a))
        err = float(np.max(np.abs(C.chebval(u, coeffs) - exact)))
        if err <= 2e-14 * scale:
            # drop the tail that is below round-off: it costs time and carries no digits
            tail = np.abs(coeffs) > 1e-17 * scale
            last = int(np.nonzero(tail)[0][-1]) + 1 if tail.any() else 1
            return coeffs[:last]
    return None


@dataclass(frozen=True)
class CompactionStats:
    """eps_rho of one layer over one period (tau = t/T)."""

    eps_0: float
    eps_half: float
    eps_mean: float
    eps_max: float
    t_max: float
    eps_min: float
    t_min: float
    positive_fraction: float
    samples: int


class Compaction:
    """eps_rho(tau, n) for a kernel, smoothing ratio k = h/d, layer n and N half-channel rows."""

    def __init__(self, kernel: Kernel, n: int, N: int = 20, k: float = 1.0):
        if not (isinstance(k, (int, float)) and math.isfinite(k) and k > 0):
            raise InputError(f"k = h/d must be a positive finite number, got {k}")
        self.kernel, self.n, self.N, self.k = kernel, n, N, float(k)
        self.H = support_radius(kernel.R, self.k)
        self.rows: list[Row] = layer_rows(n, N, self.H)
        self.scale = SQRT3_2 * kernel.sigma / (self.k * self.k)
        shapes: dict[tuple[float, float], RowSum] = {}
        for row in self.rows:
            key = (row.y2, row.offset)
            if key not in shapes:
                shapes[key] = RowSum(kernel, row.y2, row.offset, self.k)
        self._sum_of = {row.l: shapes[(row.y2, row.offset)] for row in self.rows}
        self.moving = [r for r in self.rows if r.freq != 0]
        self.static_sum = float(sum(self._sum_of[r.l].direct(0.0) for r in self.rows if r.freq == 0))
        self.max_freq = max((abs(r.freq) for r in self.moving), default=0)

    # -- eps as a function of time ----------------------------------------------------
    def eps(self, tau) -> np.ndarray:
        """eps_rho at times tau = t/T (vectorised)."""
        return self._evaluate(tau, fast=True)

    def eps_direct(self, tau) -> np.ndarray:
        """eps_rho at tau by direct summation over every neighbour (the reference)."""
        return self._evaluate(tau, fast=False)

    def deps(self, tau) -> np.ndarray:
        """d eps_rho / d tau = scale * sum_l c_l g_l'(c_l tau) (direct summation)."""
        tau = np.asarray(tau, dtype=float)
        out = np.zeros(tau.shape)
        for r in self.moving:
            out += r.freq * self._sum_of[r.l].direct_derivative(r.freq * tau)
        return self.scale * out

    def from_shifts(self, shifts: dict[int, np.ndarray | float]) -> np.ndarray:
        """eps_rho for an arbitrary arrangement: row l shifted by shifts[l] (units of d).

        Rows not named keep their place. Shifting a row by a whole number changes nothing.
        """
        total = 0.0
        for row in self.rows:
            total = total + self._sum_of[row.l].direct(np.asarray(shifts.get(row.l, 0.0), dtype=float))
        return self.scale * np.asarray(total) - 1.0

    def _evaluate(self, tau, fast: bool) -> np.ndarray:
        tau = np.asarray(tau, dtype=float)
        flat = tau.reshape(-1)
        out = np.empty(flat.shape)
        for start in range(0, flat.size, _CHUNK):
            t = flat[start:start + _CHUNK]
            acc = np.full(t.shape, self.static_sum)
            for r in self.moving:
                g = self._sum_of[r.l]
                phase = r.freq * t
                acc += g(phase) if fast else g.direct(phase)
            out[start:start + _CHUNK] = acc
        return (self.scale * out - 1.0).reshape(tau.shape)

    # -- statistics over the period ---------------------------------------------------
    def mean(self) -> float:
        """Exact mean of eps_rho over the period (moving rows by their line integrals)."""
        total = self.static_sum + sum(self._sum_of[r.l].mean() for r in self.moving)
        return self.scale * total - 1.0

    def samples_needed(self, samples_per_cycle: int = SAMPLES_PER_CYCLE, min_samples: int = 1024) -> int:
        """Samples for a period search: samples_per_cycle per cycle of the fastest row
        (at least min_samples)."""
        return max(min_samples, samples_per_cycle * self.max_freq)

    def maximum(self, samples: int, refine: bool = True) -> tuple[float, float]:
        """(t_max, eps_max) over the period from ``samples`` equally spaced times, refined
        as in :meth:`stats` (or the best sample itself with refine=False); for measuring
        how the search converges with the sampling."""
        if not self.moving:
            e0 = float(self.eps_direct(0.0))
            return 0.0, e0
        tau = np.arange(samples) / samples
        e = self.eps(tau)
        if not refine:
            i = int(np.argmax(e))
            return float(tau[i]), float(e[i])
        return self._refine_extremum(tau, e, +1)

    def stats(self) -> CompactionStats:
        """eps at 0 and T/2, exact mean, max and min over the period with their times,
        and the fraction of the period with eps > 0 (where (13) gives a pressure)."""
        e0 = float(self.eps_direct(0.0))
        ehalf = float(self.eps_direct(0.5))
        mean = self.mean()
        if not self.moving:
            return CompactionStats(e0, ehalf, mean, e0, 0.0, e0, 0.0, float(e0 > 0), 1)
        M = self.samples_needed()
        if M > MAX_SAMPLES:
            raise InputError(
                f"layer n = {self.n} of N = {self.N} has a row moving {self.max_freq} cells per "
                f"period; searching it needs {M} samples (limit {MAX_SAMPLES}): choose a layer nearer "
                "the centre line (--layer n with smaller n) or fewer --layers"
            )
        tau = np.arange(M) / M
        e = self.eps(tau)
        tmax, emax = self._refine_extremum(tau, e, +1)
        tmin, emin = self._refine_extremum(tau, e, -1)
        jt = self.jump_times()
        if jt.size:
            # a kernel that jumps (f(R) != 0, or between pieces) gives eps an isolated value
            # at the instants a particle sits on the jump; no sampling finds those
            ej = self.eps_direct(jt)
            tie = 2 * np.finfo(float).eps
            if ej.max() > emax + tie:
                emax = float(ej.max())
                tmax = float(jt[ej >= emax - tie].min())
            if ej.min() < emin - tie:
                emin = float(ej.min())
                tmin = float(jt[ej <= emin + tie].min())
        return CompactionStats(
            eps_0=e0, eps_half=ehalf, eps_mean=mean, eps_max=emax, t_max=tmax,
            eps_min=emin, t_min=tmin, positive_fraction=float(self._positive_fraction(tau, e)), samples=M,
        )

    def jump_times(self) -> np.ndarray:
        """Times tau in [0, 1) at which some moving row sits at a jump of its row sum."""
        out = [np.zeros(0)]
        for r in self.moving:
            J = self._sum_of[r.l].jump_shifts()
            if J.size:
                # freq * tau = J (mod 1): |freq| instants per jump
                out.append(np.mod((J[:, None] + np.arange(abs(r.freq))) / r.freq, 1.0).ravel())
        return np.unique(np.concatenate(out))

    def _finite_deps(self, tau: float) -> float:
        """d eps_rho / d tau at one time, refused (KernelError) where the kernel's derivative is
        not finite: e.g. (2-q)**q, whose f' = f (log(2-q) - q/(2-q)) is 0 * inf at q = R where a
        neighbour sits (the root search would otherwise stop inside scipy on a NaN)."""
        v = float(self.deps(tau))
        if not math.isfinite(v):
            raise KernelError(
                f"kernel {self.kernel.name!r}: its derivative dW/dr is not finite where a neighbour sits "
                f"(d eps_rho/dt = {v} at t/T = {float(np.mod(tau, 1.0)):.6g}); the SPH forces need a finite "
                "W'(r) on the whole support 0 <= q <= R, its edge included"
            )
        return v

    def _refine_extremum(self, tau: np.ndarray, e: np.ndarray, sign: int, candidates: int = 16):
        """Global max (sign=+1) or min (sign=-1) over the period, refined to ~1e-12 in tau."""
        from scipy.optimize import brentq, minimize_scalar

        M = tau.size
        v = sign * e
        local = np.nonzero((v >= np.roll(v, 1)) & (v >= np.roll(v, -1)))[0]
        if local.size == 0:
            local = np.array([int(np.argmax(v))])
        order = local[np.argsort(v[local])[::-1]][:candidates]
        found = []
        step = 1.0 / M
        for i in order:
            a, b = tau[i] - step, tau[i] + step
            cand = [float(tau[i])]
            da, db = sign * float(self.deps(a)), sign * float(self.deps(b))
            if da > 0 > db:
                cand.append(brentq(self._finite_deps, a, b, xtol=1e-15, maxiter=200))
            else:  # kink or flat: bracket search on the value
                res = minimize_scalar(
                    lambda t: -sign * float(self.eps_direct(t)), bounds=(a, b), method="bounded",
                    options={"xatol": 1e-13},
                )
                cand.append(float(res.x))
            found.extend((float(np.mod(t, 1.0)), sign * float(self.eps_direct(t))) for t in cand)
        best_v = max(v for _, v in found)
        # the lattice makes extrema come in mirror pairs (tau and 1 - tau about T/2) whose
        # values differ only in the last bits: report the earliest of them, so that the
        # time does not flip between twins with the rounding
        tie = 2 * np.finfo(float).eps
        best_t = min(t for t, v in found if v >= best_v - tie)
        return best_t, sign * best_v

    def _positive_fraction(self, tau: np.ndarray, e: np.ndarray) -> float:
        """Fraction of the period with eps > 0: sign changes refined by root finding.

        Every sign change of the samples is refined at once, by bisection to 1e-15 in tau
        on the direct sums: one vectorised evaluation per halving for all of them (a wide
        support near round-off has hundreds of sign changes: k = 25 has 424, which a
        scalar root finder per change took 30 s to refine, this 0.3 s).
        """
        M = tau.size
        step = 1.0 / M
        pos = e > 0
        nxt = np.roll(pos, -1)
        total = step * float(np.count_nonzero(pos & nxt))
        idx = np.nonzero(pos != nxt)[0]
        if idx.size:
            a = tau[idx]
            b = a + step
            fa, fb = self.eps_direct(a), self.eps_direct(b)
            # the fast and the direct sums straddle 0 differently (|eps| at round-off, or a
            # jump of eps exactly on a sample): the direct values decide
            same = (fa > 0) == (fb > 0)
            total += step * float(np.count_nonzero(same & (fa > 0)))
            keep = ~same & np.isfinite(fa) & np.isfinite(fb)
            a, b, starts_positive = a[keep], b[keep], fa[keep] > 0
            lo, hi = a.copy(), b.copy()
            for _ in range(64):  # 1/M to 1e-15 takes about 40 halvings
                if lo.size == 0 or float(np.max(hi - lo)) <= _ROOT_XTOL:
                    break
                mid = 0.5 * (lo + hi)
                beyond = (self.eps_direct(mid) > 0) == starts_positive  # the root is above mid
                lo, hi = np.where(beyond, mid, lo), np.where(beyond, hi, mid)
            root = 0.5 * (lo + hi)
            total += float(np.sum(np.where(starts_positive, root - a, b - root)))
        return min(max(total, 0.0), 1.0)


def eps_rho(kernel: Kernel, tau, n: int, N: int = 20, k: float = 1.0) -> np.ndarray:
    """eps_rho(t, n) (15) at times tau = t/T for layer n of N, h = k d (vectorised over tau)."""
    return Compaction(kernel, n, N, k).eps(tau)


@lru_cache(maxsize=512)
def layer_stats(kernel: Kernel, n: int, N: int = 20, k: float = 1.0) -> CompactionStats:
    """Compaction(kernel, n, N, k).stats(), computed once per process for each argument set
    (a sweep over eps0, alpha or p reuses the layer's period search), and kept in the
    on-disk cache (:mod:`c0tool.core.cache`) for kernels with a numeric fingerprint."""
    from . import cache

    inputs = None
    if kernel.fingerprint is not None:
        inputs = {"kernel": kernel.fingerprint, "n": n, "N": N, "k": float(k).hex()}
        data = cache.load("stats", inputs, libraries=_STATS_LIBRARIES)
        if data is not None:
            try:
                return CompactionStats(**{f: (int if f == "samples" else float)(data[f]) for f in _STATS_FIELDS})
            except (KeyError, TypeError, ValueError):
                pass  # malformed: recompute and overwrite
    st = Compaction(kernel, n, N, k).stats()
    if inputs is not None:
        cache.store("stats", inputs, {f: getattr(st, f) for f in _STATS_FIELDS}, libraries=_STATS_LIBRARIES)
    return st


#: the libraries whose versions can change the period statistics (part of their cache key)
_STATS_LIBRARIES = ("numpy", "scipy")
_STATS_FIELDS = tuple(CompactionStats.__dataclass_fields__)
