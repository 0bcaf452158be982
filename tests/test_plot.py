"""c0tool plot: files, formats, determinism, and its input errors."""

import hashlib
import json

import pytest


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml")])
def test_figures_are_deterministic_and_written_atomically(tmp_path, suffix, magic):
    from c0tool.report import plots
    from c0tool.core.kernels import get_kernel

    K = get_kernel("morris")
    a, b = tmp_path / f"a{suffix}", tmp_path / f"b{suffix}"
    for f in (a, b):
        plots.save(plots.eps_figure(K, [0, 17], 20), f)
    assert a.read_bytes()[:5].startswith(magic)
    assert _digest(a) == _digest(b)
    assert sorted(p.name for p in tmp_path.iterdir()) == [a.name, b.name]  # no temp files left


def test_a_failed_save_leaves_no_file(tmp_path):
    from c0tool.report import plots
    from c0tool.core.kernels import get_kernel

    fig = plots.eps_figure(get_kernel("monaghan"), [0], 20)
    fig.savefig = lambda *a, **k: (_ for _ in ()).throw(RuntimeError("disk full"))
    with pytest.raises(RuntimeError):
        plots.save(fig, tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []


def test_eps_plot_command(run_cli, tmp_path):
    code, out, err = run_cli("plot", "--kernel", "morris", "-o", str(tmp_path / "e.png"))
    assert code == 0, err
    assert out.strip() == str(tmp_path / "e.png") and err == ""


def test_pressure_and_kappa_plots_with_json(run_cli, tmp_path):
    code, out, err = run_cli("--json", "plot", "--kind", "pressure", "--kernel", "monaghan", "--layer", "3",
                             "--layer", "10", "-o", str(tmp_path / "p.png"))
    assert code == 0, err
    assert json.loads(out) == {"kind": "pressure", "file": str(tmp_path / "p.png"), "layers": 20,
                               "kernel": "monaghan", "layers_drawn": [3, 10]}
    code, out, err = run_cli("plot", "--kind", "kappa-alpha", "--kernel", "morris", "--json",
                             "-o", str(tmp_path / "k.svg"))
    assert code == 0, err
    assert json.loads(out)["kernels"] == ["morris"] and (tmp_path / "k.svg").stat().st_size > 1000


def test_plot_of_a_user_kernel(run_cli, tmp_path):
    code, out, err = run_cli("-q", "plot", "--kernel-expr", "(1-q)**4*(1+4*q)", "--support", "1",
                             "-o", str(tmp_path / "u.png"))
    assert code == 0 and out == "" and err == ""
    assert (tmp_path / "u.png").stat().st_size > 1000


@pytest.mark.parametrize("args, option", [
    (["--kernel", "morris", "-o", "{tmp}/x.jpg"], "-o"),
    (["--kernel", "morris", "-o", "{tmp}/missing/x.png"], "-o"),
    (["--kernel", "morris", "-o", "{tmp}"], "-o"),
    (["--kernel", "morris", "--kernel", "monaghan", "-o", "{tmp}/x.png"], "--kernel"),
    (["--kind", "bogus", "-o", "{tmp}/x.png"], "--kind"),
    (["--kernel", "nosuch", "-o", "{tmp}/x.png"], "nosuch"),
    (["--kernel", "morris", "--layer", "99", "-o", "{tmp}/x.png"], "--layer"),
    (["--kind", "kappa-eps0", "--layer", "3", "-o", "{tmp}/x.png"], "--layer"),
    (["--kernel", "morris", "--k", "nan", "-o", "{tmp}/x.png"], "--k"),
    (["--kernel", "morris"], "-o"),
])
def test_plot_input_errors_are_one_line_exit_2(run_cli, tmp_path, args, option):
    code, out, err = run_cli("plot", *[a.format(tmp=tmp_path) for a in args])
    assert code == 2, (out, err)
    assert len(err.strip().splitlines()) == 1 and option in err and "Traceback" not in err
    assert not list(tmp_path.glob("*.png"))


def test_quiet_solve_prints_only_c0_and_global_json_matches_local(run_cli):
    code, out, err = run_cli("--quiet", "solve", "--kernel", "morris", "--eps", "0.01")
    assert code == 0 and err == ""
    c0 = float(out)
    code, out_g, _ = run_cli("--json", "solve", "--kernel", "morris", "--eps", "0.01")
    code2, out_l, _ = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--json")
    assert code == code2 == 0 and json.loads(out_g) == json.loads(out_l)
    assert json.loads(out_g)["recommendation"]["c0"] == pytest.approx(c0, rel=1e-5)  # -q: the recommended c0
    paper = float(run_cli("--quiet", "solve", "--kernel", "morris", "--eps", "0.01", "--c0", "paper")[1])
    assert json.loads(out_g)["c0"] == pytest.approx(paper, rel=1e-5)


def test_no_progress_bar_or_control_codes_when_piped(run_cli, tmp_path):
    code, out, err = run_cli("plot", "--kind", "kappa-alpha", "--kernel", "wendland-c2", "-o", str(tmp_path / "k.png"))
    assert code == 0 and err == "" and "\x1b" not in out


def _on_a_terminal(*args):
    """Run the CLI with stdout and stderr on a pseudo-terminal; returns (code, output)."""
    import os
    import subprocess
    import sys

    master, slave = os.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "c0tool", *args], stdout=slave, stderr=slave, close_fds=True)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 1 << 16)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return proc.wait(timeout=120), b"".join(chunks).decode("utf-8", "replace")


@pytest.mark.slow
def test_progress_bar_on_a_terminal_only_without_quiet(tmp_path):
    code, shown = _on_a_terminal("report", "-o", str(tmp_path / "a"))
    assert code == 0 and "report" in shown and "/6" in shown  # the bar counts the REPORT_STEPS
    code, quiet = _on_a_terminal("--quiet", "report", "-o", str(tmp_path / "b"))
    assert code == 0 and quiet.strip() == ""
