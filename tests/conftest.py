import contextlib
import io
import os
import shutil
import subprocess
import sys
import tempfile

import pytest
from hypothesis import settings

# CI runs the property and fuzz tests derandomized, so that a red run can be reproduced
# exactly; elsewhere they draw new examples each run (explore with --hypothesis-seed=N)
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("C0TOOL_HYPOTHESIS") == "ci":
    settings.load_profile("ci")


_SAVED_ENV: dict = {}


def pytest_configure(config):
    """Every test (and every CLI subprocess, which inherits the environment) uses a cache
    folder of its own, so that the suite never reads or writes ~/.cache. Set here rather
    than in a fixture because test modules may build kernels when they are collected."""
    for k in ("C0TOOL_CACHE_DIR", "C0TOOL_CACHE"):
        _SAVED_ENV[k] = os.environ.get(k)
    folder = tempfile.mkdtemp(prefix="c0tool-cache-")
    _SAVED_ENV["folder"] = folder
    os.environ["C0TOOL_CACHE_DIR"] = folder
    os.environ.pop("C0TOOL_CACHE", None)


def pytest_unconfigure(config):
    folder = _SAVED_ENV.pop("folder", None)
    for k, v in _SAVED_ENV.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
    if folder:
        shutil.rmtree(folder, ignore_errors=True)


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
