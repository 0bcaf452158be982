"""The engine layer without PySPH: geometry, the window measurement, the run plan and the
results file (schema, round trip, the conversion of a format-1 file, loader errors)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from c0tool.engine import geometry as G
from c0tool.engine import results as ER
from c0tool.report.results import save_results
from c0tool.engine.kernelmap import KERNELS, kernel_w
from c0tool.engine.measure import WindowMeasure
from c0tool.engine.pysph_run import physics, settle_time
from c0tool.engine.spec import RunParams, RunResult
from c0tool.core.errors import InputError
from c0tool.core.lattice import SQRT3_2, interior_layers
from c0tool.core.timestep import time_step

ROOT = Path(__file__).resolve().parent.parent
V1 = Path(__file__).resolve().parent / "data" / "verify_v1_sample.json"


# ------------------------------------------------------------------ geometry
@pytest.mark.parametrize("name", sorted(KERNELS))
@pytest.mark.parametrize("k", [1.0, 1.3])
def test_geometry(name, k):
    R = KERNELS[name]["R"]
    d, rho0, N, U = 0.5, 2.0, 5, 1.5
    pt = G.build_particles(N, k, d, rho0, U, R)
    dy = SQRT3_2 * d
    assert pt.m == pytest.approx(SQRT3_2 * d * d * rho0, rel=1e-15)
    assert pt.B == pytest.approx(N * dy)
    assert pt.H == pytest.approx(R * k * d)
    assert pt.ncols == math.ceil(2 * pt.H / d - 1e-9) + 1 == G.min_columns(pt.H, d)
    assert pt.L == pytest.approx(pt.ncols * d)
    assert set(np.unique(pt.row_fluid)) == set(range(-N + 1, N))
    assert set(np.unique(np.abs(pt.row_wall))) == set(range(N, N + pt.n_wall))
    np.testing.assert_allclose(pt.y_fluid, pt.row_fluid * dy)
    j = np.round(pt.x_fluid / d - (pt.row_fluid % 2) / 2)
    np.testing.assert_allclose(pt.x_fluid, (j + (pt.row_fluid % 2) / 2) * d, atol=1e-12)
    assert np.all(np.abs(pt.row_wall) >= N) and pt.first_wall == N
    assert pt.n_reach * dy > pt.H
    assert (np.abs(pt.row_wall).max() - N + 1) == pt.n_wall == 2 * pt.n_reach
    np.testing.assert_allclose(pt.u_fluid, U * (1 - (pt.y_fluid / pt.B) ** 2))
    li = pt.interior_rows
    assert (N + 1 - li) * dy > pt.H >= (N - li) * dy
    assert li == max(interior_layers(N, R * k))
    old = G.build_particles(N, k, d, rho0, U, R, wall_at_B=False)
    assert set(np.unique(old.row_fluid)) == set(range(-N, N + 1)) and old.first_wall == N + 1


def test_jitter_is_bounded_seeded_and_only_in_the_fluid():
    a = G.build_particles(6, 1.0, 1.0, 1.0, 1.0, 2.0, ncols=8)
    b = G.build_particles(6, 1.0, 1.0, 1.0, 1.0, 2.0, ncols=8, jitter=0.03, seed=4)
    c = G.build_particles(6, 1.0, 1.0, 1.0, 1.0, 2.0, ncols=8, jitter=0.03, seed=4)
    e = G.build_particles(6, 1.0, 1.0, 1.0, 1.0, 2.0, ncols=8, jitter=0.03, seed=5)
    np.testing.assert_array_equal(b.x_fluid, c.x_fluid)  # fixed seed: the same start
    assert not np.array_equal(b.x_fluid, e.x_fluid)
    dx = (b.x_fluid - a.x_fluid + 0.5 * a.L) % a.L - 0.5 * a.L
    dy = b.y_fluid - a.y_fluid
    assert 0.02 < np.max(np.abs(dx)) <= 0.03 and 0.02 < np.max(np.abs(dy)) <= 0.03
    np.testing.assert_array_equal(a.x_wall, b.x_wall)
    np.testing.assert_array_equal(a.row_fluid, b.row_fluid)
    with pytest.raises(InputError, match="^jitter must"):
        G.build_particles(6, 1.0, 1.0, 1.0, 1.0, 2.0, jitter=0.6)


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_periodic_images_reproduce_infinite_lattice(name):
    R = KERNELS[name]["R"]
    pt = G.build_particles(6, 1.0, 1.0, 1.0, 1.0, R)
    xs = np.concatenate([pt.x_fluid, pt.x_wall])
    ys = np.concatenate([pt.y_fluid, pt.y_wall])
    rows = np.concatenate([pt.row_fluid, pt.row_wall])
    rng = np.random.default_rng(1)
    shift = dict((int(l), rng.uniform(-3, 3)) for l in np.unique(rows))
    for shifted in (False, True):
        s = np.array([shift[int(l)] for l in rows]) if shifted else np.zeros(rows.size)
        xb = (xs + s) % pt.L
        reps = np.arange(-9, 10) * pt.L
        xe = (xb[:, None] + reps[None, :]).ravel()
        ye = np.repeat(ys, reps.size)
        xt, yt = xb[: pt.x_fluid.size], ys[: pt.x_fluid.size]
        periodic = G.summation_density(xt, yt, xb, ys, pt.m, name, pt.h, pt.L)
        r = np.hypot(xt[:, None] - xe[None, :], yt[:, None] - ye[None, :])
        explicit = pt.m * kernel_w(name, r, pt.h).sum(axis=1)
        np.testing.assert_allclose(periodic, explicit, rtol=0, atol=1e-13)
        if not shifted:
            np.testing.assert_allclose(periodic, G.lattice_density(name), rtol=0, atol=1e-13)


def test_default_width_rule():
    from c0tool.engine.pysph_run import columns

    p = RunParams(kernel="monaghan", c0=1.0)
    assert columns(p) == 5  # Re = 10, ideal lattice: the narrowest width
    assert columns(p.replace(re=100.0)) == 10 and columns(p.replace(jitter=0.02)) == 10
    assert columns(p.replace(kernel="morris", re=100.0)) == 14
    assert columns(p.replace(re=100.0, ncols=7)) == 7
    assert columns(p.replace(re=None, nu=16 * SQRT3_2 / 100)) == 10  # Re from nu


def test_lattice_density_table1_and_mass_choice():
    # Table 1, eps(0) for k = 1: Monaghan -0.004120, Morris -0.000131
    assert G.lattice_density("monaghan") - 1 == pytest.approx(-0.004120, abs=5e-7)
    assert G.lattice_density("morris") - 1 == pytest.approx(-0.000131, abs=5e-7)
    for name in KERNELS:
        m = G.particle_mass(name, 1.0, "lattice")
        assert m * G.lattice_density(name) / SQRT3_2 == pytest.approx(1.0, abs=1e-15)
        assert G.particle_mass(name, 1.0, "rho0") == SQRT3_2
    with pytest.raises(InputError, match="^mass must"):
        G.particle_mass("monaghan", 1.0, "volume")


def test_continuity_rate_of_a_rigid_motion_is_zero_and_of_a_compression_is_positive():
    pt = G.build_particles(6, 1.0, 1.0, 1.0, 1.0, 2.0, ncols=6)
    xs, ys = np.concatenate([pt.x_fluid, pt.x_wall]), np.concatenate([pt.y_fluid, pt.y_wall])
    u = np.full(xs.size, 0.7)
    v = np.zeros(xs.size)
    rate = G.continuity_rate(pt.x_fluid, pt.y_fluid, u[: pt.x_fluid.size], v[: pt.x_fluid.size],
                             xs, ys, u, v, pt.m, "monaghan", pt.h, pt.L)
    assert np.max(np.abs(rate)) < 1e-14
    v = -0.01 * ys  # converging in y: density grows at the centre, drho/dt = rho * 0.01
    rate = G.continuity_rate([0.0], [0.0], [0.0], [0.0], xs, ys, np.zeros(xs.size), v, pt.m,
                             "monaghan", pt.h, pt.L)
    assert rate[0] == pytest.approx(0.01 * G.lattice_density("monaghan"), rel=0.05)


def test_lattice_viscous_factor():
    from scipy.integrate import quad

    from c0tool.core.kernels import get_kernel

    for name, k in (("morris", 3.0), ("monaghan", 3.0)):
        K, R = get_kernel(name), KERNELS[name]["R"]
        h = k
        cont, _ = quad(lambda r: -np.pi * K.dW(r, h) * r**4 / (r * r + 0.01 * h * h), 0, R * h)
        assert G.lattice_viscous_factor(name, k) == pytest.approx(cont, rel=2e-3)
        assert 0.98 < cont < 1.0
    assert G.lattice_viscous_factor("wendland-c2") < 0.93
    assert G.lattice_viscous_factor("monaghan") > 0.99


def test_wendland_c2_normalised():
    r = np.linspace(0.0, 2.0, 200001)
    w = kernel_w("wendland-c2", r, 1.0)
    assert abs(np.trapezoid(2 * np.pi * r * w, r) - 1.0) < 1e-8


# ------------------------------------------------------------------ measurement and plan
def test_window_measure_by_period_and_rest_reference():
    interior = np.array([True, True, False])
    m = WindowMeasure(interior, rho0=1.0, eps_lattice=-0.004, t_settle=10.0, T=5.0, n_periods=2,
                      B=1.0, U=1.0)
    y = np.array([0.0, 0.5, 0.9])
    u = 1 - y**2
    for t, e in ((10.0, 0.001), (12.0, 0.003), (15.5, 0.002), (20.0, 0.0025)):
        assert m.add(t, np.array([1 + e, 1 - e, 1.5]), u, y)  # the wall-near particle is not interior
    s = m.summary()
    assert s["eps_max"] == pytest.approx(0.003) and s["compaction_max"] == pytest.approx(0.003)
    assert s["eps_max_by_period"] == pytest.approx((0.003, 0.0025))
    assert s["eps_max_rest"] == pytest.approx(1.003 / 0.996 - 1)
    assert s["eps_mean"] == pytest.approx(0.0) and s["u_err_l2"] == pytest.approx(0.0, abs=1e-15)
    assert s["flow_rate_ratio"] == pytest.approx(1.0) and s["details"]["t_eps_max"] == 12.0
    assert not m.add(21.0, np.array([np.nan, 1, 1]), u, y)


def test_plan_uses_the_core_rules():
    from c0tool.core.solve import driving_force

    p = RunParams(kernel="monaghan", c0=0.5, N=16, re=10.0)
    ph = physics(p)
    B = 16 * SQRT3_2
    assert ph.T == 256.0 and ph.B == pytest.approx(B)
    assert ph.nu == pytest.approx(B / 10) and ph.p == pytest.approx(driving_force(1.0, 16, 1.0, None, B / 10)[0])
    ts = time_step(0.5, 1.0, 1.0, ph.nu)
    assert ph.step == ts and ph.dt <= ts.dt and ph.n_steps * ph.dt == pytest.approx(ph.t_end)
    assert ph.t_settle == settle_time(256.0, B, 0.5, ph.tau_visc) == max(25.6, 2 * B / 0.5, 3 * ph.tau_visc)
    assert ph.t_end == pytest.approx(ph.t_settle + 256.0)
    assert physics(p, restart=True).t_settle == max(25.6, 2 * B / 0.5)
    assert physics(p.replace(window_periods=3.0)).n_periods == 3
    assert physics(p.replace(dt_scale=0.5)).n_steps >= 2 * ph.n_steps - 1


def test_a_run_whose_neighbour_search_gives_up_is_unstable_and_other_errors_are_ours():
    # PySPH's continuity density can fly apart without reaching NaN; its neighbour search
    # then raises (../notes: 2 % jitter, wcsph, c0 = U). The study died on it once (wendland-c2
    # N10 Re100 wcsph): the run fails every tolerance, and the search goes on.
    from c0tool.engine.pysph_run import _loop, diverged

    ph = physics(RunParams(kernel="monaghan", c0=1.0, N=10, re=100.0))
    interior = np.array([True, True])

    class Blows:
        def __init__(self, exc, at):
            self.exc, self.at, self.n = exc, at, 0

        def step(self, t, dt):
            self.n += 1
            if self.n == self.at:
                raise self.exc

    def meas():
        return WindowMeasure(interior, rho0=1.0, eps_lattice=0.0, t_settle=ph.t_settle, T=ph.T,
                             n_periods=ph.n_periods, B=ph.B, U=1.0)

    class Fluid:  # PySPH's ParticleArray.get, for two particles; ``bad`` from step ``at`` on
        def __init__(self, integrator=None, at=None, bad=None):
            self.integrator, self.at, self.bad = integrator, at, bad

        def get(self, *props, only_real_particles=True):
            vals = {"x": [0.0, 1.0], "y": [0.5, -0.5], "u": [1.0, 1.0], "v": [0.0, 0.0]}
            if self.at is not None and self.integrator.n >= self.at:
                vals.update(self.bad)
            return [np.array(vals[p]) for p in props]

    nnps = RuntimeError("ERROR: LinkedListNNPS requires too many cells (1447837704).")
    assert diverged(nnps) and not diverged(RuntimeError("something else")) and not diverged(ValueError("too many cells"))
    assert _loop(Blows(nnps, 3), Fluid(), meas(), ph, ph.n_steps, y_max=2.0) == (False, 3, None)
    with pytest.raises(RuntimeError, match="something else"):
        _loop(Blows(RuntimeError("something else"), 3), Fluid(), meas(), ph, ph.n_steps, y_max=2.0)
    # particles that leave the channel, or whose state is not finite, end the run before the next
    # neighbour search (which can segfault on them: a worker and the study died of it once)
    for bad in ({"y": [0.5, -2.5]}, {"x": [np.inf, 0.0]}, {"v": [0.0, np.nan]}):
        steady = Blows(nnps, 10**9)
        assert _loop(steady, Fluid(steady, 4, bad), meas(), ph, ph.n_steps, y_max=2.0) == (False, 4, None)


def test_run_checks_inputs_before_pysph(monkeypatch):
    import sys

    from c0tool.engine import pysph_run

    monkeypatch.setitem(sys.modules, "pysph", None)
    for bad, msg in ((dict(kernel="wendland-c4"), "kernel"), (dict(c0=-1.0), "c0"),
                     (dict(scheme="sph"), "scheme"), (dict(mass="x"), "mass")):
        with pytest.raises(InputError, match=f"^{msg} ") as info:
            pysph_run.run(RunParams(**{"kernel": "monaghan", "c0": 1.0, **bad}))
        assert info.value.worded(lambda q: "--" + q).startswith(f"--{msg} ")  # the CLI's wording
    with pytest.raises(pysph_run.EngineUnavailable, match=r"pip install '\.\[verify\]'"):
        pysph_run.run(RunParams(kernel="monaghan", c0=1.0))


# ------------------------------------------------------------------ results file
def _v1():
    return json.loads(V1.read_text())


def test_upgrade_v1_keeps_every_number():
    v1 = _v1()
    v2 = ER.validate(ER.upgrade_v1(v1), "upgraded")
    assert v2["format"] == ER.RESULTS_FORMAT and v2["command"] == v1["command"]
    for sw1, sw2 in zip(v1["sweeps"], v2["sweeps"]):
        assert sw2["tool"] == sw1["tool"] and sw2["eps0"] == sw1["eps0"]
        # the table derived from the runs is the stored format-1 table, every column
        for r1, r2 in zip(sw1["rows"], ER.table_rows(sw2)):
            for key, val in r1.items():
                assert r2[key] == (pytest.approx(val, rel=1e-15) if isinstance(val, float) else val), key
        assert ER.paper_run_outcome(sw2) == (sw1["verdict"], sw1["within_eps0"])
        for c, r in zip(sw1["cases"], sw2["runs"]):
            run = c["run"]
            # the window is each run's own (format 1's sweep-level one was the first case's)
            assert [r["window"]["t_settle"], r["window"]["t_end"]] == run["params"]["window"]
            for key, val in run["params"].items():
                if key == "classes":
                    kern = val.pop("kernel")
                    assert val == v2["engine"]["equations"]["summation"]
                    assert kern.endswith(v2["engine"]["kernels"][sw1["kernel"]]["pysph_class"])
                elif key not in ("window", "t_settle", "t_end"):
                    assert (r[key] if key in r else sw2["problem"][key]) == val, key
            for key in ("eps_max", "eps_min", "eps_mean", "compaction_max", "compaction_mean", "u_err_l2",
                        "u_err_max", "flow_rate_ratio", "flow_rate_drift", "run_time_s", "compile_time_s",
                        "wall_time_s", "eps_lattice"):
                assert r["measured"][key] == run[key], key
            for key in ("t_compaction_max", "u_err_l2_interior", "u_err_max_interior", "profile_fit",
                        "u_err_l2_end", "u_err_max_end", "v_max_end", "au_initial_interior", "n_samples",
                        "t_final"):
                assert r["diagnostics"][key] == run[key], key
            assert r["diagnostics"]["eps_initial"] == [run["eps_initial_min"], run["eps_initial_max"]]
            dc = r["checks"]["density_check"]
            assert (dc["start"]["fluid"], dc["end"]["wall"]) == (run["density_check"]["fluid_start"],
                                                                 run["density_check"]["wall_end"])
            assert r["checks"]["mass"] == run["mass"]
            assert (r["stable"], r["truncated"], r["steps"]) == (run["stable"], run["truncated"], run["steps"])
            assert r["measured"]["eps_max_by_period"] == [run["eps_max"]]
    assert v2["upgraded_from"]["definitions"] == v1["sweeps"][0]["cases"][0]["definitions"]


@pytest.mark.slow  # about 1 s: the default suite stays under a minute; CI runs it with -m slow
def test_committed_results_are_format_2_and_round_trip(tmp_path):
    path = ROOT / "reports" / "verify" / "verify.json"
    doc = ER.load_results(path)
    assert doc["format"] == "c0tool-verify/2"
    assert len(path.read_text().splitlines()) < 2000  # format 1 was 2,915 lines
    assert doc["command"].startswith("c0tool verify --sweep")
    out = tmp_path / "copy"
    save_results(doc, out)
    assert json.loads((out / "verify.json").read_text()) == doc
    assert (out / "verify_sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # per sweep the window differs between runs: it is per run
    for sw in doc["sweeps"]:
        assert len({r["window"]["t_settle"] for r in sw["runs"]}) > 1


def test_load_results_errors_name_the_file(tmp_path):
    assert ER.load_results(tmp_path / "none.json") is None
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match=f"{bad}: not valid JSON"):
        ER.load_results(bad)
    bad.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(InputError, match="not a c0tool verify results file"):
        ER.load_results(bad)
    bad.write_text(json.dumps(_v1()))
    with pytest.raises(InputError, match="upgrade_v1"):
        ER.load_results(bad)
    doc = ER.upgrade_v1(_v1())
    del doc["sweeps"][0]["runs"][1]["window"]
    bad.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=f"{bad}: run 1 of sweep 0 lacks"):
        ER.load_results(bad)
    with pytest.raises(InputError, match="format-1"):
        ER.upgrade_v1({"format": "c0tool-verify/2"})


def test_run_record_of_a_result():
    """A RunResult becomes a run record with its window, checks and measurements, JSON-able."""
    from c0tool.engine.verify import VerifyCase

    prm = RunParams(kernel="monaghan", c0=0.2, window_periods=2.0)
    res = RunResult(params=prm, stable=True, truncated=False, eps_max=0.01, eps_max_rest=0.014,
                    eps_min=-0.01, eps_mean=0.0, compaction_max=0.012, compaction_mean=0.004,
                    eps_lattice=-0.0041, eps_max_by_period=(0.008, 0.01), u_err_l2=0.02, dt=0.09,
                    dt_limit="viscous", steps=100, t_settle=5.0, t_end=517.0,
                    details={"density_check": {"start": {"fluid": 0.0}}, "mass": {}, "nu": 1.0,
                             "profile_fit": {"B_eff": 1.0}})
    case = VerifyCase(label="x", c0_source="given --c0", result=res, eps0=0.02, c0_over_paper=None,
                      within_eps0=True, verdict="ok")
    rec = ER.run_record(case)
    json.dumps(rec, allow_nan=False)
    assert rec["window"] == {"t_settle": 5.0, "t_end": 517.0, "periods": 2.0}
    assert rec["measured"]["eps_max_by_period"] == [0.008, 0.01] and rec["dt_limit"] == "viscous"
    assert "density_check" in rec["checks"] and "nu" not in rec["diagnostics"]
    assert rec["measured"]["u_err_max"] is None  # NaN -> null


@pytest.mark.parametrize("name", ["geometry", "kernelmap", "measure", "pysph_run", "verify", "results"])
def test_engine_docstring_examples(name):
    import doctest
    import importlib

    module = importlib.import_module(f"c0tool.engine.{name}")
    assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0


def test_verify_sweep_figure_reads_the_runs_and_has_one_legend_for_all_panels():
    """Issue 12: lines ordered by c0 (no zig-zag), one legend outside every panel, every
    kernel's eps0 named, no per-point labels piled on each other."""
    from matplotlib.transforms import Bbox

    from c0tool.report.plots import pyplot, verify_sweep_figure

    doc = ER.load_results(ROOT / "reports" / "verify" / "verify.json")
    fig = verify_sweep_figure(doc)
    try:
        axes = fig.axes
        assert len(axes) == 4 and all(ax.get_xscale() == "log" for ax in axes)
        for ax in axes:
            assert not ax.texts  # no annotations to pile up
            lines = [l for l in ax.get_lines() if len(l.get_xdata()) > 1 and l.get_linestyle() == "-"]
            assert len(lines) == len(doc["sweeps"])
            for l in lines:
                assert np.all(np.diff(l.get_xdata()) > 0)
        (legend,) = fig.legends
        labels = [t.get_text() for t in legend.get_texts()]
        for sw in doc["sweeps"]:
            assert sw["kernel"] in labels and any(t.startswith(f"eps0 ({sw['kernel']})") for t in labels)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        box = legend.get_window_extent(renderer)
        for ax in axes:  # the legend covers no panel
            assert not Bbox.intersection(box, ax.get_window_extent(renderer))
    finally:
        pyplot().close(fig)


