"""A self-contained HTML report: one file, images embedded, no network.

A report is a title and a sequence of :class:`Section`; a section is a heading and blocks — :class:`Heading`,
:class:`Paragraph`, :class:`Preformatted`, :class:`Table`, :class:`Image` and :class:`ClaimsTable`. Build them and
call :func:`write_report` (or :func:`render_report` for the text)::

    write_report("results/report.html", title="stablefuzzy run", sections=[
        Section("Metrics", [Table(rows=[{"controller": "fpd", "rms_error_deg": 0.123}])]),
        Section("Figures", [Image(fig, caption="Steer angle, error and voltage")]),
        Section("Claims", [ClaimsTable([{"claim": "FPD ≈ FSMC", "holds": True, "evidence": "…"}])]),
    ])

Guarantees: every piece of text is escaped with :func:`html.escape` (a caption cannot inject markup); images are
PNG ``data:image/png;base64,…`` URIs; the only links are in-page anchors; the CSS is inline; the output contains
no timestamp, so the same inputs give the same file. The file is written atomically: the text goes to a temporary
file in the target's directory, which replaces the target (``os.replace``) only once complete, so an exception
(or a kill) while rendering leaves any previous report untouched and never a partial one. An exception removes
the temporary file; a ``SIGKILL`` may leave a hidden ``.<name>.*.tmp`` beside the target.
"""

from __future__ import annotations

import base64
import html
import io
import math
import numbers
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from stablefuzzy._atomic import atomic_write

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "PNG_SIGNATURE",
    "VERDICTS",
    "Claim",
    "ClaimsTable",
    "Heading",
    "Image",
    "Paragraph",
    "Preformatted",
    "Section",
    "Table",
    "format_number",
    "render_report",
    "write_report",
]

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
"""The eight bytes every PNG file starts with."""


# ----------------------------------------------------------------------------------------------------------- blocks
@dataclass(frozen=True, slots=True)
class Heading:
    """A sub-heading inside a section; ``level`` 3 to 6 (the report title is h1, sections are h2)."""

    text: str
    level: int = 3

    def __post_init__(self) -> None:
        if isinstance(self.level, bool) or self.level not in (3, 4, 5, 6):
            raise ValueError(f"Heading.level must be 3, 4, 5 or 6, got {self.level!r}")


@dataclass(frozen=True, slots=True)
class Paragraph:
    """Plain text (escaped; no markup). Blank lines separate paragraphs."""

    text: str


@dataclass(frozen=True, slots=True)
class Preformatted:
    """Text shown verbatim in a monospace block (a configuration, a console table)."""

    text: str


@dataclass(frozen=True, slots=True)
class Table:
    """A table of values.

    Attributes
    ----------
    rows : sequence of mapping, or sequence of sequence
        Mappings (column → value; columns are the union of keys in first-seen order unless ``header`` is given,
        missing cells are blank) or, with ``header``, sequences of ``len(header)`` values.
    header : sequence of str, optional
        Column names.
    caption : str
        Shown above the table, numbered ("Table n.").
    digits : int
        Significant digits of real numbers (see :func:`format_number`), ≥ 1.
    """

    rows: Sequence[Mapping[str, object]] | Sequence[Sequence[object]]
    header: Sequence[str] | None = None
    caption: str = ""
    digits: int = 4

    def __post_init__(self) -> None:
        if isinstance(self.digits, bool) or not isinstance(self.digits, int) or self.digits < 1:
            raise ValueError(f"Table.digits must be an integer ≥ 1, got {self.digits!r}")


FigureSource = Union["Figure", bytes, Callable[[], Union["Figure", bytes]]]


