import os
import shutil
import subprocess
import sys
import tempfile

import pytest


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


@pytest.fixture(scope="session")
def run_cli():
    """Run the c0tool command line in a subprocess; returns (code, stdout, stderr)."""

    def run(*args, env=None):
        full_env = dict(os.environ, COLUMNS="120", **(env or {}))
        proc = subprocess.run(
            [sys.executable, "-m", "c0tool", *args], capture_output=True, text=True, env=full_env, timeout=120
        )
        return proc.returncode, proc.stdout, proc.stderr

    return run
