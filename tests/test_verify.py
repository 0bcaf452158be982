"""Tests of c0tool.verify: the PySPH set-up of the Poiseuille channel and `c0tool verify`.

The short runs (N = 4 or 8, a few thousand steps at most) share one PySPH build
directory, so the run-time compile (~12-20 s per kernel) happens once for the module.
Tests that need PySPH are skipped without it; the geometry, the results file and the
"not installed" message are tested in any environment.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from c0tool import verify

SQ3 = math.sqrt(3.0)
ROOT = Path(__file__).resolve().parent.parent
needs_pysph = pytest.mark.skipif(not verify.pysph_available(), reason="PySPH not installed")


# ------------------------------------------------------------------ no PySPH needed
def test_unavailable_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "pysph", None)  # makes `import pysph...` fail
    assert verify.pysph_available() is False
    with pytest.raises(verify.VerifyUnavailable) as info:
        verify.run_case("monaghan", 10.0, N=4)
    assert str(info.value) == "PySPH is not installed: pip install 'c0tool[verify]'"
    assert isinstance(info.value, RuntimeError)


# a fresh interpreter in which PySPH cannot be imported (a meta-path finder refuses it,
# whether or not it is installed), running the real console entry point
_NO_PYSPH = """
import sys
class Refuse:
    def find_spec(self, name, path=None, target=None):
        if name == "pysph" or name.startswith("pysph."):
            raise ModuleNotFoundError("No module named " + repr(name), name=name)
        return None
sys.meta_path.insert(0, Refuse())
from c0tool.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_verify_without_pysph_exits_2_with_install_hint():
    for args in (["verify", "--kernel", "monaghan"], ["verify", "--sweep", "--kernel", "morris"]):
        proc = subprocess.run([sys.executable, "-c", _NO_PYSPH, *args], cwd=ROOT,
                              capture_output=True, text=True, timeout=120,
                              env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
        assert proc.returncode == 2, proc.stderr
        assert proc.stdout == ""
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1
        assert "pip install 'c0tool[verify]'" in lines[0]


def test_verify_option_errors_exit_2(capsys):
    from c0tool.cli import main

    # mutually exclusive before anything else, with or without PySPH
    assert main(["verify", "--kernel", "monaghan", "--c0", "3", "--c0-rule", "10U"]) == 2
    assert "--c0 and --c0-rule are mutually exclusive" in capsys.readouterr().err
    if verify.pysph_available():
        for args, msg in [
            (["--kernel", "composite"], "--kernel composite"),
            (["--kernel", "monaghan", "--c0-rule", "20U"], "--c0-rule"),
            (["--kernel", "monaghan", "--c0", "-1"], "--c0"),
            (["--kernel", "monaghan", "--layers", "1"], "--layers"),
            (["--kernel", "monaghan", "--kernel", "morris"], "one kernel"),
            (["--sweep", "--kernel", "monaghan", "--c0", "2"], "--sweep"),
            ([], "--kernel"),
        ]:
            assert main(["verify", *args]) == 2, args
            err = capsys.readouterr().err
            assert msg in err and len(err.strip().splitlines()) == 1, (args, err)


def test_verify_help_cites_equations():
    proc = subprocess.run([sys.executable, "-m", "c0tool", "verify", "--help"], cwd=ROOT,
                          capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "COLUMNS": "200"})
    assert proc.returncode == 0
    for eq in ("(7)", "(13)", "(15)", "(19)", "(31)", "--sweep", "c0tool[verify]"):
        assert eq in proc.stdout, eq


def test_load_results_absent_corrupt_wrong(tmp_path):
    assert verify.load_results(tmp_path / "none.json") is None
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        verify.load_results(bad)
    bad.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ValueError, match="not a c0tool verify results file"):
        verify.load_results(bad)
    bad.write_text(json.dumps({"format": verify.RESULTS_FORMAT, "sweeps": [{"kernel": "x"}]}))
    with pytest.raises(ValueError, match="lacks"):
        verify.load_results(bad)


def test_committed_results_load_and_render():
    """The committed sweep is a valid results file and the report partial renders it."""
    import jinja2

    doc = verify.load_results(ROOT / "reports" / "verify" / "verify.json")
    assert doc is not None
    assert doc["command"].startswith("c0tool verify --sweep")
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(ROOT / "templates")))
    text = env.get_template("_verify.md.j2").render(verify=doc, verify_plot="verify/verify_sweep.png")
    for sw in doc["sweeps"]:
        assert sw["kernel"] in text
        for r in sw["rows"]:
            assert f"{r['compaction_max']:.5f}" in text
        assert ("stayed within eps0" in text) or ("did NOT stay within eps0" in text)
    assert "verify/verify_sweep.png" in text
    assert doc["command"] in text
    # and without results the partial says so instead of failing
    assert "No verification results" in env.get_template("_verify.md.j2").render(verify=None)


@needs_pysph
def test_available():
    assert verify.pysph_available() is True