@dataclass(frozen=True, slots=True)
class Image:
    """A figure, embedded as a PNG data URI.

    Attributes
    ----------
    source : matplotlib.figure.Figure, bytes or callable
        A figure (saved as PNG at ``dpi``; not closed), PNG bytes, or a zero-argument callable returning either,
        called while the report is written (so large figures need not all live at once).
    caption : str
        Shown below the image, numbered ("Figure n.", or "Figure ``number``." when given).
    number : str
        The figure's label, e.g. the paper's figure number ("2"); empty: the next of the report's own count.
    alt : str
        Alternative text; default the caption.
    dpi : int
        Resolution for a matplotlib figure [dots per inch].
    """

    source: FigureSource
    caption: str = ""
    number: str = ""
    alt: str = ""
    dpi: int = 120


VERDICTS = ("holds", "does not hold", "inconclusive", "depends on the design")
"""The three verdicts of a claim judged on an interval (``stablefuzzy.app.experiments.claims``), and the fourth of a
claim judged across a design grid that holds at some designs and not at others (``…experiments.design_grid``)."""


@dataclass(frozen=True, slots=True)
class Claim:
    """One claim of the paper tested by a run.

    Attributes
    ----------
    claim : str
        What the paper says.
    holds : bool or None
        True, False, or None (inconclusive, or depends on the design).
    evidence : str
        The numbers behind the verdict, in words.
    verdict : str
        One of :data:`VERDICTS`; default from ``holds``.
    statistic : float, optional
        The statistic judged.
    ci : (float, float), optional
        Its interval.
    band : (float, float), optional
        Where the statistic must lie for the claim to hold (±∞ or None for an open end).
    n_plants : int, optional
        Plants behind the statistic.
    effect : Mapping, optional
        An effect size the claim also needs: ``statistic``, ``ci``, ``band`` (and ``verdict``, ``what``).
    design_grid : sequence of Mapping, optional
        The claim's verdict at each design of a grid (shown in a table of its own, not in this one).
    verdict_at_design : str, optional
        The verdict at the run's own design, where ``verdict`` is the grid's.
    """

    claim: str
    holds: bool | None
    evidence: str
    verdict: str = ""
    statistic: float | None = None
    ci: tuple[float | None, float | None] | None = None
    band: tuple[float | None, float | None] | None = None
    n_plants: int | None = None
    effect: Mapping[str, Any] | None = None
    design_grid: Sequence[Mapping[str, Any]] | None = None
    verdict_at_design: str | None = None

    def __post_init__(self) -> None:
        if self.holds is not None and not isinstance(self.holds, bool | np.bool_):
            raise ValueError(f"Claim {self.claim!r}: holds must be True, False or None, got {self.holds!r}")
        implied = {True: "holds", False: "does not hold", None: "inconclusive"}[None if self.holds is None
                                                                                 else bool(self.holds)]
        if not self.verdict:
            object.__setattr__(self, "verdict", implied)
        elif self.verdict not in VERDICTS or (self.verdict != implied and not (
                self.holds is None and self.verdict == "depends on the design")):
            raise ValueError(f"Claim {self.claim!r}: verdict {self.verdict!r} disagrees with holds = {self.holds!r}")


@dataclass(frozen=True, slots=True)
class ClaimsTable:
    """The claims table: claim, verdict, statistic with its interval, band, plants, evidence.

    ``claims`` are :class:`Claim` objects or mappings with the keys ``claim``, ``holds`` and ``evidence`` and
    optionally ``verdict``, ``statistic``, ``ci``, ``band``, ``n_plants`` (the ``claims`` entries of
    ``metrics.json``).
    """

    claims: Sequence[Claim | Mapping[str, object]]
    caption: str = ""


Block = Heading | Paragraph | Preformatted | Table | Image | ClaimsTable


@dataclass(frozen=True, slots=True)
class Section:
    """A numbered part of the report: an h2 ``heading`` and its ``blocks``, listed in the table of contents."""

    heading: str
    blocks: Sequence[Block] = ()


