"""The engine's answer to a solve and its memo (c0tool.study.answer): a warm answer is the
computed one, the memo is read, and a changed results file, a kernel given by its
expression, or no cache at all, computes it."""

from __future__ import annotations

import json
import os
import pickle
import shutil

import pytest

from c0tool.study.calibration import TUNE_DIR

ARGS = ("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10", "--json")


@pytest.fixture
def study(tmp_path):
    """A copy of the committed study, so that a test may touch its files."""
    where = tmp_path / "tune"
    shutil.copytree(TUNE_DIR, where, ignore=shutil.ignore_patterns("*.png", "pending", "*.toml"))
    return where


def _env(tmp_path, study):
    return {"C0TOOL_CACHE_DIR": str(tmp_path / "cache"), "C0TOOL_TUNE_DIR": str(study)}


def _memo(tmp_path):
    folder = tmp_path / "cache" / "answers"
    return sorted(folder.iterdir()) if folder.is_dir() else []


def test_a_warm_answer_is_the_computed_one(run_cli, tmp_path, study):
    env = _env(tmp_path, study)
    for args in (ARGS, ARGS[:-1], ("-q", *ARGS[:-1]), (*ARGS[:-1], "--scheme", "wcsph", "--u-err", "0.01"),
                 (*ARGS, "--jitter", "0.01")):
        off = run_cli(*args, env={**env, "C0TOOL_CACHE": "off"})
        cold = run_cli(*args, env=env)
        warm = run_cli(*args, env=env)
        assert off[0] == cold[0] == warm[0] == 0
        assert off[1] == cold[1] == warm[1]
    # one entry per question: the JSON and the text ask the same one, -q (no equation), wcsph and
    # the disordered start one each
    assert len(_memo(tmp_path)) == 4
    assert json.loads(run_cli(*ARGS, env=env)[1])["engine"]["source"] == "committed"


def test_the_memo_is_read(run_cli, tmp_path, study):
    env = _env(tmp_path, study)
    run_cli(*ARGS, env=env)
    (entry,) = _memo(tmp_path)
    held = pickle.loads(entry.read_bytes())
    held["answer"]["recommendation"]["c0"] = 123.456  # a doctored entry under the same key
    entry.write_bytes(pickle.dumps(held))
    assert json.loads(run_cli(*ARGS, env=env)[1])["recommendation"]["c0"] == 123.456


@pytest.mark.slow  # 1.6 s of solves against a copied study: CI runs it with -m slow (the default suite stays under a minute)
def test_a_changed_results_file_is_a_new_question(run_cli, tmp_path, study):
    env = _env(tmp_path, study)
    first = run_cli(*ARGS, env=env)
    (entry,) = _memo(tmp_path)
    held = pickle.loads(entry.read_bytes())
    held["answer"]["recommendation"]["c0"] = 123.456
    entry.write_bytes(pickle.dumps(held))
    some = sorted(study.glob("*.json"))[0]
    st = some.stat()
    os.utime(some, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # as a rerun that wrote the file again
    again = run_cli(*ARGS, env=env)
    assert again[1] == first[1] and len(_memo(tmp_path)) == 2
    # a run removed from the study changes the answer, not only the key
    (study / "monaghan_summation_N16_re10_a0.1_k1_j0_mrho0.json").unlink()
    gone = json.loads(run_cli(*ARGS, env=env)[1])
    assert gone["engine"]["source"] != "committed"


def test_a_kernel_expression_and_no_cache_are_not_memoised(run_cli, tmp_path, study):
    env = _env(tmp_path, study)
    expr = ("solve", "--kernel-expr", "(1-q)**4*(1+4*q)", "--support", "1", "--k", "1.5", "--json")
    assert run_cli(*expr, env=env)[0] == 0
    assert _memo(tmp_path) == []
    assert run_cli(*ARGS, env={**env, "C0TOOL_CACHE": "off"})[0] == 0
    assert _memo(tmp_path) == []


@pytest.mark.parametrize("content", [b"", b"garbage", pickle.dumps({"key": b"another", "answer": {}}),
                                     pickle.dumps(["not", "a", "dict"])])
def test_a_broken_or_foreign_entry_is_computed_again(run_cli, tmp_path, study, content):
    env = _env(tmp_path, study)
    first = run_cli(*ARGS, env=env)
    (entry,) = _memo(tmp_path)
    entry.write_bytes(content)
    assert run_cli(*ARGS, env=env)[1] == first[1]
    assert pickle.loads(entry.read_bytes())["answer"]["recommendation"] == json.loads(first[1])["recommendation"]


@pytest.mark.slow  # 0.9 s; CI runs it with -m slow
def test_the_memo_keeps_at_most_its_cap(run_cli, tmp_path, study, monkeypatch):
    """A script sweeping eps0 asks a new question per value: the oldest entries go beyond the cap."""
    from c0tool.study import answer

    monkeypatch.setattr(answer, "MAX_ENTRIES", 3)
    env = _env(tmp_path, study)
    for i in range(6):
        assert run_cli("solve", "--kernel", "morris", "--eps", f"0.01{i}", "--json", env=env)[0] == 0
        assert len(_memo(tmp_path)) == min(i + 1, 3)
    # the newest question is still answered from the memo
    newest = max(_memo(tmp_path), key=lambda e: e.stat().st_mtime_ns)
    held = pickle.loads(newest.read_bytes())
    held["answer"]["recommendation"]["c0"] = 42.0
    newest.write_bytes(pickle.dumps(held))
    assert json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.015", "--json", env=env)[1])["recommendation"]["c0"] == 42.0
