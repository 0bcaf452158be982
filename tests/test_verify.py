"""`c0tool verify` and the PySPH engine (c0tool.engine): the channel's set-up, both schemes.

The short runs (N = 4 or 8, a few hundred to a few thousand steps) share one PySPH build
folder, so the run-time compile (~12-20 s per kernel and scheme) happens once for the
module. Tests that need PySPH are skipped without it; the input checks and the install
hint are tested in any environment (tests/test_engine.py has the numpy-only parts).
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from c0tool.engine import pysph_run as E
from c0tool.engine import results as ER
from c0tool.engine import verify as EV
from c0tool.engine.geometry import build_particles, lattice_density
from c0tool.engine.kernelmap import KERNELS, kernel_w
from c0tool.engine.spec import RunParams
from c0tool.core.lattice import SQRT3_2

ROOT = Path(__file__).resolve().parent.parent
needs_pysph = pytest.mark.skipif(not E.pysph_available(), reason="PySPH not installed")


# ------------------------------------------------------------------ no PySPH needed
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


def _no_pysph(*args):
    return subprocess.run([sys.executable, "-c", _NO_PYSPH, *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})


def test_verify_without_pysph_exits_2_with_install_hint():
    for args in (["verify", "--kernel", "monaghan"], ["verify", "--sweep", "--kernel", "morris"]):
        proc = _no_pysph(*args)
        assert proc.returncode == 2, proc.stderr
        assert proc.stdout == ""
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1
        assert "pip install '.[verify]'" in lines[0]


@pytest.mark.slow  # about 1 s: the default suite stays under a minute; CI runs it with -m slow
def test_input_errors_come_before_the_missing_pysph():
    """Without PySPH a bad option still names the option (exit 2), not the install hint."""
    for args, msg in [(["verify", "--kernel", "wendland-c4"], "--kernel wendland-c4"),
                      (["verify", "--kernel", "monaghan", "--c0", "-1"], "--c0"),
                      (["verify"], "--kernel"),
                      (["verify", "--kernel", "monaghan", "--scheme", "isph"], "--scheme"),
                      (["verify", "--kernel", "monaghan", "--jitter", "0.7"], "--jitter")]:
        proc = _no_pysph(*args)
        assert proc.returncode == 2, (args, proc.stderr)
        err = proc.stderr.strip()
        assert msg in err and "not installed" not in err and len(err.splitlines()) == 1, (args, err)


def test_verify_option_errors_exit_2(capsys):
    from c0tool.cli import main

    for args, msg in [
        (["--kernel", "monaghan", "--c0", "3", "--c0-rule", "10U"], "--c0 and --c0-rule are mutually exclusive"),
        (["--kernel", "composite"], "--kernel composite"),
        (["--kernel", "monaghan", "--c0-rule", "20U"], "--c0-rule"),
        (["--kernel", "monaghan", "--c0", "-1"], "--c0"),
        (["--kernel", "monaghan", "--layers", "1"], "--layers"),
        (["--kernel", "monaghan", "--kernel", "morris"], "one kernel"),
        (["--sweep", "--kernel", "monaghan", "--c0", "2"], "--sweep"),
        (["--kernel", "monaghan", "--mass", "volume"], "--mass"),
        (["--kernel", "monaghan", "--columns", "3"], "--columns"),
        (["--kernel", "monaghan", "--periods", "0"], "--periods"),
        (["--kernel", "monaghan", "--periods", "2", "--time", "3"], "mutually exclusive"),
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
    for eq in ("(7)", "(13)", "(15)", "(19)", "(31)", "--sweep", "--scheme", "wcsph", ".[verify]"):
        assert eq in proc.stdout, eq


def test_committed_results_render_in_the_report_partial():
    """The committed sweep renders; its table and each run's own window come from the runs."""
    import jinja2

    from c0tool.report.build import verify_section

    sec = verify_section(ROOT / "reports" / "verify" / "verify.json")
    doc = sec.pop("doc")
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(ROOT / "templates")))
    text = env.get_template("_verify.md.j2").render(verify=sec, verify_plot="verify/verify_sweep.png")
    for sw, raw in zip(sec["sweeps"], doc["sweeps"]):
        assert sw["kernel"] in text
        for r in raw["runs"]:
            assert f"{r['measured']['compaction_max']:.5f}" in text
            assert f"{r['window']['t_settle']:.4g} .. {r['window']['t_end']:.4g}" in text
        assert ("stayed within eps0" in text) or ("did NOT stay within eps0" in text)
    # the monaghan run at the tool's c0 was measured over 280 .. 536, not 560 .. 816
    assert "| 1 x tool | 0.09897 | 280 .. 536 |" in text
    assert doc["command"] in text
    assert "No verification results" in env.get_template("_verify.md.j2").render(verify=None)


