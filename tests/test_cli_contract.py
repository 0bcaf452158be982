"""The command line's contract (issues 10, 12, 13): exit codes, choices, the real time step,
the criteria side by side, warnings, output paths and the global options."""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import numpy as np
import pytest

from c0tool import cli
from c0tool.core import solve as solve_mod
from c0tool.report import render
from c0tool.study.calibration import committed_case as engine_verdict


def _one_error_line(code, out, err, exit_code=2):
    assert code == exit_code, (code, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and out == "", err
    return lines[0]


# -- exit codes ------------------------------------------------------------------------------------

def test_an_internal_valueerror_is_exit_1_not_bad_input(run_cli, monkeypatch):
    """A bug that raises ValueError (here numpy's broadcast error) is the tool's fault."""
    real = solve_mod.solve_c0

    def broken(coef):
        np.zeros(3) + np.zeros(4)  # ValueError: operands could not be broadcast together
        return real(coef)

    monkeypatch.setattr(solve_mod, "solve_c0", broken)
    line = _one_error_line(*run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--json"), exit_code=1)
    assert line.startswith("c0tool: internal error: ValueError:") and "broadcast" in line


def test_any_other_exception_is_exit_1_one_line(run_cli, monkeypatch):
    monkeypatch.setattr(solve_mod, "solve_c0", lambda coef: 1 / 0)
    line = _one_error_line(*run_cli("solve", "--kernel", "morris", "--eps", "0.01"), exit_code=1)
    assert line.startswith("c0tool: internal error: ZeroDivisionError")


def test_core_refusals_are_input_errors():
    from c0tool.core.errors import InputError
    from c0tool.core.kernels import KernelError
    from c0tool.core.solve import SolveError

    assert issubclass(KernelError, InputError) and issubclass(SolveError, InputError)
    assert issubclass(InputError, ValueError)  # library callers who catch ValueError keep working


@pytest.mark.parametrize("args, option", [
    (["solve", "--kernel", "morris", "--laplacian", "bogus"], "--laplacian"),
    (["table", "--laplacian", "x"], "--laplacian"),
    (["plot", "--kind", "bogus", "-o", "x.png"], "--kind"),
    (["report", "--format", "pdf"], "--format"),
    (["report", "--layers", "5"], "--layers"),
    (["report", "--layers", "201"], "--layers"),
    (["solve", "--kernel", "morris", "--layers", "0"], "--layers"),
    (["solve", "--kernel", "morris", "--alpha", "-1"], "--alpha"),
    (["eps", "--kernel", "morris", "--layer", "-1"], "--layer"),
    (["solve", "--kernel", "morris", "--re", "10", "--nu", "1"], "--re"),
    (["solve", "--kernel", "morris", "--re", "0"], "--re"),
])
def test_choices_and_bounds_are_checked_by_the_parser(run_cli, args, option):
    line = _one_error_line(*run_cli(*args))
    assert line.startswith("c0tool: error:") and option in line


@pytest.mark.parametrize("eps", ["1", "5", "1e308"])
def test_a_tolerance_of_100_percent_or_more_is_refused(run_cli, eps):
    line = _one_error_line(*run_cli("solve", "--kernel", "morris", "--eps", eps))
    assert "--eps" in line and "< 1" in line


# -- time step, criteria, warnings -------------------------------------------------------------------

@pytest.mark.slow  # 1.3-4.1 s: the default suite stays under a minute; CI runs it with -m slow
def test_the_time_step_gain_uses_the_viscous_limit_too(run_cli):
    """Issue 12: with nu = 10 both c0 and 10 U are capped by 0.125 h^2/nu: the gain is 1x."""
    code, out, err = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--nu", "10", "--json")
    assert code == 0, err
    sol = json.loads(out)
    assert sol["dt_limit"] == "viscous" and sol["dt"] == pytest.approx(0.125 / 10)
    assert sol["dt_ratio_vs_10U"] == pytest.approx(1.0)
    code, out, err = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--nu", "10")
    text = " ".join(out.split())  # rich wraps lines at the terminal width
    assert "viscous limit binds" in text and "1 x the step of c0 = 10 U" in text


def test_solve_json_has_the_criteria_and_warnings(run_cli):
    code, out, err = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--json")
    assert code == 0, err
    sol = json.loads(out)
    assert set(sol["criteria"]) == {"paper", "rule_10U", "morris1997"}
    for c in sol["criteria"].values():
        assert {"c0", "c0_over_U", "dt", "dt_limit", "steps_vs_10U"} <= set(c)
        assert c["dt_limit"] in ("cfl", "viscous")
    paper, r10, m97 = (sol["criteria"][k] for k in ("paper", "rule_10U", "morris1997"))
    assert paper["c0"] == sol["c0"]
    assert r10["c0"] == pytest.approx(10.0) and r10["steps_vs_10U"] == 1.0
    # Morris 1997: sqrt(max(U^2, nu U / B, p B) / eps0), L = B, F = p
    B = sol["layers"] * np.sqrt(3) / 2 * sol["d"]
    assert m97["c0"] == pytest.approx(np.sqrt(max(1.0, sol["nu"] / B, sol["p"] * B) / 0.01))
    # steps relative to the 10 U rule, with the real step of each
    assert paper["steps_vs_10U"] == pytest.approx(r10["dt"] / paper["dt"])
    assert isinstance(sol["warnings"], list) and any("supersonic" in w for w in sol["warnings"])
    assert "summary" in sol and "SpeedSound" in sol["units"]
    # the committed study has morris at N = 16, Re = 10 only: this scene gets the nearest, marked so
    if sol["engine"] is not None:
        assert sol["engine"]["exact"] is False and sol["engine"]["case"]["layers"] != sol["layers"]


def test_no_warnings_when_c0_is_above_U_and_eps0_above_the_kinematic_compaction(run_cli):
    code, out, err = run_cli("solve", "--kernel", "morris", "--eps", "0.001", "--p", "10", "--json")
    sol = json.loads(out)
    assert code == 0 and sol["c0"] > sol["U"] and sol["eps0"] > sol["eps_kinematic"]
    assert sol["warnings"] == []


def test_a_tolerance_below_the_lattice_own_compaction_is_warned(run_cli):
    """wendland-c2 at k = 1 compresses 2.96 % moving exactly as the ideal flow: 1 % cannot be met."""
    code, out, err = run_cli("solve", "--kernel", "wendland-c2", "--eps", "0.01", "--json")
    sol = json.loads(out)
    assert code == 0 and sol["eps_kinematic"] == pytest.approx(0.0296, abs=5e-4)
    assert any("kinematic compaction" in w and "no c0 can meet this tolerance on the paper's lattice" in w
               for w in sol["warnings"])
    code, out, err = run_cli("solve", "--kernel", "wendland-c2", "--eps", "0.01")
    out = " ".join(out.split())
    assert "warning: " in out and "no c0 can meet" in out and err == ""


def test_human_solve_output_starts_with_the_summary(run_cli, tmp_path, monkeypatch):
    import c0tool.study.calibration as calibration

    monkeypatch.setattr(calibration, "TUNE_DIR", tmp_path)  # no committed calibration
    code, out, err = run_cli("solve", "--kernel", "morris", "--eps", "0.01")
    assert code == 0 and err == ""
    assert out.startswith("Summary for eps0 = 0.01 (morris, N = 20, Re = 100, alpha = 0.1, k = 1, summation")
    out = " ".join(out.split())
    assert out.startswith("Summary for eps0 = 0.01 (morris, N = 20, Re = 100, alpha = 0.1, k = 1, summation density): "
                          "use c0 = 10 U (10 U rule, not measured")
    for fragment in ("only the engine tells", "c0tool tune --kernel morris --layers 20 --re 100 --eps 0.01",
                     "$C0TOOL_TUNE_DIR", "SpeedSound", "c_f", "PySPH", "supersonic", "steps vs 10 U rule"):
        assert fragment in out, fragment


# -- errors that say what to change ----------------------------------------------------------------

def test_readme_user_kernel_with_support_1_says_to_raise_k(run_cli):
    line = _one_error_line(*run_cli("solve", "--kernel-expr", "(1-q)**4*(1+4*q)", "--support", "1"))
    assert "a larger --k" in line and "inside the support" in line
    code, out, err = run_cli("solve", "--kernel-expr", "(1-q)**4*(1+4*q)", "--support", "1", "--k", "1.5", "--json")
    assert code == 0, err


def test_a_kernel_with_an_infinite_derivative_names_the_option_not_scipy(run_cli):
    line = _one_error_line(*run_cli("solve", "--kernel-expr", "(2-q)**q", "--support", "2"))
    assert line.startswith("c0tool: error: --kernel-expr:") and "derivative" in line
    assert "solver cannot continue" not in line


# -- output paths ----------------------------------------------------------------------------------

def test_report_refuses_an_empty_folder_name(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    line = _one_error_line(*run_cli("report", "-o", ""))
    assert "-o" in line and "empty" in line
    assert list(tmp_path.iterdir()) == []


def test_report_under_a_file_says_it_is_a_file(run_cli, tmp_path):
    (tmp_path / "afile").write_text("x")
    line = _one_error_line(*run_cli("report", "-o", str(tmp_path / "afile" / "sub")))
    assert "is a file" in line


@pytest.mark.slow  # builds a whole report (5 s): run by .ci/run's slow step, keeping the default suite under a minute
def test_a_failed_report_write_leaves_no_folder_behind(run_cli, tmp_path, monkeypatch):
    import c0tool.report.build as report

    def failing(out_dir, *args, **kw):  # the writer has made its folders, then a write fails
        assert Path(out_dir).is_dir()
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(report, "_write", failing)
    target = tmp_path / "new" / "reports"
    line = _one_error_line(*run_cli("report", "-o", str(target)))
    assert "cannot write the report" in line
    assert not (tmp_path / "new").exists()


def test_plot_into_a_file_says_it_is_a_file(run_cli, tmp_path):
    (tmp_path / "afile").write_text("x")
    line = _one_error_line(*run_cli("plot", "--kernel", "morris", "-o", str(tmp_path / "afile" / "x.png")))
    assert "is a file" in line and "does not exist" not in line
    line = _one_error_line(*run_cli("plot", "--kernel", "morris", "-o", ""))
    assert "empty" in line


# -- global options, several values ----------------------------------------------------------------

def test_quiet_and_json_work_before_and_after_the_command(run_cli):
    args = ["solve", "--kernel", "morris", "--eps", "0.01"]
    before = run_cli("-q", *args)
    after = run_cli(*args, "-q")
    # -q prints the recommended c0, the first line's (the nearest committed case of this regime,
    # or the 10 U rule when there is none); --c0 paper the paper's (34)
    rec = json.loads(run_cli(*args, "--json")[1])["recommendation"]
    assert before == after and before[0] == 0 and before[1].strip() == f"{rec['c0']:.6g}"
    assert run_cli(*args, "--quiet")[1] == before[1]
    assert run_cli("-q", *args, "--c0", "paper")[1].strip() == "0.0230685"
    j1, j2 = run_cli("--json", *args), run_cli(*args, "--json")
    assert j1[0] == j2[0] == 0 and json.loads(j1[1]) == json.loads(j2[1])


def test_table_accepts_several_kernels_after_one_option(run_cli):
    code, out, err = run_cli("table", "--kernels", "morris", "monaghan", "--json")
    assert code == 0, err
    assert [r["kernel"] for r in json.loads(out)["table"]] == ["morris", "monaghan"]
    assert run_cli("table", "--kernels", "morris", "--kernels", "monaghan", "--json")[1] == out


def test_option_values_are_never_taken_for_global_flags():
    hoist = cli._hoist_global_options
    assert hoist(["eps", "--kernel-expr", "-q", "--support", "1"]) == ["eps", "--kernel-expr", "-q", "--support", "1"]
    assert hoist(["solve", "--kernel", "morris", "-q"]) == ["-q", "solve", "--kernel", "morris"]
    assert hoist(["plot", "--layer", "0", "10", "-o", "x.png"]) == ["plot", "--layer", "0", "--layer", "10", "-o", "x.png"]
    assert hoist(["--json", "table", "--md"]) == ["--json", "table", "--md"]


# -- one default layer -----------------------------------------------------------------------------

@pytest.mark.parametrize("kernel", ["monaghan", "morris", "wendland-c2"])
def test_eps_solve_and_table_use_the_same_default_layer(run_cli, kernel):
    eps = json.loads(run_cli("eps", "--kernel", kernel, "--json")[1])
    sol = json.loads(run_cli("solve", "--kernel", kernel, "--eps", "0.05", "--json")[1])
    row = json.loads(run_cli("table", "--kernels", kernel, "--json")[1])["table"][0]
    assert eps["layer"] == sol["layer"] == row["layer"]
    assert f"layer n = {eps['layer']}" in row["note"]
    code, out, _ = run_cli("eps", "--kernel", kernel)
    assert f"layer: n = {eps['layer']}, the reference layer" in " ".join(out.split())


def test_table_time_step_uses_the_real_rule(run_cli):
    row = json.loads(run_cli("table", "--kernels", "morris", "--json")[1])["table"][0]
    assert row["dt_limit"] == "cfl" and row["dt_ratio_vs_10U"] == pytest.approx(11 / (1 + row["kappa"]))


# -- rich markup ------------------------------------------------------------------------------------

def test_table_headers_keep_their_brackets(capsys):
    t = render.table("t [s]", ("time [ms]", "[bold]x"))
    render.add_row(t, "[red]1", "2")
    render.console().print(t)
    out = capsys.readouterr().out
    assert "time [ms]" in out and "[bold]x" in out and "[red]1" in out and "t [s]" in out


def test_bench_headers_keep_their_units(monkeypatch, capsys):
    unit = {"kernel": "morris", "k": 1.0, "layer": 5, "N": 20,
            "reference": {"eps_max": 1, "t_max": 0.5, "eps_mean": 0, "digits": 30}, "max": [], "mean": []}
    render.print_bench({"unit": {"morris": 1.0}, "accuracy": [unit],
                        "solve": [dict(kernel="morris", solve_numeric_cold_s=0.077, solve_numeric_warm_s=0.00114,
                                       symbolic_imbalance_s=1, equation_text_s=1, equation_text_cached_s=1)],
                        "sweep": [], "eps_rho": dict(points=1, kernel="morris", layer=5, N=20, ratio_eps_to_kernel=1,
                                                     ratio_direct_to_kernel=1, max_abs_difference_fast_vs_direct=0),
                        "startup": None})
    out = capsys.readouterr().out
    assert "[s]" in out and "[ms]" in out


# -- --help examples survive rendering and run -----------------------------------------------------

HELP_COMMANDS = {"kernels": cli.kernels_cmd, "eps": cli.eps_cmd, "solve": cli.solve_cmd, "table": cli.table_cmd,
                 "plot": cli.plot_cmd, "report": cli.report_cmd}


def _docstring_examples(fn) -> list[str]:
    return [ln.strip() for ln in fn.__doc__.splitlines() if ln.strip().startswith("c0tool ")]


@pytest.mark.parametrize("command", sorted(HELP_COMMANDS))
def test_help_examples_survive_rendering_whole(run_cli, command):
    """Markdown must not eat the ** of "(1-q)**4*(1+4*q)", and no example may wrap at 80 columns."""
    examples = _docstring_examples(HELP_COMMANDS[command])
    assert examples, command
    code, out, err = run_cli(command, "--help", env={"COLUMNS": "80"})
    assert code == 0, err
    for example in examples:
        assert example in out, (example, out)


@pytest.mark.slow  # 1.3-4.1 s: the default suite stays under a minute; CI runs it with -m slow
def test_every_help_example_parses_and_runs(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    seen = 0
    for command, fn in HELP_COMMANDS.items():
        for example in _docstring_examples(fn):
            argv = shlex.split(example)[1:]
            if "report" in argv[:2]:
                argv += ["--help"]  # parses without writing a report (its test is elsewhere)
            code, out, err = run_cli(*argv)
            assert code == 0, (example, err)
            seen += 1
    assert seen >= 8
    assert any('"(1-q)**4*(1+4*q)"' in e for e in _docstring_examples(cli.solve_cmd))
    code, out, err = run_cli("eps", "--help")
    assert '"(1-q)**4*(1+4*q)"' in out  # the option's help keeps its ** too


# -- the engine-verdict hook -------------------------------------------------------------------------

def test_engine_verdict_is_none_without_committed_results(tmp_path):
    assert engine_verdict("morris", 16, 10.0, 0.1, 1.0, 0.01, folder=tmp_path) is None
    assert engine_verdict("morris", 16, 10.0, 0.1, 1.0, 0.01, folder=tmp_path / "missing") is None


def _committed_study(folder, **case):
    """A real tune results file, made by c0tool tune on the fake engine."""
    from c0tool.engine.fake import FakeEngine
    from c0tool.engine.tune import TuneCase, tune

    return tune(TuneCase(kernel="monaghan", eps_tols=(0.01, 0.02), **case), engine=FakeEngine(), out_dir=folder)


def test_engine_verdict_reads_the_tune_results_files(tmp_path):
    _committed_study(tmp_path, N=16, re=100.0)
    (tmp_path / "broken.json").write_text("{not json")
    summary = json.loads(next(tmp_path.glob("monaghan*.json")).read_text())["summary"]
    v = engine_verdict("monaghan", 16, 100.0, 0.1, 1.0, 0.01, folder=tmp_path)
    assert v["exact"] and v["eps_tol"] == 0.01 and v["runs"] == summary["runs_used"]
    assert v["cheapest"] == summary["by_tolerance"][0]["cheapest"] and v["cheapest"] is not None
    assert v["criteria"]["paper"]["feasible"] is summary["by_tolerance"][0]["criteria"]["paper"]["feasible"]
    # one scan serves every committed tolerance
    assert engine_verdict("monaghan", 16, 100.0, 0.1, 1.0, 0.02, folder=tmp_path)["cheapest"] == \
        summary["by_tolerance"][1]["cheapest"]
    # another scene gets the nearest committed case, marked as not exact
    near = engine_verdict("monaghan", 20, 50.0, 0.1, 1.0, 0.012, folder=tmp_path)
    assert not near["exact"] and near["case"]["layers"] == 16 and near["eps_tol"] == 0.01
    # another kernel or alpha has no verdict
    assert engine_verdict("morris", 16, 100.0, 0.1, 1.0, 0.01, folder=tmp_path) is None
    assert engine_verdict("monaghan", 16, 100.0, 0.02, 1.0, 0.01, folder=tmp_path) is None


def test_solve_shows_the_engine_verdict_when_there_is_one(run_cli, tmp_path, monkeypatch):
    import c0tool.study.calibration as calibration

    _committed_study(tmp_path, N=16, re=10.0)
    monkeypatch.setattr(calibration, "TUNE_DIR", tmp_path)
    expected = engine_verdict("monaghan", 16, 10.0, 0.1, 1.0, 0.01, folder=tmp_path)["cheapest"]["c0_over_U"]
    args = ["solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10"]
    sol = json.loads(run_cli(*args, "--json")[1])
    assert sol["engine"]["exact"] and sol["engine"]["cheapest"]["c0_over_U"] == expected
    nu = 16 * float(np.sqrt(3)) / 2 / 10.0  # Re = U B / nu = 10: --re is --nu U B / Re
    same = json.loads(run_cli(*args[:-2], "--nu", repr(nu), "--json")[1])
    assert same["c0"] == pytest.approx(sol["c0"], rel=1e-14) and same["engine"] == sol["engine"]
    out = " ".join(run_cli(*args)[1].split())
    assert out.startswith(f"Summary for eps0 = 0.01 (monaghan, N = 16, Re = 10, alpha = 0.1, k = 1, summation density): use c0 = "
                          f"{expected:.4g} U, measured in this scene")
    assert "Engine verdict, this scene" in out
    # another scene in the same regime (c0x > 0 at N = 24, Re = 10): the rule, not measured, with
    # the case's c0 beside it as another scene's evidence (never the answer), its distance, and
    # the tune command for this one; -q prints the rule's c0
    rec = json.loads(run_cli(*args[:6], "24", *args[7:], "--json")[1])["recommendation"]
    assert rec["basis"] == "rule" and not rec["this_scene"] and rec["c0_over_U"] == 10.0 and rec["eps_max"] is None
    near = rec["nearest"]
    assert near["c0_over_U"] == expected and near["file"] == sol["engine"]["file"]
    assert near["scene_distance"] == pytest.approx(np.log(24 / 16)) and rec["tune_command"].startswith("c0tool tune")
    out = " ".join(run_cli(*args[:6], "24", *args[7:])[1].split())
    assert "use c0 = 10 U (10 U rule, not measured: no committed case of this scene): Mach 0.1" in out
    assert "Another scene's c0, not the answer: the nearest committed case, N = 16, Re = 10 (" in out
    assert f"met 0.01 at {expected:.4g} U (Mach {1 / expected:.3g}" in out
    assert "Engine verdict of another scene" in out
    assert run_cli(*args[:6], "24", *args[7:], "-q")[1].strip() == "10"
    # another regime (Re = 100: c0x < 0 at N = 16): the rule, not measured, never the case's c0
    rec = json.loads(run_cli(*args[:8], "100", "--json")[1])["recommendation"]
    assert rec["basis"] == "rule" and rec["c0_over_U"] == 10.0 and rec["eps_max"] is None
    assert "another time-step regime" in rec["reason"]


# -- library errors name the quantity; the command line names its option (issue 16) ---------------

@pytest.mark.parametrize("args, line", [
    (["solve", "--kernel", "morris", "--eps", "0"], "c0tool: error: --eps must be a relative density change"),
    (["solve", "--kernel", "morris", "--p", "1", "--nu", "1"], "c0tool: error: give one of --re, --p and --nu, not several"),
    (["solve", "--kernel", "morris", "--layers", "2", "--eps", "0.01"], "c0tool: error: no interior layer: N = 2"),
    (["eps", "--kernel", "morris", "--layers", "40", "--layer", "41"], "c0tool: error: --layer must satisfy"),
])
def test_a_library_error_is_worded_with_the_option(args, line, capsys):
    from c0tool.core.solve import SolveError

    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(line) and err.count("\n") == 1, err
    assert "increase --layers or choose --layer n" in err if "interior" in line else True
    with pytest.raises(SolveError, match="^eps0 must"):  # the library itself names the quantity
        from c0tool.core.solve import check_eps0
        check_eps0(0.0)


def test_a_reader_that_stops_reading_is_no_failure():
    """`c0tool solve ... | head -1` exited 1 with nothing on stderr: rich catches the broken pipe
    and exits 1 itself, which a `set -o pipefail` script reads as c0tool's bug (exit 1). A reader
    that closes the pipe is not one: exit 0, nothing on stderr. (The read end is closed before
    c0tool writes, so that its first write meets the closed pipe.)"""
    import os
    import subprocess
    import sys

    r, w = os.pipe()
    os.close(r)
    try:
        proc = subprocess.run([sys.executable, "-m", "c0tool", "solve", "--kernel", "morris", "--eps", "0.01",
                               "--layers", "16", "--re", "10"], stdout=w, stderr=subprocess.PIPE,
                              env=dict(os.environ, COLUMNS="120"), timeout=120)
    finally:
        os.close(w)
    assert proc.returncode == 0 and proc.stderr == b"", proc.stderr


def test_a_results_file_that_is_not_json_is_said_not_skipped_silently(run_cli, tmp_path):
    """A corrupt file in a tune folder of one's own was skipped without a word, and solve then
    answered from the rest (or the 10 U rule): the answer now warns, and the table notes it."""
    import json
    import shutil
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "reports" / "tune" / "morris_summation_N16_re10_a0.1_k1_j0_mrho0.json"
    shutil.copy(src, tmp_path / src.name)
    (tmp_path / "broken.json").write_text('{"format": ')
    args = ("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10", "--json")
    code, out, err = run_cli(*args, env={"C0TOOL_TUNE_DIR": str(tmp_path)})
    assert code == 0, err
    rec = json.loads(out)["recommendation"]
    assert rec["basis"] == "measured"  # the good file still answers
    (w,) = [w for w in rec["warnings"] if "could not be read as JSON" in w]
    assert str(tmp_path / "broken.json") in w
    code, out, err = run_cli("table", "--engine", "--tune-dir", str(tmp_path))
    assert code == 0 and "could not be read as JSON" in err and str(tmp_path / "broken.json") in err
