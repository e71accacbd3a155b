"""The design history (issue 22 item 5): one file, read by the run, rendered into the doc — never apart."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from stablefuzzy.app import history
from stablefuzzy.errors import ParameterError

DOC = Path(__file__).resolve().parents[2] / "docs" / "controllers.md"


def test_the_doc_lists_exactly_the_file() -> None:
    """docs/controllers.md's table between the history markers is the file's entries rendered, row for row."""
    entries = history.design_history()
    assert len(entries) >= 5 and all(e["commit"] for e in entries)
    block = re.search(r"<!-- results:history -->\n(.*?)<!-- /results:history -->", DOC.read_text(encoding="utf-8"),
                      re.S)
    assert block is not None
    rows = [r for r in block.group(1).splitlines() if r.startswith("| 20")]
    assert len(rows) == len(entries)
    for row, e in zip(rows, entries, strict=True):
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", row)[1:-1]]
        assert cells == [e[k] for k in history.FIELDS]


def test_the_entries_are_in_date_order_and_complete() -> None:
    dates = [e["date"] for e in history.design_history()]
    assert dates == sorted(dates)


def test_an_incomplete_entry_is_refused_naming_it(tmp_path, monkeypatch) -> None:
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "design_history.toml").write_text('[[choice]]\ndate = "2026-12-21"\ncommit = "x"\n')
    monkeypatch.setattr(history.resources, "files", lambda _pkg: tmp_path)
    with pytest.raises(ParameterError, match=r"choice\[0\] needs a non-empty 'changed'"):
        history.design_history()
