"""The design history: every design choice made after a result was seen (``data/design_history.toml``).

One source: the file is read here for the run's ``metrics.json`` (``design_history``) and rendered into
``docs/controllers.md`` by ``docs/generate_results.py``; a test compares the two (issue 22 item 5).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import Any

from stablefuzzy.errors import ParameterError

__all__ = ["FIELDS", "design_history", "history_table"]

#: Keys of every entry, in table order.
FIELDS = ("date", "commit", "changed", "why", "seen", "moved")


def design_history() -> list[dict[str, str]]:
    """The entries of ``data/design_history.toml``, oldest first; ParameterError naming the entry and key when
    one is incomplete."""
    text = resources.files("stablefuzzy").joinpath("data/design_history.toml").read_text(encoding="utf-8")
    entries: list[dict[str, Any]] = tomllib.loads(text).get("choice", [])
    for i, e in enumerate(entries):
        missing = [k for k in FIELDS if not isinstance(e.get(k), str) or not e[k].strip()]
        if missing:
            raise ParameterError(f"data/design_history.toml: choice[{i}] needs a non-empty {missing[0]!r}")
    return [{k: e[k] for k in FIELDS} for e in entries]


def history_table(entries: list[dict[str, str]]) -> str:
    """The Markdown table of ``entries`` (docs/controllers.md's "Design history")."""
    rows = ["| date | commit | what changed | why | result seen | verdicts moved |", "|---|---|---|---|---|---|"]
    for e in entries:
        rows.append("| " + " | ".join(e[k].replace("|", "\\|") for k in FIELDS) + " |")
    return "\n".join(rows)