# ------------------------------------------------------------------ PySPH
@needs_pysph
@pytest.mark.parametrize("name", sorted(KERNELS))
def test_kernel_mapping_matches_pysph(name):
    from pysph.base import kernels as pk

    info = KERNELS[name]
    kern = getattr(pk, info["pysph_class"])(dim=2)
    assert kern.radius_scale == info["R"]
    for h in (1.0, 0.7):
        r = np.linspace(0.0, 1.05 * info["R"] * h, 61)
        theirs = np.array([kern.kernel(rij=float(x), h=h) for x in r])
        np.testing.assert_allclose(kernel_w(name, r, h), theirs, rtol=1e-12, atol=1e-15)


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    if not E.pysph_available():
        pytest.skip("PySPH not installed")
    return tmp_path_factory.mktemp("pysph-build")


TINY = RunParams(kernel="monaghan", c0=10.0, N=4, t_settle=1.0, window_periods=3.0 / 16, max_steps=400)


@pytest.fixture(scope="module")
def from_rest(build_dir):
    # start="rest" is not a RunParams choice: a zero-velocity initial state does it
    pt = build_particles(4, 1.0, 1.0, 1.0, 1.0, 2.0)
    state = {"fluid": {"x": pt.x_fluid, "y": pt.y_fluid, "u": np.zeros(pt.x_fluid.size)}, "wall": {}}
    return E.run(TINY.replace(t_settle=0.0), build_dir=build_dir, initial_state=state, return_state=True)


@pytest.fixture(scope="module")
def sheared(build_dir):
    return E.run(TINY.replace(window_periods=3.0 / 16), build_dir=build_dir, return_state=True)


