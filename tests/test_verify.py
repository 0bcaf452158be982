"""Tests of c0tool.verify: the PySPH set-up of the Poiseuille channel.

The short runs (N = 4, a few hundred steps) share one PySPH build directory, so the
run-time compile (~12-20 s per kernel) happens once for the module.
"""

import math
import sys

import numpy as np
import pytest

pytest.importorskip("pysph")

from c0tool import verify  # noqa: E402

SQ3 = math.sqrt(3.0)


# ------------------------------------------------------------------ no PySPH needed
def test_unavailable_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "pysph", None)  # makes `import pysph...` fail
    assert verify.pysph_available() is False
    with pytest.raises(verify.VerifyUnavailable) as info:
        verify.run_case("monaghan", 10.0, N=4)
    assert str(info.value) == "PySPH is not installed: pip install 'c0tool[verify]'"
    assert isinstance(info.value, RuntimeError)


def test_available():
    assert verify.pysph_available() is True


@pytest.mark.parametrize("name", sorted(verify.KERNELS))
def test_kernel_mapping_matches_pysph(name):
    from pysph.base import kernels as pk

    info = verify.KERNELS[name]
    kern = getattr(pk, info["pysph_class"])(dim=2)
    assert kern.radius_scale == info["R"]
    for h in (1.0, 0.7):
        r = np.linspace(0.0, 1.05 * info["R"] * h, 61)
        ours = verify.kernel_w(name, r, h)
        theirs = np.array([kern.kernel(rij=float(x), h=h) for x in r])
        np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-15)


def test_wendland_c2_is_pysph_wendland_quintic():
    assert verify.KERNELS["wendland-c2"]["pysph_class"] == "WendlandQuintic"
    # 2-D normalisation: integral of W over the plane is 1
    r = np.linspace(0.0, 2.0, 200001)
    w = verify.kernel_w("wendland-c2", r, 1.0)
    assert abs(np.trapezoid(2 * np.pi * r * w, r) - 1.0) < 1e-8


@pytest.mark.parametrize("name", sorted(verify.KERNELS))
@pytest.mark.parametrize("k", [1.0, 1.3])
def test_geometry(name, k):
    R = verify.KERNELS[name]["R"]
    d, rho0, N, U = 0.5, 2.0, 5, 1.5
    pt = verify.build_particles(N, k, d, rho0, U, R)
    dy = SQ3 / 2 * d
    assert pt.m == pytest.approx(SQ3 / 2 * d * d * rho0, rel=1e-15)
    assert pt.B == pytest.approx(N * dy)
    assert pt.H == pytest.approx(R * k * d)
    # fewest columns: ceil(2H/d) + 1, a whole number of d
    assert pt.ncols == math.ceil(2 * pt.H / d - 1e-9) + 1
    assert pt.L == pytest.approx(pt.ncols * d)
    # fluid rows |l| <= N with the lattice positions, walls beyond, cover the support
    assert set(np.unique(pt.row_fluid)) == set(range(-N, N + 1))
    np.testing.assert_allclose(pt.y_fluid, pt.row_fluid * dy)
    j = np.round(pt.x_fluid / d - (pt.row_fluid % 2) / 2)
    np.testing.assert_allclose(pt.x_fluid, (j + (pt.row_fluid % 2) / 2) * d, atol=1e-12)
    assert np.all(np.abs(pt.row_wall) > N)
    assert pt.n_reach * dy > pt.H
    assert (np.abs(pt.row_wall).max() - N) == pt.n_wall == 2 * pt.n_reach
    # parabola start
    np.testing.assert_allclose(pt.u_fluid, U * (1 - (pt.y_fluid / pt.B) ** 2))
    # interior rows: the gap to the first wall row exceeds H, and only those
    li = pt.interior_rows
    assert (N + 1 - li) * dy > pt.H >= (N - li) * dy


@pytest.mark.parametrize("name", sorted(verify.KERNELS))
def test_periodic_images_reproduce_infinite_lattice(name):
    """Summation over the minimal periodic box = summation over an explicit big lattice,
    for the undisturbed lattice and with every row shifted by an arbitrary amount."""
    R = verify.KERNELS[name]["R"]
    d, k, N = 1.0, 1.0, 6
    pt = verify.build_particles(N, k, d, 1.0, 1.0, R)
    xs = np.concatenate([pt.x_fluid, pt.x_wall])
    ys = np.concatenate([pt.y_fluid, pt.y_wall])
    rows = np.concatenate([pt.row_fluid, pt.row_wall])
    rng = np.random.default_rng(1)
    shift = dict((int(l), rng.uniform(-3, 3)) for l in np.unique(rows))
    for shifted in (False, True):
        s = np.array([shift[int(l)] for l in rows]) if shifted else np.zeros(rows.size)
        xb = (xs + s) % pt.L
        # explicit lattice: 9 periods either side, no periodic wrapping at all
        reps = np.arange(-9, 10) * pt.L
        xe = (xb[:, None] + reps[None, :]).ravel()
        ye = np.repeat(ys, reps.size)
        target = np.abs(pt.row_fluid) <= N  # all fluid particles
        xt, yt = xb[: pt.x_fluid.size][target], ys[: pt.x_fluid.size][target]
        periodic = verify.summation_density(xt, yt, xb, ys, pt.m, name, pt.h, pt.L)
        r = np.hypot(xt[:, None] - xe[None, :], yt[:, None] - ye[None, :])
        explicit = pt.m * verify.kernel_w(name, r, pt.h).sum(axis=1)
        np.testing.assert_allclose(periodic, explicit, rtol=0, atol=1e-13)
        if not shifted:  # the wall rows complete every fluid particle's support
            np.testing.assert_allclose(periodic, verify.lattice_density(name),
                                       rtol=0, atol=1e-13)