@needs_pysph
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
    # fluid rows |l| <= N - 1 with the lattice positions; row N (on y = B, where (7)
    # gives u = 0) and beyond are wall rows, enough to cover the support
    assert set(np.unique(pt.row_fluid)) == set(range(-N + 1, N))
    assert set(np.unique(np.abs(pt.row_wall))) == set(range(N, N + pt.n_wall))
    np.testing.assert_allclose(pt.y_fluid, pt.row_fluid * dy)
    j = np.round(pt.x_fluid / d - (pt.row_fluid % 2) / 2)
    np.testing.assert_allclose(pt.x_fluid, (j + (pt.row_fluid % 2) / 2) * d, atol=1e-12)
    assert np.all(np.abs(pt.row_wall) >= N) and pt.first_wall == N
    assert pt.n_reach * dy > pt.H
    assert (np.abs(pt.row_wall).max() - N + 1) == pt.n_wall == 2 * pt.n_reach
    # parabola start
    np.testing.assert_allclose(pt.u_fluid, U * (1 - (pt.y_fluid / pt.B) ** 2))
    # interior rows: the support reaches row N (the wall row at rest, as in the
    # tool's compaction function) but no row beyond, and only those
    li = pt.interior_rows
    assert (N + 1 - li) * dy > pt.H >= (N - li) * dy
    from c0tool.lattice import interior_layers

    assert li == max(interior_layers(N, R * k))
    # the literal reading: fluid rows up to N, first wall row N + 1
    old = verify.build_particles(N, k, d, rho0, U, R, wall_at_B=False)
    assert set(np.unique(old.row_fluid)) == set(range(-N, N + 1)) and old.first_wall == N + 1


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


def test_lattice_viscous_factor():
    """The lattice sum of the Morris term tends to its continuum value for a wide kernel,
    and is well below 1 for Wendland C2 at h = d (its velocity error in the sweep)."""
    from scipy.integrate import quad

    from c0tool.kernels import get_kernel

    for name, k in (("morris", 3.0), ("monaghan", 3.0)):
        K, R = get_kernel(name), verify.KERNELS[name]["R"]
        h = k
        # continuum: sum -> int dA / (m / rho); u = y^2, angular mean of y^2 = r^2 / 2
        cont, _ = quad(lambda r: -np.pi * K.dW(r, h) * r**4 / (r * r + 0.01 * h * h), 0, R * h)
        assert verify.lattice_viscous_factor(name, k) == pytest.approx(cont, rel=2e-3)
        assert 0.98 < cont < 1.0  # the 0.01 h^2 regularisation takes about 1 %
    assert verify.lattice_viscous_factor("wendland-c2") < 0.93
    assert verify.lattice_viscous_factor("monaghan") > 0.99


# ------------------------------------------------------------------ short PySPH runs
@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    if not verify.pysph_available():
        pytest.skip("PySPH not installed")
    return tmp_path_factory.mktemp("pysph-build")


@pytest.fixture(scope="module")
def from_rest(build_dir):
    return verify.run_case("monaghan", 10.0, N=4, t_end=3.0, max_steps=400, start="rest",
                           build_dir=build_dir, return_state=True)


