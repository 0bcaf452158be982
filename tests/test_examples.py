"""Every shell script in examples/ runs as a CI job would run it (issue 12), and every
``c0tool ...`` command line in README.md's code blocks runs as written."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.sh"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


#: scripts of a dozen c0tool processes or more (2 to 3 s each): they run in CI's slow step, so
#: that the default suite stays under a minute; the short one runs in both
MANY_PROCESSES = {"bad_input_exits_2.sh", "check_the_json.sh"}


@pytest.mark.parametrize("script", [pytest.param(p, marks=pytest.mark.slow) if p.name in MANY_PROCESSES else p
                                    for p in EXAMPLES], ids=[p.name for p in EXAMPLES])
def test_example_script_runs(script, tmp_path):
    env = dict(os.environ, C0TOOL=f"{shlex.quote(sys.executable)} -m c0tool", PYTHON=sys.executable,
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run(["sh", str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip(), "an example says what it found"
    assert "Traceback" not in proc.stderr


# -- README ----------------------------------------------------------------------------------------

#: commands of README.md that this test does not run, and why
SKIPPED = {
    "verify": "needs PySPH (the [verify] extra) and minutes per run; tests/test_verify.py covers it",
    "tune": "runs the PySPH engine for minutes; its own tests cover it",
    "report": "about 10 s and writes reports/; the slow test regenerates and compares the committed report",
    "bench": "about 40 s of timing; tests/test_bench.py runs a small bench",
}


#: the documents whose code blocks are run: README's opening and the documentation it links
DOCUMENTS = ("README.md", "docs/cli.md", "docs/engine.md")


def readme_commands() -> list[str]:
    """The ``c0tool ...`` command lines of the code blocks (indented or fenced) of README.md and
    the documentation it links (:data:`DOCUMENTS`): each part of a line joined by ``&&`` or
    ``;`` whose program is c0tool (``.venv/bin/c0tool`` too), and each ``$(c0tool ...)``."""
    text = "\n".join((ROOT / name).read_text(encoding="utf-8") for name in DOCUMENTS)
    lines, fenced = [], False
    for line in text.splitlines():
        if line.strip().startswith("```"):
            fenced = not fenced
        elif fenced or line.startswith("    "):
            lines.append(line.strip())
    out = []
    for line in lines:
        out += re.findall(r"\$\((c0tool [^)]*)\)", line)
        for part in re.split(r"&&|;", line):
            try:
                toks = shlex.split(part)
            except ValueError:
                continue
            if toks and os.path.basename(toks[0]) == "c0tool":
                out.append(shlex.join(["c0tool", *toks[1:]]))
    return out


def test_readme_has_commands():
    cmds = readme_commands()
    assert any(c.startswith("c0tool solve") for c in cmds) and len(cmds) >= 6, cmds
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "c0=$(c0tool -q solve" in readme  # the script example stays on the first screen


def test_every_readme_command_runs(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ran, skipped = [], []
    for cmd in readme_commands():
        argv = shlex.split(cmd)[1:]
        words = [a for a in argv if not a.startswith("-")]
        if words and words[0] in SKIPPED or not words:
            skipped.append(cmd)
            continue
        code, out, err = run_cli(*argv)
        assert code == 0, (cmd, err)
        ran.append(cmd)
    assert len(ran) >= 6, (ran, skipped)


def test_readme_worked_example_is_real_output(run_cli):
    """Every line README pastes under "Worked example" is a line of the real output (at 100 columns)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("## Worked example")
    section = text[start:text.index("\n## ", start)]
    pasted = [ln[4:].rstrip() for ln in section.splitlines() if ln.startswith("    ")]
    assert len(pasted) > 15
    command = ("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10")  # a committed scene
    assert f"`c0tool {' '.join(command)}`" in section
    code, out, err = run_cli(*command, env={"COLUMNS": "100"})
    assert code == 0, err
    real = {ln.rstrip() for ln in out.splitlines()}
    missing = [ln for ln in pasted if ln != "..." and ln not in real and ln.strip() not in {r.strip() for r in real}]
    assert missing == []


def test_the_quiet_numbers_docs_cli_quotes_are_what_q_prints(run_cli):
    """docs/cli.md said `-q` prints 1.771 (and 3.54 with --U 2); it prints 6 significant digits."""
    text = " ".join((ROOT / "docs" / "cli.md").read_text().split())
    m = re.search(r'"c0 = ([0-9.]+) U" prints ([0-9.]+) with the default U = 1 and ([0-9.]+) with `--U 2`', text)
    assert m, "docs/cli.md no longer quotes -q's numbers"
    args = ("-q", "solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10")
    assert run_cli(*args)[1].strip() == m.group(2) and run_cli(*args, "--U", "2")[1].strip() == m.group(3)
    assert f"{float(m.group(2)):.4g}" == m.group(1)
