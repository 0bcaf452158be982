"""The on-disk index of parsed results files (c0tool.study.index): what it returns is what
parsing the files returns, a changed file is parsed again, and a broken or foreign index,
or no cache at all, falls back on parsing."""

from __future__ import annotations

import json
import os
import pickle

import pytest

from c0tool.study import index


def _files(tmp_path, n=3):
    paths = []
    for i in range(n):
        p = tmp_path / f"f{i}.json"
        p.write_text(json.dumps({"format": "x", "i": i, "runs": [{"c0": 0.1 * i}]}))
        paths.append(p)
    (tmp_path / "bad.json").write_text("{not json")
    return paths + [tmp_path / "bad.json"]


def _stamps(paths):
    return tuple((str(p), p.stat().st_mtime_ns, p.stat().st_size) for p in paths)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("C0TOOL_CACHE_DIR", str(folder))
    return folder


def _parsed_directly(paths):
    out = {}
    for p in paths:
        try:
            out[str(p)] = json.loads(p.read_text())
        except ValueError:
            out[str(p)] = None
    return out


def test_the_index_returns_what_parsing_returns_and_is_written_once(tmp_path, cache):
    paths = _files(tmp_path)
    stamps = _stamps(paths)
    first = index.parsed("folder-a", stamps)
    assert first == _parsed_directly(paths)
    (written,) = (cache / "studies").iterdir()
    before = written.stat().st_mtime_ns
    assert index.parsed("folder-a", stamps) == first
    assert written.stat().st_mtime_ns == before  # nothing changed: not rewritten


def test_a_changed_file_is_parsed_again(tmp_path, cache):
    paths = _files(tmp_path)
    index.parsed("f", _stamps(paths))
    paths[1].write_text(json.dumps({"format": "x", "i": 41, "longer": True}))
    got = index.parsed("f", _stamps(paths))
    assert got[str(paths[1])] == {"format": "x", "i": 41, "longer": True}
    assert got[str(paths[0])]["i"] == 0


def test_the_index_is_read_not_the_files_when_nothing_changed(tmp_path, cache):
    """The proof that the index is used: a doctored entry with the file's own stamp comes back."""
    paths = _files(tmp_path)
    stamps = _stamps(paths)
    index.parsed("f", stamps)
    (where,) = (cache / "studies").iterdir()
    doc = pickle.loads(where.read_bytes())
    doc["files"][str(paths[0])] = (*doc["files"][str(paths[0])][:2], {"from": "index"})
    where.write_bytes(pickle.dumps(doc))
    assert index.parsed("f", stamps)[str(paths[0])] == {"from": "index"}


@pytest.mark.parametrize("content", [b"", b"garbage", pickle.dumps({"key": ("old",), "files": {}}),
                                     pickle.dumps(["not", "a", "dict"])])
def test_a_broken_or_foreign_index_counts_as_empty(tmp_path, cache, content):
    paths = _files(tmp_path)
    stamps = _stamps(paths)
    index.parsed("f", stamps)
    (where,) = (cache / "studies").iterdir()
    where.write_bytes(content)
    assert index.parsed("f", stamps) == _parsed_directly(paths)
    assert pickle.loads(where.read_bytes())["key"] == index._key()  # rewritten


def test_no_cache_and_an_unwritable_cache_parse(tmp_path, monkeypatch):
    paths = _files(tmp_path)
    monkeypatch.setenv("C0TOOL_CACHE", "off")
    assert index.parsed("f", _stamps(paths)) == _parsed_directly(paths)
    monkeypatch.delenv("C0TOOL_CACHE")
    blocker = tmp_path / "file-not-folder"
    blocker.write_text("")
    monkeypatch.setenv("C0TOOL_CACHE_DIR", str(blocker))  # its studies/ cannot be made
    assert index.parsed("f", _stamps(paths)) == _parsed_directly(paths)


@pytest.mark.slow  # two solve processes (2 s); tests/test_answer.py checks warm = computed in-process
def test_solve_gives_the_same_answer_cold_and_warm(run_cli_process, tmp_path):
    """Two processes: the first parses the study and writes the index, the second reads it."""
    env = {"C0TOOL_CACHE_DIR": str(tmp_path / "c")}
    args = ("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10", "--json")
    cold = run_cli_process(*args, env=env)
    assert any((tmp_path / "c" / "studies").iterdir())
    warm = run_cli_process(*args, env=env)
    assert cold[0] == warm[0] == 0 and cold[1] == warm[1] and json.loads(warm[1])["engine"]["source"] == "committed"
