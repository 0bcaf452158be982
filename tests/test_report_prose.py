"""The Markdown and HTML reports say the same thing: both print one source of prose
(templates/_prose.j2), and every heading and paragraph of the Markdown is in the HTML."""

import html
import re
from html.parser import HTMLParser

import pytest

from c0tool.report.build import prose_html, write_report

#: the PySPH section comes from the verify partials (_verify.*.j2), owned with the engine
VERIFY_HEADING = "The predicted c0 in a real SPH engine (PySPH)"


BLOCK = {"p", "li", "ul", "h1", "h2", "h3", "td", "th", "tr", "table", "pre", "figure", "figcaption", "br", "style",
         "title", "head", "body"}


class _Text(HTMLParser):
    def __init__(self):
        super().__init__()
        self.parts, self.headings, self._in_h = [], [], None

    def handle_starttag(self, tag, attrs):
        if tag in ("h1", "h2", "h3"):
            self._in_h = []
        if tag in BLOCK:
            self.parts.append(" ")

    def handle_endtag(self, tag):
        if tag in ("h1", "h2", "h3") and self._in_h is not None:
            self.headings.append(_norm("".join(self._in_h)))
            self._in_h = None
        if tag in BLOCK:
            self.parts.append(" ")

    def handle_data(self, data):
        self.parts.append(data)
        if self._in_h is not None:
            self._in_h.append(data)


def _norm(text: str) -> str:
    text = html.unescape(text)
    text = re.sub(r"\*\*(.+?)\*\*", r"\1", text)
    text = text.replace("`", "")
    return re.sub(r"\s+", " ", text).strip()


def _markdown_blocks(md: str):
    """(headings, paragraphs) of the Markdown outside the verify section; tables, images and
    display equations are not prose."""
    headings, paragraphs, skip = [], [], False
    for block in re.split(r"\n\s*\n", md):
        block = block.strip()
        if not block:
            continue
        if block.startswith("#"):
            title = _norm(block.lstrip("#"))
            skip = title == VERIFY_HEADING or (skip and block.startswith("###"))
            if not skip:
                headings.append(title)
            continue
        if skip or block.startswith(("|", "![", "$$")):
            continue
        if block.startswith("- "):
            paragraphs += [_norm(item) for item in re.split(r"\n- ", block[2:])]
        else:
            paragraphs.append(_norm(block))
    return headings, paragraphs


_PNG_1X1 = bytes.fromhex("89504e470d0a1a0a0000000d4948445200000001000000010806000000"
                         "1f15c4890000000d49444154789c6360000002000154a24f5d0000000049454e44ae426082")


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """The report's prose: rendered with a one-pixel stand-in for every paper figure (these
    tests read text; drawing the figures took most of the fixture's 4 s; the figures have
    their own tests) and no tune study (a folder that is not there)."""
    from c0tool.report import build

    def placeholders(folder, layers, alpha, step=None):
        for name in build.figure_makers(layers, alpha):
            (folder / name).write_bytes(_PNG_1X1)

    out = tmp_path_factory.mktemp("report")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(build, "_figures", placeholders)
        write_report(out, verify_results=out / "none.json", tune_dir=out / "no-tune")
    return (out / "report.md").read_text(), (out / "report.html").read_text(), out / "report.json"


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_every_heading_and_paragraph_of_the_markdown_is_in_the_html(rendered):
    _same_prose(*rendered[:2])


def _same_prose(md: str, page: str) -> None:
    parser = _Text()
    parser.feed(page)
    text = _norm("".join(parser.parts))
    headings, paragraphs = _markdown_blocks(md)
    assert len(headings) >= 10 and len(paragraphs) >= 15
    for h in headings:
        assert h in parser.headings, h
    for p in paragraphs:
        assert p in text, p


def test_the_three_paragraphs_the_html_used_to_lack(rendered):
    md, page, _ = rendered
    for fragment in ("The published Table 2 is illegible", "the imbalance has the other sign",
                     "this tool's generalisation of the paper's R = 1 construction"):
        assert fragment in _norm(md) and fragment in _norm(page), fragment


def test_prose_html_escapes_and_marks_up():
    out = prose_html("a < b and `x**2`\nstill **one** paragraph\n\n- one\n- two <i>")
    assert out == ("<p>a &lt; b and <code>x**2</code> still <b>one</b> paragraph</p>\n"
                   "<ul>\n<li>one</li>\n<li>two &lt;i&gt;</li>\n</ul>")


def test_the_report_judges_the_composite_row_from_computed_numbers(rendered):
    md = _norm(rendered[0])
    assert "The composite kernel's mean over T is 0.029783 exactly, the paper prints 0.029873" in md
    assert "two swapped, most likely a misprint" in md
    assert "-1 + sqrt(3)*(143 + 225*pi)/(455*pi)" in md  # the exact mean, from sympy
    assert "composite: pressure is present almost always: holds" in md
    assert "composite: needs an allowed compaction of at least 6 %: holds, rounded" in md
    assert "| composite | 0.05957 | 0.05957 | needs (22b), illegible in the source | - |" in rendered[0]


