"""CSV cells a spreadsheet will not run: a text cell that starts with `=`, `+`, `-` or `@` (or a
tab or carriage return, which some spreadsheets skip before one) is a formula to Excel,
LibreOffice and Google Sheets (OWASP's "CSV injection"). Such a cell is written with an
apostrophe before it, which those spreadsheets show as text and do not display; numbers are
never touched (a reward of -1 stays -1). `app.research.load_bundle` takes the apostrophe off
again, and `unescape` does it for any other reader (docs/research.md, "Formula cells").
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
MARK = "'"


def escape(value: Any) -> Any:
    """The cell as a CSV writer should write it."""
    if isinstance(value, str) and value.startswith(FORMULA_STARTS):
        return MARK + value
    return value


def unescape(text: str) -> str:
    """The cell as it was before `escape` (a leading apostrophe before a formula start)."""
    if text.startswith(MARK) and text[1:2] != "" and text[1:].startswith(FORMULA_STARTS):
        return text[1:]
    return text


def escape_row(row: Mapping[str, Any]) -> dict[str, Any]:
    return {key: escape(value) for key, value in row.items()}
