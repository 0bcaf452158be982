"""The composite kernel (22a): Table 1's first row, its exact values, and the refusals."""

import json

import pytest
import sympy as sp

from c0tool.core.compaction import Compaction
from c0tool.core.exact import exact_compaction
from c0tool.core.kernels import get_kernel
from c0tool.core.solve import Problem, SolveError, kappa_closed_form, solve, sweep_kappa, table2_row

PAPER_ROW = (-0.000740, 0.059568, 0.029873)  # Table 1 as printed


@pytest.fixture(scope="module")
def K():
    return get_kernel("composite")


def test_table_1_eps_0_and_eps_half_to_the_six_printed_decimals(K):
    st = Compaction(K, 5, 20, 1.0).stats()
    assert f"{st.eps_0:.6f}" == "-0.000740"
    assert f"{st.eps_half:.6f}" == "0.059568"
    assert st.t_max == 0.5 and st.eps_max == st.eps_half


def test_the_printed_mean_has_two_digits_swapped(K):
    mean = Compaction(K, 5, 20, 1.0).mean()
    assert f"{mean:.6f}" == "0.029783"
    assert f"{mean:.6f}" != f"{PAPER_ROW[2]:.6f}"
    assert sorted(f"{mean:.6f}") == sorted(f"{PAPER_ROW[2]:.6f}")  # same digits, other order


def test_exact_closed_forms_agree_with_the_numeric_compaction(K):
    e = exact_compaction(K, layer=5)
    assert sp.simplify(e.eps_0 - (15 * sp.sqrt(3) / 26 - 1)) == 0
    assert sp.simplify(e.eps_mean - (sp.sqrt(3) * (143 + 225 * sp.pi) / (455 * sp.pi) - 1)) == 0
    st = Compaction(K, 5, 20, 1.0).stats()
    for exact, numeric in ((e.eps_0, st.eps_0), (e.eps_half, st.eps_half), (e.eps_mean, st.eps_mean)):
        assert float(exact) == pytest.approx(numeric, abs=1e-13)


@pytest.mark.slow
def test_exact_closed_forms_of_a_piecewise_kernel_match_table_1():
    e = exact_compaction(get_kernel("monaghan"), layer=5)
    assert [f"{float(v):.6f}" for v in (e.eps_0, e.eps_half, e.eps_mean)] == ["-0.004120", "0.001984", "-0.001275"]


def test_pressure_almost_always_and_the_six_percent(K):
    # the paper: with the composite kernel pressure is present "almost always", and the
    # kernel "needs an allowed compaction of at least 6 %"
    st = Compaction(K, 5, 20, 1.0).stats()
    assert st.positive_fraction > 0.99
    assert 0.059 < st.eps_max < 0.06  # 5.96 %: "at least 6 %" rounds it up


def test_the_c0_equation_refuses_the_composite_kernel(K):
    for call in (lambda: solve(Problem(K)), lambda: kappa_closed_form(Problem(K)),
                 lambda: sweep_kappa(K, [0.05], [0.1], [1e-3], [20])):
        with pytest.raises(SolveError, match=r"\(22b\).*vanishes at r = d.*--kernel-expr"):
            call()


def test_table_2_keeps_the_composite_row_with_its_computed_eps0(K):
    row = table2_row(Problem(K))
    assert row.available is False and row.kappa is None and "(22b)" in row.note
    assert round(row.eps0, 5) == 0.05957  # the paper's Table 2 eps0, computed


def test_eps_cli_and_table_cli(run_cli):
    code, out, err = run_cli("eps", "--kernel", "composite", "--layer", "5", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert (f"{doc['eps_0']:.6f}", f"{doc['eps_half']:.6f}") == ("-0.000740", "0.059568")
    code, out, err = run_cli("table", "--json")
    assert code == 0, err
    rows = {r["kernel"]: r for r in json.loads(out)["table"]}
    assert rows["composite"]["kappa"] is None and round(rows["composite"]["eps0"], 5) == 0.05957


def test_verify_refuses_the_composite_kernel(capsys):
    from c0tool.cli import main

    assert main(["verify", "--kernel", "composite"]) == 2
    err = capsys.readouterr().err
    # input checks come before the PySPH check, so the reason is said with or without PySPH
    assert len(err.strip().splitlines()) == 1 and "composite" in err and "(22b)" in err