# ------------------------------------------------------------------------------------------------------- formatting
def format_number(value: object, *, digits: int = 4) -> str:
    """Text of a table cell.

    Booleans → ``yes``/``no``; integers in full; real numbers with ``digits`` significant digits, fixed-point for
    1e-3 ≤ |x| < 1e6 (``0.1235``, ``12346``) and scientific otherwise (``1.235e-05``), ``0`` for zero, ``NaN``,
    ``∞``, ``−∞``; ``None`` → ``—``; anything else → ``str``. The result is not yet escaped.
    """
    if value is None:
        return "—"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        x = float(value)
        if math.isnan(x):
            return "NaN"
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
        if x == 0:
            return "0"
        if 1e-3 <= abs(x) < 1e6:
            decimals = max(0, digits - 1 - math.floor(math.log10(abs(x))))
            return f"{x:.{decimals}f}"
        return f"{x:.{digits - 1}e}"
    return str(value)


def _esc(text: object) -> str:
    return html.escape(str(text), quote=True)


def _png(source: FigureSource, dpi: int) -> bytes:
    if callable(source) and not hasattr(source, "savefig"):
        source = source()
    if hasattr(source, "savefig"):
        buffer = io.BytesIO()
        source.savefig(buffer, format="png", dpi=dpi)
        source = buffer.getvalue()
    if not isinstance(source, bytes | bytearray) or not bytes(source[:8]) == PNG_SIGNATURE:
        raise ValueError(
            f"Image.source must be a matplotlib Figure or PNG bytes, got {type(source).__name__}"
            + (" without the PNG signature" if isinstance(source, bytes | bytearray) else "")
        )
    return bytes(source)


# -------------------------------------------------------------------------------------------------------- rendering
_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; max-width: 68rem; margin: 2rem auto;
       padding: 0 1rem; color: #1f2328; line-height: 1.5; }