@pytest.fixture(scope="module")
def sheared(build_dir):
    return verify.run_case("monaghan", 10.0, N=4, t_end=4.0, t_settle=1.0, max_steps=400,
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
    # the last fluid row (3 of N = 4) starts at U (1 - 9/16) and stays near it
    assert np.all(np.abs(st["u"][np.abs(st["row"]) == 3] - 7 / 16) < 0.05)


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


def test_wall_row_is_the_no_slip_line(build_dir):
    """The bug this layout fixes: with the fluid rows up to N and the first wall row at
    N + 1, the SPH flow is that of a channel one row wider (u too fast by ~(1 + 1/N)^2).
    With row N as the first wall row the fitted no-slip line is at y = +-B."""
    kw = dict(N=8, window=16.0, build_dir=build_dir)
    new = verify.run_case("monaghan", 1.0, **kw)
    old = verify.run_case("monaghan", 1.0, wall_at_B=False, **kw)
    assert new["params"]["t_settle"] >= 3 * new["params"]["tau_visc"]
    assert abs(new["profile_fit"]["B_eff_over_dy"] - 8.0) < 0.1
    assert abs(old["profile_fit"]["B_eff_over_dy"] - 9.0) < 0.1
    assert new["u_err_l2"] < 0.03 < 0.2 < old["u_err_l2"]
    assert abs(new["flow_rate_drift"]) < 0.01


def test_cli_verify_tiny_run(build_dir, capsys):
    from c0tool.cli import main

    rc = main(["verify", "--kernel", "monaghan", "--layers", "4", "--c0-rule", "10U",
               "--build-dir", str(build_dir), "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    res = json.loads(out.out)
    assert res["c0"] == 10.0 and res["c0_source"].startswith("rule of thumb")
    pb, m = res["problem"], res["measured"]
    assert pb["N"] == 4 and pb["Re"] == 10 and pb["alpha"] == 0.1 and pb["laplacian"] == "morris"
    # the tool's c0 was computed for the same problem (same N, nu, p, alpha, k)
    tool = res["tool"]
    assert (tool["N"], tool["alpha"], tool["k"]) == (4, 0.1, 1.0)
    assert tool["nu"] == pytest.approx(pb["nu"], rel=1e-15)
    assert tool["p"] == pytest.approx(pb["p"], rel=1e-15)
    assert pb["window"][1] - pb["window"][0] == pytest.approx(pb["T"])
    assert m["steps"] > 0 and 0 < m["compaction_mean"] <= m["compaction_max"] < 0.05
    assert res["within_eps0"] == (m["eps_max"] <= res["eps0"])
    assert ("did NOT stay" in res["verdict"]) != res["within_eps0"]
    # the table form says the same thing in words
    assert main(["verify", "--kernel", "monaghan", "--layers", "4", "--c0", "2", "--time", "4",
                 "--build-dir", str(build_dir)]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "measured compaction" in text and "eps0" in text
    assert "shorter than one period" in text


def test_cli_sweep_tiny(build_dir, tmp_path, capsys):
    from c0tool.cli import main

    out_dir = tmp_path / "v"
    rc = main(["verify", "--sweep", "--kernel", "monaghan", "--layers", "4", "--time", "4",
               "--out", str(out_dir), "--build-dir", str(build_dir)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert out.out.strip().splitlines()[-2:] == [str(out_dir / "verify.json"),
                                                 str(out_dir / "verify_sweep.png")]
    assert (out_dir / "verify_sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in out_dir.iterdir()) == ["verify.json", "verify_sweep.png"]
    doc = verify.load_results(out_dir / "verify.json")
    assert doc["command"] == ("c0tool verify --sweep --kernel monaghan --layers 4 --re 10"
                              f" --alpha 0.1 --k 1 --time 4.0 --out {out_dir}")
    (sw,) = doc["sweeps"]
    labels = [r["label"] for r in sw["rows"]]
    assert labels == ["0.5 x tool", "1 x tool", "2 x tool", "10 U"]
    tool_c0 = sw["tool"]["c0"]
    for r, f in zip(sw["rows"][:3], (0.5, 1.0, 2.0)):
        assert r["c0"] == pytest.approx(f * tool_c0, rel=1e-12)
    assert sw["rows"][3]["c0"] == 10.0 and sw["rows"][3]["time_vs_10U"] == 1.0
    # a larger c0 needs a shorter step (CFL), 10 U the shortest
    dts = [c["problem"]["dt"] for c in sw["cases"]]
    assert dts[0] >= dts[1] >= dts[2] > dts[3]
    assert sw["rows"][3]["steps"] == max(r["steps"] for r in sw["rows"])


@pytest.mark.slow
def test_one_period_monaghan(build_dir):
    res = verify.run_case("monaghan", 10.0, N=8, build_dir=build_dir)
    assert res["stable"] and not res["truncated"]
    assert res["params"]["t_end"] >= res["params"]["T"]
    assert res["density_check"]["fluid_end"] < 1e-12
    assert res["compaction_max"] < 0.02


@pytest.mark.slow
def test_sweep_monaghan_n8(build_dir):
    sw = verify.sweep("monaghan", N=8, build_dir=build_dir)
    rows = {r["label"]: r for r in sw["rows"]}
    assert list(rows) == ["0.5 x tool", "1 x tool", "2 x tool", "10 U"]
    tool = sw["tool"]
    assert tool["N"] == 8 and tool["laplacian"] == "morris" and tool["alpha"] == 0.1
    assert sw["problem"]["nu"] == pytest.approx(tool["nu"], rel=1e-15)
    for r in rows.values():
        assert r["within_eps0"] == (r["eps_max"] <= sw["eps0"])
        assert r["u_err_l2"] < 0.07  # steady profile close to (7) for every c0
        assert abs(r["flow_rate_drift"]) < 0.01  # and settled before the window
    # the stiffest EOS compresses least and costs most steps
    assert rows["10 U"]["eps_max"] == min(r["eps_max"] for r in rows.values())
    assert rows["10 U"]["steps"] == max(r["steps"] for r in rows.values())
    # the artificial viscosity alpha c0 h slows the flow at 10 U (flow rate below (7))
    assert rows["10 U"]["flow_rate_ratio"] < 1.0 < rows["1 x tool"]["flow_rate_ratio"]
    assert sw["verdict"] == next(c["verdict"] for c in sw["cases"] if c["label"] == "1 x tool")


@pytest.mark.slow
def test_morris_tool_c0_profile(build_dir):
    res = verify.verify_case("morris", N=8, build_dir=build_dir)
    assert res["c0"] == pytest.approx(res["tool"]["c0"], rel=1e-15)
    run = res["run"]
    assert run["stable"] and not run["truncated"]
    # the wide kernel (3 h) puts the fitted no-slip line ~0.1 row beyond B at N = 8
    # (measured 8.10 rows, velocity error 3.8 %); the old layout was a whole row off
    assert abs(run["profile_fit"]["B_eff_over_dy"] - 8.0) < 0.15
    assert res["measured"]["u_err_l2"] < 0.05
    assert run["density_check"]["fluid_end"] < 1e-12
