"""The benchmark's high-precision reference agrees with the tool's double-precision paths
(so that the errors `c0tool bench` prints measure the tool, not the reference), and the
command runs (slow)."""

from __future__ import annotations

import json

import mpmath
import numpy as np
import pytest

from c0tool.study.bench import _Reference
from c0tool.core.compaction import Compaction
from c0tool.core.kernels import get_kernel


@pytest.mark.parametrize("name, k, n", [("monaghan", 1.0, 4), ("wendland-c2", 1.2, 4)])
def test_reference_eps_and_mean_match_the_direct_sums(name, k, n):
    K = get_kernel(name)
    c = Compaction(K, n, 20, k)
    ref = _Reference(K, n, 20, k)
    for tau in np.random.default_rng(3).random(5):
        assert abs(float(ref.eps(tau)) - float(c.eps_direct(tau))) <= 1e-14
        # the derivative against a centred difference of the reference itself
        with mpmath.workdps(40):
            h = mpmath.mpf(10) ** -12
            fd = (ref.eps(mpmath.mpf(tau) + h) - ref.eps(mpmath.mpf(tau) - h)) / (2 * h)
            assert abs(ref.deps(tau) - fd) <= 1e-15 * max(1, abs(fd))
    assert abs(float(ref.mean()) - c.mean()) <= 1e-14


def test_reference_maximum_at_half_period_for_k1():
    K = get_kernel("monaghan")
    ref = _Reference(K, 4, 20, 1.0)
    t, v = ref.maximum([(0.5 + 1e-4, 1e-3)])
    assert abs(t - mpmath.mpf(1) / 2) < mpmath.mpf(10) ** -25
    assert abs(float(v) - float(Compaction(K, 4, 20, 1.0).eps_direct(0.5))) <= 1e-15


@pytest.mark.slow
def test_bench_command_json(run_cli):
    code, out, err = run_cli("bench", "--kernels", "monaghan", "--json")
    assert code == 0, err
    res = json.loads(out)
    assert {a["k"] for a in res["accuracy"]} == {1.0, 1.2}
    assert res["sweep"][0]["points"] == 10**5
    assert res["startup"]["ratio"] > 0
    for acc in res["accuracy"]:
        assert acc["mean"][-1]["error"] < 1e-14  # the exact mean
        assert acc["max"][-1]["error_refined"] < 1e-14


def test_bench_rejects_unavailable_kernel(run_cli):
    code, out, err = run_cli("bench", "--kernels", "composite", "--no-startup")
    assert code == 2 and "composite" in err and len(err.strip().splitlines()) == 1
