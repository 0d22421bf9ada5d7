"""JSON text out, for the wire and the event log: orjson, one encoder for both (issue 35).

A state event encoded by the standard library's `json` cost ~95 µs of the loop here, by orjson
~7 µs, and every tick encodes one for its tablets and one for the database. What changes in the
text: it is compact (no spaces) and UTF-8 (no `\\uXXXX` escapes for letters beyond ASCII), and a
NaN or infinity becomes `null`, where `json` wrote `NaN`, which no browser's `JSON.parse` reads.
Keys that are not strings become strings as `json` made them; numpy's scalars and arrays encode
as their numbers. Reading stays the standard library's: inbound frames keep their checks
(app/realtime/protocol.py, app/web/text.py).
"""

from __future__ import annotations

from typing import Any

import orjson

OPTIONS = orjson.OPT_NON_STR_KEYS | orjson.OPT_SERIALIZE_NUMPY


def dumps(value: Any) -> str:
    """`value` as compact JSON text."""
    return orjson.dumps(value, option=OPTIONS).decode()