def test_lattice_density_table1():
    # Table 1, eps(0) for k = 1: Monaghan -0.004120, Morris -0.000131
    assert verify.lattice_density("monaghan") - 1 == pytest.approx(-0.004120, abs=5e-7)
    assert verify.lattice_density("morris") - 1 == pytest.approx(-0.000131, abs=5e-7)


# ------------------------------------------------------------------ short PySPH runs
@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("pysph-build")


@pytest.fixture(scope="module")
def from_rest(build_dir):
    return verify.run_case("monaghan", 10.0, N=4, t_end=3.0, max_steps=400, start="rest",
                           build_dir=build_dir, return_state=True)


@pytest.fixture(scope="module")
def sheared(build_dir):
    return verify.run_case("monaghan", 10.0, N=4, t_end=4.0, max_steps=400,
                           build_dir=build_dir, return_state=True)


def test_density_reported_is_summation(from_rest, sheared):
    for res in (from_rest, sheared):
        chk = res["density_check"]
        for key in ("fluid_start", "wall_start", "fluid_end", "wall_end"):
            assert chk[key] < 1e-12, (key, chk)
    # PySPH's density of the undisturbed lattice = the infinite-lattice direct sum
    eps_lat = verify.lattice_density("monaghan") - 1.0
    assert sheared["eps_lattice"] == pytest.approx(eps_lat, abs=1e-15)
    assert sheared["eps_initial_min"] == pytest.approx(eps_lat, abs=1e-12)
    assert sheared["eps_initial_max"] == pytest.approx(eps_lat, abs=1e-12)
    # the rows really did shear past each other: the centre row moved by about U t
    # (positions are box-wrapped, period L = 5 d), the rows at the wall hardly
    st = sheared["state"]["fluid"]
    t = sheared["t_final"]
    assert t == pytest.approx(4.0) and sheared["steps"] <= 400
    pt = verify.build_particles(4, 1.0, 1.0, 1.0, 1.0, 2.0)
    L = pt.L
    moved = (st["x"] - pt.x_fluid) % L
    assert np.allclose(moved[st["row"] == 0], (0.98 * t) % L, atol=0.05 * t)
    assert np.all(np.abs(st["u"][np.abs(st["row"]) == 4]) < 0.5)


def test_mass(from_rest):
    m = SQ3 / 2 * 1.0**2 * 1.0
    assert from_rest["mass"]["expected"] == pytest.approx(m, rel=1e-15)
    assert from_rest["mass"]["fluid"] == pytest.approx((m, m), rel=1e-15)
    assert from_rest["mass"]["wall"] == pytest.approx((m, m), rel=1e-15)


def test_body_force_acts_in_plus_x(from_rest):
    p = from_rest["params"]["p"]
    assert p > 0
    # at rest on the symmetric lattice the only force is the body force
    lo, hi = from_rest["au_initial_interior"]
    assert lo == pytest.approx(p, rel=1e-9) and hi == pytest.approx(p, rel=1e-9)
    st = from_rest["state"]["fluid"]
    t = from_rest["t_final"]
    assert np.all(st["u"] > 0)
    centre = st["u"][st["row"] == 0].mean()
    assert 0.9 * p * t < centre <= p * t * (1 + 1e-9)
    # y-motion is small and mirror-symmetric (artificial viscosity and compaction at
    # the fluid-wall interface push the outer rows slightly inwards)
    assert np.max(np.abs(st["v"])) < 0.1 * centre
    assert abs(st["v"].sum()) < 1e-12


def test_walls_do_not_move(from_rest, sheared):
    for res in (from_rest, sheared):
        assert res["wall_max_displacement"] == 0.0
        assert res["wall_max_speed"] == 0.0


def test_sheared_run_sane(sheared):
    assert sheared["stable"]
    assert sheared["n_samples"] > 0
    assert 0 < sheared["compaction_max"] < 0.05
    assert sheared["compaction_mean"] <= sheared["compaction_max"]
    # interior rows stay close to the parabola over this short time
    assert sheared["u_err_l2_interior"] < 0.05
    p = sheared["params"]
    assert p["dt"] <= min(0.25 * p["h"] / (p["c0"] + p["U"]), 0.125 * p["h"] ** 2 / p["nu"])
    assert sheared["kernel_mapping"]["pysph_class"] == "CubicSpline"


@pytest.mark.slow
def test_one_period_monaghan(build_dir):
    res = verify.run_case("monaghan", 10.0, N=8, build_dir=build_dir)
    assert res["stable"] and not res["truncated"]
    assert res["params"]["t_end"] >= res["params"]["T"]
    assert res["density_check"]["fluid_end"] < 1e-12
    assert res["compaction_max"] < 0.02
