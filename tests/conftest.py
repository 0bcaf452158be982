import contextlib
import io
import os
import subprocess
import sys

import pytest


def _in_process(*args, env=None):
    """c0tool.cli.main(args) with stdout and stderr captured (neither is a terminal)."""
    from c0tool.cli import main

    out, err = io.StringIO(), io.StringIO()
    saved = dict(os.environ)
    os.environ.update({"COLUMNS": "120", **(env or {})})
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(list(args))
    finally:
        os.environ.clear()
        os.environ.update(saved)
    return code, out.getvalue(), err.getvalue()


def _subprocess(*args, env=None):
    full_env = dict(os.environ, COLUMNS="120", **(env or {}))
    proc = subprocess.run([sys.executable, "-m", "c0tool", *args], capture_output=True, text=True, env=full_env,
                          timeout=120)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture(scope="session")
def run_cli():
    """Run the c0tool command line in this process (the same main() the console script
    calls); returns (code, stdout, stderr). Fast, so most CLI tests use it."""
    return _in_process


@pytest.fixture(scope="session")
def run_cli_process():
    """Run `python -m c0tool` in a subprocess: for what only a real process shows
    (start-up, interpreter exit code, streams that are pipes)."""
    return _subprocess
