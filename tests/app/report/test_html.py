"""The HTML report: it parses, images are embedded PNGs, text is escaped, nothing external, writes are atomic."""

from __future__ import annotations

import base64
import io
import math
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from stablefuzzy.app.report.html import (
    PNG_SIGNATURE,
    Claim,
    ClaimsTable,
    Heading,
    Image,
    Paragraph,
    Preformatted,
    Section,
    Table,
    format_number,
    render_report,
    write_report,
)

VOID = {"meta", "img", "br", "hr", "link", "input"}
INJECTION = "<script>alert('x')</script> & \"quotes\""


class Collector(HTMLParser):
    """Collects start tags with attributes, checks nesting, and keeps the text with its enclosing tag stack."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.text: list[tuple[tuple[str, ...], str]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag: str) -> None:
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:]}")
        else:
            self.stack.pop()

    def handle_data(self, data: str) -> None:
        if data.strip():
            self.text.append((tuple(self.stack), data))


def parse(text: str) -> Collector:
    collector = Collector()
    collector.feed(text)
    collector.close()
    return collector


def small_figure(title: str = "") -> Figure:
    fig = Figure(figsize=(2, 1.5))
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [0, 1, 0])
    ax.set_title(title)
    return fig


def png_bytes() -> bytes:
    buffer = io.BytesIO()
    small_figure().savefig(buffer, format="png", dpi=50)
    return buffer.getvalue()


def full_sections() -> list[Section]:
    return [
        Section("Scenario & setup", [
            Paragraph("Trapezoidal profile, 20° in 2 s.\n\nSecond paragraph with " + INJECTION),
            Preformatted("[plant]\nmass = 500.0  # <kg>"),
            Table(rows=[{"key": "speed", "value": 1.5}, {"key": "samples", "value": 1200, "unit": "—"}],
                  caption="Scenario"),
        ]),
        Section("Metrics", [
            Heading("Nominal plant"),
            Table(header=["controller", "rms", "small", "big", "nan", "inf", "flag", "missing"],
                  rows=[["fpd", 0.123456, 1.23456e-5, 1234567.0, math.nan, math.inf, True, None],
                        ["pid", np.float64(2.5), np.int64(3), -0.0, -math.inf, 12345.6, np.bool_(False), "x"]],
                  caption="Metrics " + INJECTION),
        ]),
        Section("Figures", [
            Image(small_figure("a"), caption=INJECTION),
            Image(png_bytes(), caption="from bytes"),
            Image(lambda: small_figure("lazy"), caption="from a callback"),
        ]),
        Section("Claims", [ClaimsTable([
            Claim("FSMC ≈ SMC", True, "rms 0.12° vs 0.11°"),
            {"claim": "PID suffers most", "holds": False, "evidence": "PID's integral removes the dead band <2>"},
            {"claim": "P(I+D) lowers the hold error", "verdict": "inconclusive", "holds": None, "statistic": 0.9,
             "ci": [0.7, 1.1], "band": [0.0, 1.0], "n_plants": 200, "evidence": "straddles 1"},
            {"claim": "PID suffers most", "verdict": "does not hold", "holds": False, "statistic": 0.05,
             "ci": [0.04, 0.06], "band": [1.0, None], "n_plants": 100, "evidence": "smc_ct ×39"},
        ], caption="Claims")]),
    ]


@pytest.fixture(scope="module")
def report() -> tuple[str, Collector]:
    text = render_report(title="Run <1> & co", sections=full_sections(), subtitle="stablefuzzy 0.1")
    return text, parse(text)


def test_report_parses_with_balanced_tags(report: tuple[str, Collector]) -> None:
    text, parsed = report
    assert text.startswith("<!DOCTYPE html>")
    assert parsed.errors == [] and parsed.stack == []  # every element closed, in order
    names = [tag for tag, _ in parsed.tags]
    assert names.count("section") == 4 and names.count("h1") == 1
    assert names.count("table") == 3  # two tables and the claims table
    assert names.count("figure") == 3


def test_every_image_is_an_embedded_png(report: tuple[str, Collector]) -> None:
    _, parsed = report
    sources = [attrs["src"] for tag, attrs in parsed.tags if tag == "img"]
    assert len(sources) == 3  # Figure, bytes, callback
    prefix = "data:image/png;base64,"
    for src in sources:
        assert src is not None and src.startswith(prefix)
        assert base64.b64decode(src[len(prefix):], validate=True).startswith(PNG_SIGNATURE)
    assert base64.b64decode(sources[1][len(prefix):]) == png_bytes()  # bytes are embedded unchanged


def test_text_is_escaped_and_nothing_is_external(report: tuple[str, Collector]) -> None:
    text, parsed = report
    assert "script" not in [tag for tag, _ in parsed.tags]  # the injected tag is text, not markup
    assert "&lt;script&gt;" in text
    captions = [data for stack, data in parsed.text if stack and stack[-1] == "figcaption"]
    assert captions[0] == "Figure 1. " + INJECTION  # round-trips exactly through escaping
    assert [data for stack, data in parsed.text if stack[-1:] == ("title",)] == ["Run <1> & co"]
    assert "http://" not in text and "https://" not in text
    links = [attrs[a] for _, attrs in parsed.tags for a in ("href", "src") if a in attrs]
    assert all(v is not None and (v.startswith("#") or v.startswith("data:image/png;base64,")) for v in links)


def test_table_cells_and_claim_verdicts(report: tuple[str, Collector]) -> None:
    _, parsed = report
    cells = [data for stack, data in parsed.text if stack[-1:] == ("td",)]
    row1 = ["fpd", "0.1235", "1.235e-05", "1.235e+06", "NaN", "∞", "yes", "—"]
    row2 = ["pid", "2.500", "3", "0", "−∞", "12346", "no", "x"]
    start = cells.index("fpd")
    assert cells[start:start + 16] == row1 + row2
    claims = cells[cells.index("FSMC ≈ SMC"):]
    assert claims == ["FSMC ≈ SMC", "✔ holds", "—", "—", "—", "rms 0.12° vs 0.11°",
                      "PID suffers most", "✘ does not hold", "—", "—", "—", "PID's integral removes the dead band <2>",
                      "P(I+D) lowers the hold error", "? inconclusive", "0.900 [0.700, 1.10]", "[0, 1.00]", "200",
                      "straddles 1",
                      "PID suffers most", "✘ does not hold", "0.0500 [0.0400, 0.0600]", "[1.00, ∞]", "100",
                      "smc_ct ×39"]
    verdict_classes = [attrs.get("class") for tag, attrs in parsed.tags if tag == "td" and attrs.get("class")
                       in ("holds", "fails", "unsure")]
    assert verdict_classes == ["holds", "fails", "unsure", "fails"]


def test_format_number_rules() -> None:
    assert format_number(0.0012346) == "0.001235"  # fixed point down to 1e-3, 4 significant digits
    assert format_number(0.00099) == "9.900e-04"
    assert format_number(999999.0) == "999999"
    assert format_number(3.14159, digits=2) == "3.1"
    assert format_number(True) == "yes" and format_number(np.bool_(True)) == "yes"


def test_written_file_equals_rendered_text(tmp_path: Path) -> None:
    sections = [Section("Only", [Paragraph("text")])]
    path = write_report(tmp_path / "report.html", title="t", sections=sections)
    assert path.read_text(encoding="utf-8") == render_report(title="t", sections=sections)
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]  # no temporary file left behind


@pytest.mark.parametrize("previous", [None, "old report"])
def test_an_interrupted_write_leaves_the_target_untouched(tmp_path: Path, previous: str | None) -> None:
    target = tmp_path / "report.html"
    if previous is not None:
        target.write_text(previous, encoding="utf-8")
    seen: list[list[str]] = []

    def failing_figure() -> Figure:
        # the write is in progress: a temporary file exists beside the (absent or old) target
        seen.append(sorted(p.name for p in tmp_path.iterdir()))
        raise RuntimeError("renderer crashed")

    sections = [Section("Before", [Paragraph("x" * 100_000)]), Section("Figures", [Image(failing_figure)])]
    with pytest.raises(RuntimeError, match="renderer crashed"):
        write_report(target, title="t", sections=sections)
    (during,) = seen
    temps = [name for name in during if name.startswith(".report.html.") and name.endswith(".tmp")]
    assert len(temps) == 1 and len(during) == 1 + (previous is not None)
    after = sorted(p.name for p in tmp_path.iterdir())
    if previous is None:
        assert after == []  # no target, no temporary file
    else:
        assert after == ["report.html"] and target.read_text(encoding="utf-8") == previous


def test_bad_blocks_are_named_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="PNG signature"):
        write_report(tmp_path / "r.html", title="t", sections=[Section("s", [Image(b"GIF89a...")])])
    with pytest.raises(TypeError, match="unknown report block str"):
        render_report(title="t", sections=[Section("s", ["plain string"])])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="holds must be True, False or None"):
        render_report(title="t", sections=[Section("s", [ClaimsTable([{"claim": "c", "holds": "yes",
                                                                       "evidence": "e"}])])])
    with pytest.raises(ValueError, match="verdict 'holds' disagrees with holds = False"):
        render_report(title="t", sections=[Section("s", [ClaimsTable([{"claim": "c", "holds": False,
                                                                       "verdict": "holds", "evidence": "e"}])])])
    with pytest.raises(ValueError, match="row 0 has 1 values"):
        render_report(title="t", sections=[Section("s", [Table(header=["a", "b"], rows=[[1]])])])
    with pytest.raises(TypeError):
        write_report(tmp_path / "r.html", title="t", sections=[], theme="dark")  # type: ignore[call-arg]
    assert list(tmp_path.iterdir()) == []


def test_explicit_figure_numbers_keep_the_paper_numbering() -> None:
    text = render_report(title="t", sections=[Section("s", [
        Image(png_bytes(), caption="SMC", number="2"), Image(png_bytes(), caption="extra"),
        Image(png_bytes(), caption="FPD", number="4")])])
    captions = [data for stack, data in parse(text).text if stack and stack[-1] == "figcaption"]
    assert captions == ["Figure 2. SMC", "Figure 1. extra", "Figure 4. FPD"]
