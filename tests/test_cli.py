import json

import pytest

# t_min (issue 12: the table showed it, the JSON did not) and layer_note (which layer was taken)
EPS_KEYS = {"kernel", "R", "k", "layer", "layer_note", "layers", "eps_0", "eps_half", "eps_mean", "eps_max",
            "t_max", "eps_min", "t_min", "positive_fraction"}


def test_eps_json_has_exactly_the_contract_keys(run_cli):
    code, out, err = run_cli("eps", "--kernel", "morris", "--json")
    assert code == 0, err
    obj = json.loads(out)
    assert set(obj) == EPS_KEYS
    # one default-layer rule for eps, solve and Table 2 (issue 12): the reference layer, n = 5 here
    assert obj["kernel"] == "morris" and obj["R"] == 3 and obj["layers"] == 20 and obj["layer"] == 5
    assert "reference layer" in obj["layer_note"]
    assert 0 <= obj["t_min"] < 1
    assert round(obj["eps_0"], 6) == -0.000131
    assert round(obj["eps_half"], 6) == 0.000094
    assert round(obj["eps_mean"], 6) == -0.000043
    assert obj["t_max"] == pytest.approx(0.5, abs=1e-9)


def test_eps_with_user_kernel_and_table_output(run_cli):
    code, out, err = run_cli("eps", "--kernel-expr", "(1-q)**4*(1+4*q)", "--support", "2", "--layer", "3")
    assert code == 0, err
    assert "eps_mean" in out and "\x1b[" not in out  # no colour codes when not a terminal


def test_kernels_json(run_cli):
    code, out, err = run_cli("kernels", "--json")
    assert code == 0, err
    rows = {r["name"]: r for r in json.loads(out)["kernels"]}
    assert set(rows) == {"monaghan", "morris", "wendland-c2", "wendland-c4", "composite"}
    assert rows["composite"]["available"] is True and rows["composite"]["formula"].startswith("15/13/h**2")
    for name in ("monaghan", "morris", "wendland-c2", "wendland-c4", "composite"):
        assert rows[name]["normalisation_error"] < 1e-12


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["solve", "--kernel", "composite"], "(22b)"),
        (["table", "--kernels", "composite"], "(22b)"),
        (["eps", "--kernel", "nosuch"], "unknown kernel"),
        (["eps", "--kernel", "morris", "--k", "abc"], "--k"),
        (["eps", "--kernel", "morris", "--k", "-1"], "--k"),
        (["eps", "--kernel", "morris", "--k", "nan"], "--k"),
        (["eps", "--kernel", "morris", "--layer", "21"], "--layer"),
        (["eps", "--kernel", "morris", "--layers", "0"], "--layers"),
        (["eps", "--kernel", "morris", "--kernel-expr", "1-q", "--support", "1"], "mutually exclusive"),
        (["eps", "--kernel-expr", "1-q"], "--support"),
        (["eps", "--kernel-expr", "(1-q", "--support", "1"], "syntax"),
        (["eps", "--kernel-expr", "1-q", "--support", "0"], "positive"),
        (["eps", "--bogus"], "--bogus"),
        (["eps"], "choose a kernel"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(run_cli, args, fragment):
    code, out, err = run_cli(*args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("c0tool: error:")
    assert fragment in lines[0]
    assert "Traceback" not in err and out == ""


@pytest.mark.parametrize("args, option", [
    (["solve", "--kernel", "nosuch"], "--kernel:"),
    (["table", "--kernels", "nosuch"], "--kernels:"),
    (["eps", "--kernel-expr", "q**", "--support", "1"], "--kernel-expr:"),
    (["solve", "--kernel", "morris", "--eps", "abc"], "--eps"),
    (["solve", "--kernel", "morris", "--p", "1", "--nu", "1"], "--p"),
])
def test_kernel_and_number_errors_name_their_option(run_cli, args, option):
    code, out, err = run_cli(*args)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and option in err


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_a_real_process_gives_the_same_answer_and_exit_codes(run_cli, run_cli_process):
    args = ("solve", "--kernel", "morris", "--eps", "0.01", "--json")
    code, out, err = run_cli_process(*args)
    assert code == 0 and err == ""
    assert json.loads(out) == json.loads(run_cli(*args)[1])
    code, out, err = run_cli_process("solve", "--kernel", "nosuch")
    assert code == 2 and out == "" and err.startswith("c0tool: error: --kernel:") and len(err.splitlines()) == 1
    code, out, err = run_cli_process("--version")
    assert code == 0 and out.startswith("c0tool ")
