"""The default report: regenerated into a temporary folder, its numbers match the committed one."""

import json
import re
import math
from pathlib import Path

import pytest

from c0tool.report.build import write_report

REPO = Path(__file__).resolve().parent.parent


def _numbers(obj, path=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _numbers(v, f"{path}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _numbers(v, f"{path}[{i}]")
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield path, obj


@pytest.mark.slow
def test_regenerated_report_matches_the_committed_one(tmp_path):
    files = write_report(tmp_path, verify_results=REPO / "reports" / "verify" / "verify.json",
                         tune_dir=REPO / "reports" / "tune")
    assert {f.name for f in files} >= {"report.md", "report.html", "report.json", "eps_period.png", "kappa_eps0.png",
                                      "pressure.png", "kappa_alpha.png", "verify_sweep.png"}
    new = json.loads((tmp_path / "report.json").read_text())
    old = json.loads((REPO / "reports" / "report.json").read_text())
    new_numbers, old_numbers = dict(_numbers(new)), dict(_numbers(old))
    assert new_numbers.keys() == old_numbers.keys()
    for key, value in new_numbers.items():
        assert math.isclose(value, old_numbers[key], rel_tol=1e-9, abs_tol=1e-15), key
    assert (tmp_path / "report.md").read_text() == (REPO / "reports" / "report.md").read_text().replace(
        old["version"], new["version"])


def test_report_does_not_touch_an_existing_report_when_it_fails(tmp_path, monkeypatch):
    import c0tool.report.build as report

    (tmp_path / "report.md").write_text("previous report\n")

    def broken(*args, **kwargs):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(report, "report_data", lambda **kw: {"version": "x"})
    monkeypatch.setattr(report, "_figures", broken)
    with pytest.raises(RuntimeError):
        report.write_report(tmp_path)
    assert (tmp_path / "report.md").read_text() == "previous report\n"
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]  # no staging folder left


def test_report_to_an_unwritable_path_is_a_clear_error(run_cli, tmp_path):
    target = tmp_path / "file.txt"
    target.write_text("x")
    code, out, err = run_cli("report", "-o", str(target))
    assert code == 2 and "-o" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow  # writes a whole report (about 4 s): the default suite stays under a minute
def test_report_without_verify_results_says_how_to_make_them(tmp_path):
    write_report(tmp_path, formats=("md",), verify_results=tmp_path / "none.json")
    text = (tmp_path / "report.md").read_text()
    assert "No verification results: run `c0tool verify --sweep" in text
    assert not (tmp_path / "figures" / "verify_sweep.png").exists()
    # the committed tune study still measured the paper's c0: the summary does not call it unchecked
    # (it said "take c0 = U / sqrt(eps0) until it is" beside the study's measured answers)
    flat = " ".join(text.split())
    assert "the paper's c0 is unchecked" not in flat
    assert re.search(r"the engine's tune study below ran the paper's c0 in \d+ ideal-lattice scenes, and it met 1 % "
                     r"in \d+ of them", flat)


def test_a_corrupt_verify_results_file_is_a_clear_error(run_cli, tmp_path):
    bad = tmp_path / "verify.json"
    bad.write_text("{not json")
    code, out, err = run_cli("report", "-o", str(tmp_path / "r"), "--verify-results", str(bad))
    assert code == 2 and "--verify-results" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("empty", ["", "  "])
def test_an_empty_output_path_is_refused(run_cli, tmp_path, monkeypatch, empty):
    from c0tool.core.errors import InputError

    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="-o"):
        write_report(empty)
    code, out, err = run_cli("report", "-o", empty)
    assert code == 2 and "-o" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []  # nothing written into the current folder


def test_a_failed_report_leaves_no_folder_behind(tmp_path, monkeypatch):
    import c0tool.report.build as report

    def broken(*args, **kwargs):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(report, "report_data", lambda **kw: {"version": "x"})
    monkeypatch.setattr(report, "_figures", broken)
    target = tmp_path / "new" / "deeper"
    with pytest.raises(RuntimeError):
        report.write_report(target, verify_results=tmp_path / "none.json")
    assert list(tmp_path.iterdir()) == []  # neither "new" nor "new/deeper" is left


def test_the_summarys_answer_is_never_one_seed_of_a_disordered_start():
    """The report opens with the engine's answer at N 16, Re 10. A disordered start is measured in
    several seeds: it is one entry, the cheapest c0 every seed ran and met (or none) with the seeds'
    spread and how many met at 10 U, read from the committed runs, not a line per seed."""
    import math

    from c0tool.report.build import SPEED_EPS0, _answer
    from c0tool.study.calibration import TUNE_DIR, load_studies
    from c0tool.study.speed import scene_verdicts
    from c0tool.study.table import engine_table

    studies = load_studies(TUNE_DIR)  # what speed_section passes it, at the report's tolerance only
    answer = _answer(engine_table(studies, (SPEED_EPS0,), (None,)), scene_verdicts(studies, SPEED_EPS0), studies)
    assert not any("seed" in x["label"] for x in answer)
    groups = [x for x in answer if x["seeds"] > 1]
    assert groups
    for x in groups:
        seeds = [s for s in studies if s.summary["layers"] == 16 and math.isclose(s.re, 10.0) and s.case.get("jitter")
                 and math.isclose(s.case["jitter"], float(x["label"].split("jitter ")[1].split(" d")[0]))
                 and s.summary["kernel"] == x["label"].split(",")[0]]
        assert len(seeds) == x["seeds"]
        common = set.intersection(*({round(r.c0, 9) for r in s.results if r.passes(SPEED_EPS0)} for s in seeds))
        if x["every_seed"] is None:
            assert not common
        else:  # above c0x the cheapest is the smallest c0
            assert round(x["every_seed"], 9) == min(common)
        ten = [next(r for r in s.results if math.isclose(r.c0, 10.0)).passes(SPEED_EPS0) for s in seeds]
        assert x["ten_met"] == sum(ten)