def test_the_summary_costs_use_the_real_time_step_rule(rendered):
    import json

    from c0tool.core.timestep import time_step

    data = json.loads(rendered[2].read_text())
    nu = data["summary"]["nu"]
    for c in data["summary"]["choices"]:
        if c["c0"] is None:
            continue
        ts = time_step(c["c0"], 1.0, 1.0, nu)
        assert c["dt"] == ts.dt and c["limit"] == ts.limit
        assert c["steps_vs_10U"] == pytest.approx(time_step(10.0, 1.0, 1.0, nu).dt / ts.dt)
    assert "c0 is printed in units of U" in _norm(rendered[0])
    for name in ("PySPH", "DualSPHysics", "SpeedSound", "SPHinXsys", "c_f"):
        assert name in rendered[0]


def test_the_summary_says_when_the_viscous_limit_makes_a_lower_c0_free_of_gain():
    from c0tool.core.compaction import Compaction
    from c0tool.core.kernels import builtin_names, get_kernel
    from c0tool.core.lattice import SQRT3_2
    from c0tool.report.build import _summary

    nu, N = 10.0, 20
    p = 2 * nu / (N * SQRT3_2) ** 2
    stats = {n: Compaction(get_kernel(n), 5, N, 1.0).stats() for n in builtin_names(available=True)}
    s = _summary(N, 0.1, "seed", p, nu, stats)
    paper = [c for c in s["choices"] if c["rule"].startswith("paper") and c["c0"] is not None]
    assert paper and all(c["limit"] == "viscous" and c["steps_vs_10U"] == 1.0 for c in paper)


@pytest.mark.slow  # the whole report with the committed study and its figures
def test_with_the_committed_study_the_report_opens_with_the_answer(tmp_path):
    """The summary comes first and leads with the engine's measured answer, read from the
    committed results files; wendland-c2's lattice mass is named where it cannot meet 1 %."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    write_report(tmp_path, verify_results=root / "reports" / "verify" / "verify.json",
                 tune_dir=root / "reports" / "tune")
    md, page = (tmp_path / "report.md").read_text(), (tmp_path / "report.html").read_text()
    _same_prose(md, page)
    assert md[md.index("## "):].startswith("## Summary: which c0 to use")
    assert md.index("## Summary") < md.index("## Speed against error")
    text = _norm(md)
    for name, label in (("morris_summation_N16_re10_a0.1_k1_j0_mrho0", "morris, N 16, Re 10"),
                        ("wendland-c2_summation_N16_re10_a0.1_k1_j0_mlattice", "wendland-c2, N 16, Re 10 (mass lattice)")):
        doc = json.loads((root / "reports" / "tune" / f"{name}.json").read_text())
        best = next(v for v in doc["summary"]["by_tolerance"] if v["eps_tol"] == 0.01)["cheapest"]
        assert f"{label}: {best['c0_over_U']:.3g} U, velocity error {100 * best['u_err_l2']:.3g} %" in text
    assert "With the mass of (11), wendland-c2 (2.96 %)" in text and "With the lattice mass" in text
    assert "reports/tune/study.sh" not in md  # the resume command is c0tool's own, as from a wheel
    assert "c0tool study --jobs 2" in text and "each scene is also one c0tool tune command" in text
    # an alpha = 0.02 cheapest with failing runs above it says so (the committed runs' own span)
    from c0tool.engine.spec import RunResult

    doc = json.loads((root / "reports" / "tune" / "morris_summation_N10_re100_a0.02_k1_j0_mrho0.json").read_text())
    best = next(v for v in doc["summary"]["by_tolerance"] if v["eps_tol"] == 0.01)["cheapest"]["c0_over_U"]
    failing = [r.c0 for r in map(RunResult.from_dict, doc["runs"]) if r.c0 > best and not r.passes(0.01, None)]
    assert (f"the cheapest c0 was {best:.3g} U with a velocity error of 4.06 % (a larger c0 is not safe: the runs at "
            f"{min(failing):.3g} to {max(failing):.3g} U above it failed)") in text


def test_the_10u_fallback_is_qualified_where_wcsph_at_re_100_missed_it():
    """The report's fallback 'use c0 = U / sqrt(eps0)' says it missed 1 % with PySPH's WCSPHScheme
    at Re = 100 in every committed scene: true of the committed files (the run at 10 U of each)."""
    import math
    from pathlib import Path

    from c0tool.study.calibration import load_studies

    root = Path(__file__).resolve().parents[1]
    text = " ".join((root / "reports" / "report.md").read_text(encoding="utf-8").split())
    assert "with PySPH's WCSPHScheme at Re = 100 it missed 1 % in every committed scene" in text
    wcsph = [s for s in load_studies(root / "reports" / "tune") if s.summary.get("scheme") == "wcsph"
             and math.isclose(s.re, 100.0)]
    assert len(wcsph) >= 4
    for s in wcsph:
        run = s.result_at(10.0)
        assert run is not None and run.fails(0.01), s.source