h1 { border-bottom: 2px solid #d0d7de; padding-bottom: .3rem; }
h2 { border-bottom: 1px solid #d0d7de; padding-bottom: .2rem; margin-top: 2.5rem; }
nav ol { columns: 2; }
div.scroll { overflow-x: auto; max-width: 100%; margin: 1rem 0; }
table { border-collapse: collapse; font-size: .92rem; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: .3rem 0; }
th, td { border: 1px solid #d0d7de; padding: .25rem .6rem; vertical-align: top; }
td { overflow-wrap: anywhere; }
td.evidence { min-width: 18rem; }
table.claims td:first-child { min-width: 12rem; }
th { background: #f6f8fa; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.holds { background: #dafbe1; color: #116329; font-weight: 700; white-space: nowrap; }
td.fails { background: #ffebe9; color: #a40e26; font-weight: 700; white-space: nowrap; }
td.unsure { background: #fff8c5; color: #7d4e00; font-weight: 700; white-space: nowrap; }
figure { margin: 1.5rem 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #d0d7de; }
figcaption { font-size: .92rem; color: #57606a; margin-top: .3rem; }
pre { background: #f6f8fa; padding: .8rem; overflow-x: auto; font-size: .85rem; }
@media (max-width: 40rem) { nav ol { columns: 1; } body { margin: 1rem auto; } }
"""


class _Counter:
    __slots__ = ("figures", "tables")

    def __init__(self) -> None:
        self.figures = 0
        self.tables = 0


def _table_rows(table: Table) -> tuple[list[str], list[list[object]]]:
    rows = list(table.rows)
    if table.header is None:
        if not all(isinstance(r, Mapping) for r in rows):
            raise ValueError("Table: rows must be mappings unless a header is given")
        header: list[str] = []
        maps = [r for r in rows if isinstance(r, Mapping)]
        for m in maps:
            header.extend(str(k) for k in m if str(k) not in header)
        return header, [[m.get(h) for h in header] for m in maps]
    header = [str(h) for h in table.header]
    cells: list[list[object]] = []
    for i, row in enumerate(rows):
        if isinstance(row, Mapping):
            cells.append([row.get(h) for h in header])
            continue
        values = list(row)
        if isinstance(row, str) or len(values) != len(header):
            raise ValueError(f"Table: row {i} has {len(values)} values, the header has {len(header)}")
        cells.append(values)
    return header, cells


def _render_table(table: Table, count: _Counter) -> str:
    header, cells = _table_rows(table)
    count.tables += 1
    out = ['<div class="scroll"><table>']
    if table.caption:
        out.append(f"<caption>Table {count.tables}. {_esc(table.caption)}</caption>")
    out.append("<thead><tr>" + "".join(f"<th>{_esc(h)}</th>" for h in header) + "</tr></thead><tbody>")
    for row in cells:
        tds = []
        for value in row:
            numeric = isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)
            cls = ' class="num"' if numeric else ""
            tds.append(f"<td{cls}>{_esc(format_number(value, digits=table.digits))}</td>")
        out.append("<tr>" + "".join(tds) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


_CLAIM_KEYS = {"claim", "holds", "evidence", "verdict", "statistic", "ci", "band", "n_plants", "effect",
               "design_grid", "verdict_at_design"}


def _claim(item: Claim | Mapping[str, object], index: int) -> Claim:
    if isinstance(item, Claim):
        return item
    if not isinstance(item, Mapping) or not {"claim", "holds", "evidence"} <= set(item) <= _CLAIM_KEYS:
        raise ValueError(f"claims[{index}] must be a Claim or a mapping with keys claim, holds, evidence (and "
                         f"optionally verdict, statistic, ci, band, n_plants, effect, design_grid, "
                         f"verdict_at_design): {item!r}")
    return Claim(**{k: (tuple(v) if k in ("ci", "band") and v is not None else v)  # type: ignore[arg-type]
                    for k, v in item.items()})


def _bound(x: float | None, *, low: bool) -> str:
    if x is None or (isinstance(x, float) and math.isinf(x)):
        return "−∞" if low else "∞"
    return format_number(x, digits=3)


def _render_claims(block: ClaimsTable, count: _Counter) -> str:
    claims = [_claim(c, i) for i, c in enumerate(block.claims)]
    count.tables += 1
    out = ['<div class="scroll"><table class="claims">']
    if block.caption:
        out.append(f"<caption>Table {count.tables}. {_esc(block.caption)}</caption>")
    out.append("<thead><tr><th>Claim</th><th>Verdict</th><th>Statistic [interval]</th><th>Band</th>"
               "<th>Plants</th><th>Evidence</th></tr></thead><tbody>")
    marks = {"holds": ("holds", "✔ holds"), "does not hold": ("fails", "✘ does not hold"),
             "inconclusive": ("unsure", "? inconclusive"),
             "depends on the design": ("unsure", "⇄ depends on the design")}
    for c in claims:
        cls, text = marks[c.verdict]
        stat = "—" if c.statistic is None or math.isnan(c.statistic) else format_number(c.statistic, digits=3)
        if c.ci is not None and c.ci[0] is not None and c.ci[1] is not None and not any(
                isinstance(x, float) and math.isnan(x) for x in c.ci):
            stat += f" [{format_number(c.ci[0], digits=3)}, {format_number(c.ci[1], digits=3)}]"
        band = "—" if c.band is None else f"[{_bound(c.band[0], low=True)}, {_bound(c.band[1], low=False)}]"
        if c.effect is not None:
            e, (lo, hi), (b_lo, b_hi) = c.effect["statistic"], c.effect["ci"], c.effect["band"]
            if not math.isnan(e):
                stat += (f"; effect {format_number(e, digits=3)} [{format_number(lo, digits=3)}, "
                         f"{format_number(hi, digits=3)}]")
            band += f"; effect [{_bound(b_lo, low=True)}, {_bound(b_hi, low=False)}]"
        plants = "—" if c.n_plants is None else str(c.n_plants)
        out.append(f'<tr><td>{_esc(c.claim)}</td><td class="{cls}">{text}</td><td class="num">{_esc(stat)}</td>'
                   f'<td class="num">{_esc(band)}</td><td class="num">{plants}</td>'
                   f'<td class="evidence">{_esc(c.evidence)}</td></tr>')
    out.append("</tbody></table></div>")
    return "\n".join(out)


def _render_image(block: Image, count: _Counter) -> str:
    data = base64.b64encode(_png(block.source, block.dpi)).decode("ascii")
    if block.number:
        label = block.number
    else:
        count.figures += 1
        label = str(count.figures)
    alt = block.alt or block.caption or f"Figure {label}"
    caption = f"<figcaption>Figure {_esc(label)}. {_esc(block.caption)}</figcaption>" if block.caption else ""
    return f'<figure><img src="data:image/png;base64,{data}" alt="{_esc(alt)}">{caption}</figure>'


def _render_block(block: Block, count: _Counter) -> str:
    if isinstance(block, Heading):
        return f"<h{block.level}>{_esc(block.text)}</h{block.level}>"
    if isinstance(block, Paragraph):
        parts = [p.strip() for p in block.text.split("\n\n") if p.strip()]
        return "\n".join(f"<p>{_esc(p)}</p>" for p in parts)
    if isinstance(block, Preformatted):
        return f"<pre>{_esc(block.text)}</pre>"
    if isinstance(block, Table):
        return _render_table(block, count)
    if isinstance(block, ClaimsTable):
        return _render_claims(block, count)
    if isinstance(block, Image):
        return _render_image(block, count)
    raise TypeError(f"unknown report block {type(block).__name__}: expected one of {[b.__name__ for b in _BLOCKS]}")


_BLOCKS = (Heading, Paragraph, Preformatted, Table, Image, ClaimsTable)


def _chunks(title: str, sections: Sequence[Section], subtitle: str) -> Iterator[str]:
    if not isinstance(title, str) or not title.strip():
        raise ValueError(f"title must be a non-empty string, got {title!r}")
    sections = list(sections)
    for i, section in enumerate(sections):
        if not isinstance(section, Section):
            raise TypeError(f"sections[{i}] must be a Section, got {type(section).__name__}")
    yield (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{_esc(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
    )
    yield f"<header><h1>{_esc(title)}</h1>" + (f"<p>{_esc(subtitle)}</p>" if subtitle else "") + "</header>\n"
    if len(sections) > 1:
        items = "".join(f'<li><a href="#section-{i + 1}">{_esc(s.heading)}</a></li>' for i, s in enumerate(sections))
        yield f"<nav><h2>Contents</h2><ol>{items}</ol></nav>\n"
    count = _Counter()
    for i, section in enumerate(sections):
        yield f'<section id="section-{i + 1}">\n<h2>{_esc(section.heading)}</h2>\n'
        for block in section.blocks:
            yield _render_block(block, count) + "\n"
        yield "</section>\n"
    yield "</body>\n</html>\n"


def render_report(*, title: str, sections: Sequence[Section], subtitle: str = "") -> str:
    """The report as HTML text (see :func:`write_report`)."""
    return "".join(_chunks(title, sections, subtitle))


def write_report(path: str | os.PathLike[str], *, title: str, sections: Sequence[Section], subtitle: str = "") -> Path:
    """Write a self-contained HTML report, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Target file; its directory must exist. An existing file is replaced only once the new one is complete.
    title : str
        The page title and h1 (non-empty).
    sections : sequence of Section
        The report's parts, in order; with more than one, a table of contents links them.
    subtitle : str
        A line under the title (e.g. the version and configuration file).

    Returns
    -------
    pathlib.Path
        The written file (UTF-8, mode 0644).

    Raises
    ------
    ValueError, TypeError
        A malformed block (the message names it); an exception from an :class:`Image` callable propagates. In
        every case the target is left as it was and the temporary file is removed.
    """
    target = Path(path)
    with atomic_write(target) as fh:
        for chunk in _chunks(title, sections, subtitle):
            fh.write(chunk)
    return target
