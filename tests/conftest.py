import os
import subprocess
import sys

import pytest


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
