"""The study ships with the tool (issue 17): a wheel built from the repository, installed in a
fresh virtual environment, answers ``solve`` outside the repository with the committed
engine verdict (package data read with importlib.resources, not reports/tune of a clone).

Slow (a wheel build and a venv, about 20 s). The wheel is installed with ``--no-deps
--no-index`` (the build itself needs setuptools >= 68: this interpreter's, or pip fetches it), and the new environment borrows the test interpreter's
third-party packages through a ``.pth`` file (numpy & co. come from where this test runs;
c0tool itself only from the wheel, which the test checks).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: what the copy of the repository for the build leaves out
IGNORE = shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache",
                                ".hypothesis")


def _isolation() -> list[str]:
    """Build with this interpreter's setuptools when it is recent enough (offline); else pip's
    isolated build, which fetches setuptools from the package index."""
    try:
        import setuptools

        major = int(setuptools.__version__.split(".")[0])
    except (ImportError, ValueError):
        return []
    return ["--no-build-isolation"] if major >= 68 else []


def _run(*cmd, cwd, env=None, timeout=600):
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


@pytest.mark.slow
def test_a_wheel_installed_elsewhere_gets_the_committed_verdict(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=IGNORE)
    _run(sys.executable, "-m", "pip", "wheel", "--no-deps", *_isolation(), "-w", tmp_path / "dist", ".", cwd=src)
    (wheel,) = (tmp_path / "dist").glob("c0tool-*.whl")
    venv = tmp_path / "venv"
    _run(sys.executable, "-m", "venv", venv, cwd=tmp_path)
    py = venv / "bin" / "python"
    _run(py, "-m", "pip", "install", "--no-deps", "--no-index", wheel, cwd=tmp_path)
    site = Path(_run(py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])", cwd=tmp_path).strip())
    # the third-party packages of this interpreter (numpy, sympy, typer, ...), after the wheel's c0tool
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "zz_test_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    away = tmp_path / "elsewhere"  # no repository here or above: only the wheel's data can answer
    away.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "C0TOOL_TUNE_DIR")}
    where = _run(py, "-c", "import c0tool, c0tool.study.calibration as c; print(c0tool.__file__); print(c.TUNE_DIR)",
                 cwd=away, env=env).split()
    assert where[0].startswith(str(site)) and where[1].startswith(str(site)), where
    out = _run(venv / "bin" / "c0tool", "solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re",
               "10", "--json", cwd=away, env=env)
    sol = json.loads(out)
    committed = json.loads((ROOT / "reports" / "tune" / "morris_summation_N16_re10_a0.1_k1_j0_mrho0.json").read_text())
    best = next(v for v in committed["summary"]["by_tolerance"] if v["eps_tol"] == 0.01)["cheapest"]
    assert sol["engine"]["exact"] and sol["engine"]["cheapest"] == best
    assert sol["engine"]["file"] == "reports/tune/morris_summation_N16_re10_a0.1_k1_j0_mrho0.json"
    assert sol["engine"]["source"] == "committed"
    assert sol["recommendation"]["basis"] == "measured" and sol["recommendation"]["c0_over_U"] == best["c0_over_U"]
    # $C0TOOL_TUNE_DIR stays an override: an empty folder has no verdict
    empty = tmp_path / "empty"
    empty.mkdir()
    sol = json.loads(_run(venv / "bin" / "c0tool", "solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16",
                          "--re", "10", "--json", cwd=away, env=dict(env, C0TOOL_TUNE_DIR=str(empty))))
    assert sol["engine"] is None and sol["recommendation"]["basis"] == "rule"