@pytest.fixture(scope="module")
def wcsph(build_dir):
    return E.run(TINY.replace(scheme="wcsph"), build_dir=build_dir, return_state=True)


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_density_reported_is_summation(from_rest, sheared):
    for res, _ in (from_rest, sheared):
        chk = res.details["density_check"]
        for when in ("start", "end"):
            assert chk[when]["fluid"] < 1e-12 and chk[when]["wall"] < 1e-12, chk
    res, st = sheared
    eps_lat = lattice_density("monaghan") - 1.0
    assert res.eps_lattice == pytest.approx(eps_lat, abs=1e-15)
    assert res.details["eps_initial"] == pytest.approx([eps_lat, eps_lat], abs=1e-12)
    # eps against the rest lattice is eps against rho0 rescaled by the one constant
    assert res.eps_max_rest == pytest.approx((1 + res.eps_max) / (1 + eps_lat) - 1, rel=1e-12)
    # the rows really did shear past each other: the centre row moved by about U t
    t = res.t_end
    assert t == pytest.approx(4.0) and res.steps <= 400
    pt = build_particles(4, 1.0, 1.0, 1.0, 1.0, 2.0)
    moved = (st["fluid"]["x"] - pt.x_fluid) % pt.L
    assert np.allclose(moved[st["fluid"]["row"] == 0], (0.98 * t) % pt.L, atol=0.05 * t)
    assert np.all(np.abs(st["fluid"]["u"][np.abs(st["fluid"]["row"]) == 3] - 7 / 16) < 0.05)


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_mass(from_rest, build_dir):
    res, _ = from_rest
    assert res.details["mass"]["expected"] == pytest.approx(SQRT3_2, rel=1e-15)
    assert res.details["mass"]["fluid"] == pytest.approx([SQRT3_2] * 2, rel=1e-15)
    assert res.details["mass"]["wall"] == pytest.approx([SQRT3_2] * 2, rel=1e-15)
    lat = E.run(TINY.replace(mass="lattice", window_periods=1.0 / 16), build_dir=build_dir)
    assert lat.eps_lattice == pytest.approx(0.0, abs=1e-14)  # the lattice sums to rho0 exactly
    assert lat.details["eps_initial"] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert lat.eps_max_rest == pytest.approx(lat.eps_max, abs=1e-15)


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_body_force_acts_in_plus_x(from_rest):
    res, st = from_rest
    p = res.details["p"]
    assert p > 0
    lo, hi = res.details["au_initial_interior"]
    assert lo == pytest.approx(p, rel=1e-9) and hi == pytest.approx(p, rel=1e-9)
    u, v = st["fluid"]["u"], st["fluid"]["v"]
    assert np.all(u > 0)
    centre = u[st["fluid"]["row"] == 0].mean()
    assert 0.9 * p * res.t_end < centre <= p * res.t_end * (1 + 1e-9)
    assert np.max(np.abs(v)) < 0.1 * centre
    assert abs(v.sum()) < 1e-12


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_walls_do_not_move(from_rest, sheared, wcsph):
    for res, _ in (from_rest, sheared, wcsph):
        assert res.details["wall_max_displacement"] == 0.0
        assert res.details["wall_max_speed"] == 0.0


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_sheared_run_sane(sheared):
    res, _ = sheared
    assert res.stable and not res.truncated and res.details["n_samples"] > 0
    assert 0 < res.compaction_max < 0.05 and res.compaction_mean <= res.compaction_max
    assert res.details["u_err_l2_interior"] < 0.05
    assert res.dt <= res.dt_cfl and res.dt_limit == "cfl"
    json.dumps(res.to_dict(), allow_nan=True)


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_wcsph_channel_is_consistent(wcsph):
    """Continuity density is not a summation: its pressure is the Tait EOS of its density,
    its rate is the continuity equation summed in numpy, and it starts at rho0."""
    res, st = wcsph
    assert res.stable and res.params.scheme == "wcsph"
    chk = res.details["density_check"]
    assert chk["start"]["eos_rel"] < 1e-12 and chk["end"]["eos_rel"] < 1e-12
    assert chk["end"]["arho_max"] > 1e-6 and chk["end"]["arho_err"] < 1e-10 * chk["end"]["arho_max"] + 1e-15
    assert res.details["eps_initial"] == [0.0, 0.0] and res.eps_lattice == 0.0
    # it differs from a summation over the same positions by about the lattice's eps_rho(0)
    assert abs(chk["end"]["fluid"] - abs(lattice_density("monaghan") - 1)) < 2e-3
    assert 0.9 < res.flow_rate_ratio < 1.1


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_restart_from_a_state_continues_the_flow(sheared, build_dir):
    res, st = sheared
    again = E.run(TINY.replace(t_settle=0.0, window_periods=1.0 / 16), build_dir=build_dir, initial_state=st)
    assert again.details["restart"] and again.stable
    # restarted at the settled state: the density is summed again from the positions
    assert again.details["density_check"]["start"]["fluid"] < 1e-12
    assert again.flow_rate_ratio == pytest.approx(res.flow_rate_ratio, abs=0.02)
    with pytest.raises(Exception, match="shape"):
        E.run(TINY, build_dir=build_dir, initial_state={"fluid": {"x": np.zeros(3)}, "wall": {}})


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_wall_row_is_the_no_slip_line(build_dir):
    res = E.run(RunParams(kernel="monaghan", c0=1.0, N=8, window_periods=16 / 64), build_dir=build_dir)
    assert res.t_settle >= 3 * res.details["tau_visc"]
    assert abs(res.details["profile_fit"]["B_eff"] / (8 * SQRT3_2) - 1.0) < 0.1 / 8
    assert res.u_err_l2 < 0.03 and abs(res.flow_rate_drift) < 0.01


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_cli_verify_tiny_run(build_dir, capsys):
    from c0tool.cli import main

    rc = main(["verify", "--kernel", "monaghan", "--layers", "4", "--c0-rule", "10U",
               "--build-dir", str(build_dir), "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    res = json.loads(out.out)
    assert res["c0"] == 10.0 and res["c0_source"].startswith("rule of thumb") and res["scheme"] == "summation"
    pb, m, w = res["problem"], res["measured"], res["window"]
    assert pb["N"] == 4 and pb["Re"] == pytest.approx(10) and pb["alpha"] == 0.1 and pb["laplacian"] == "morris"
    tool = res["tool"]
    assert (tool["N"], tool["alpha"], tool["k"]) == (4, 0.1, 1.0)
    assert tool["nu"] == pytest.approx(pb["nu"], rel=1e-15) and tool["p"] == pytest.approx(pb["p"], rel=1e-15)
    # the engine's default window: DEFAULT_WINDOW_PERIODS periods T = N^2
    assert w["t_end"] - w["t_settle"] == pytest.approx(E.DEFAULT_WINDOW_PERIODS * 16.0) and w["periods"] == 3.0
    assert len(m["eps_max_by_period"]) == 3 and max(m["eps_max_by_period"]) == m["eps_max"]
    assert res["steps"] > 0 and 0 < m["compaction_mean"] <= m["compaction_max"] < 0.05
    assert res["within_eps0"] == (m["eps_max"] <= res["eps0"])
    assert ("did NOT stay" in res["verdict"]) != res["within_eps0"]
    assert main(["verify", "--kernel", "monaghan", "--layers", "4", "--c0", "2", "--time", "4",
                 "--build-dir", str(build_dir)]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "measured compaction" in text and "eps0" in text and "shorter than one period" in text


@pytest.mark.slow  # runs PySPH (about 5-20 s each): CI runs these in its PySPH step
def test_cli_sweep_tiny(build_dir, tmp_path, capsys):
    from c0tool.cli import main

    out_dir = tmp_path / "v"
    rc = main(["verify", "--sweep", "--kernel", "monaghan", "--layers", "4", "--time", "4",
               "--out", str(out_dir), "--build-dir", str(build_dir)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert out.out.strip().splitlines()[-2:] == [str(out_dir / "verify.json"), str(out_dir / "verify_sweep.png")]
    assert sorted(p.name for p in out_dir.iterdir()) == ["verify.json", "verify_sweep.png"]
    doc = ER.load_results(out_dir / "verify.json")
    assert doc["command"] == ("c0tool verify --sweep --kernel monaghan --layers 4 --re 10"
                              f" --alpha 0.1 --k 1 --time 4.0 --out {out_dir}")
    (sw,) = doc["sweeps"]
    rows = ER.table_rows(sw)
    assert [r["label"] for r in rows] == ["0.5 x tool", "1 x tool", "2 x tool", "10 U"]
    for r, f in zip(rows[:3], (0.5, 1.0, 2.0)):
        assert r["c0"] == pytest.approx(f * sw["tool"]["c0"], rel=1e-12)
    assert rows[3]["c0"] == 10.0 and rows[3]["time_vs_10U"] == 1.0
    dts = [r["dt"] for r in rows]
    assert dts[0] >= dts[1] >= dts[2] > dts[3]
    assert rows[3]["steps"] == max(r["steps"] for r in rows)
    assert "equations" in doc["engine"] and doc["engine"]["kernels"]["monaghan"]["pysph_class"] == "CubicSpline"


@pytest.mark.slow
def test_one_period_monaghan(build_dir):
    res = E.run(RunParams(kernel="monaghan", c0=10.0, N=8), build_dir=build_dir)
    assert res.stable and not res.truncated and res.t_end - res.t_settle == pytest.approx(64.0)
    assert res.details["density_check"]["end"]["fluid"] < 1e-12
    assert res.compaction_max < 0.02


@pytest.mark.slow
def test_sweep_monaghan_n8(build_dir):
    sw = EV.sweep(RunParams(kernel="monaghan", c0=1.0, N=8), build_dir=build_dir)
    rows = {c.label: c for c in sw.cases}
    assert list(rows) == ["0.5 x tool", "1 x tool", "2 x tool", "10 U"]
    assert sw.paper.N == 8 and sw.paper.laplacian == "morris" and sw.paper.alpha == 0.1
    for c in rows.values():
        assert c.within_eps0 == (c.result.eps_max <= sw.eps0)
        assert c.result.u_err_l2 < 0.07 and abs(c.result.flow_rate_drift) < 0.01
    assert rows["10 U"].result.eps_max == min(c.result.eps_max for c in rows.values())
    assert rows["10 U"].result.steps == max(c.result.steps for c in rows.values())
    assert rows["10 U"].result.flow_rate_ratio < 1.0 < rows["1 x tool"].result.flow_rate_ratio


@pytest.mark.slow
def test_wcsph_low_c0_flow_rate_near_1(build_dir):
    res = E.run(RunParams(kernel="monaghan", c0=0.5, N=8, scheme="wcsph"), build_dir=build_dir)
    assert res.stable and abs(res.flow_rate_ratio - 1.0) < 0.05
    assert res.details["wall_max_displacement"] == 0.0
    assert res.details["density_check"]["end"]["eos_rel"] < 1e-12


@pytest.mark.slow
def test_morris_tool_c0_profile(build_dir):
    base = RunParams(kernel="morris", c0=1.0, N=8)
    tool = EV.paper_solution(base)
    case = EV.verify_case(base.replace(c0=tool.c0), tool, build_dir=build_dir)
    res = case.result
    assert case.c0 == pytest.approx(tool.c0, rel=1e-15)
    assert res.stable and not res.truncated
    # the wide kernel (3 h) puts the fitted no-slip line ~0.1 row beyond B at N = 8
    assert abs(res.details["profile_fit"]["B_eff"] / SQRT3_2 - 8.0) < 0.15
    assert res.u_err_l2 < 0.05
    assert res.details["density_check"]["end"]["fluid"] < 1e-12