def test_verify_uses_the_one_pass_rule_an_unfinished_run_meets_nothing():
    """verify's verdict is RunResult.passes: a run cut at its step cap or unstable does not
    meet eps0 even when what it measured before stopping was small (issue 16)."""
    import dataclasses

    from c0tool.engine.verify import judge as verdict

    prm = RunParams(kernel="monaghan", c0=0.2)
    done = RunResult(params=prm, stable=True, truncated=False, eps_max=0.005, eps_max_rest=0.006,
                     eps_min=-0.01, eps_mean=0.0, compaction_max=0.006, compaction_mean=0.002,
                     eps_lattice=-0.0041, eps_max_by_period=(0.005,), u_err_l2=0.02, dt=0.09,
                     dt_limit="viscous", steps=100, t_settle=5.0, t_end=517.0)
    assert verdict(done, 0.01, "c0 = 0.2 U")[0] is True and done.passes(0.01)
    capped = dataclasses.replace(done, truncated=True)
    within, text = verdict(capped, 0.01, "c0 = 0.2 U")
    assert within is False and "step cap" in text and within == capped.passes(0.01)
    unstable = dataclasses.replace(done, stable=False)
    assert verdict(unstable, 0.01, "c0 = 0.2 U") == (False, "with c0 = 0.2 U the run became unstable: it does not "
                                                           "meet eps0 = 0.01")


def test_the_window_records_the_99th_percentile_of_each_particles_max():
    """eps_p99: each interior particle's own max of rho/rho0 - 1 over the window, 99th
    percentile over the particles; one particle far above the rest moves the max, not it."""
    rng = np.random.default_rng(3)
    n = 300
    interior = np.ones(n, bool)
    m = WindowMeasure(interior, rho0=1.0, eps_lattice=0.0, t_settle=0.0, T=1.0, n_periods=1, B=1.0, U=1.0)
    y = np.linspace(-0.9, 0.9, n)
    u = 1 - y**2
    samples = [1.0 + 0.001 * rng.standard_normal(n) for _ in range(20)]
    samples[7][5] = 1.05  # one particle, once, at 5 %
    for t, rho in enumerate(samples):
        assert m.add(0.01 * t, rho, u, y)
    s = m.summary()
    per = np.max(np.array(samples) - 1.0, axis=0)
    assert s["eps_p99"] == pytest.approx(np.percentile(per, 99), rel=1e-12)
    assert s["eps_max"] == pytest.approx(0.05) and s["eps_p99"] < 0.01
