"""`load_bundle(path)`: an export bundle (the zip, or the folder it was unpacked into) as pandas
DataFrames, one per dataset, each column typed from the bundle's `datapackage.json`.

Table Schema type to dtype: integer to nullable `Int64`, number to `float64` (empty is NaN),
boolean to nullable `boolean`, string to `string`, a string with allowed values to a
`category` with those values in the schema's order (so a count per category keeps the ones that
never happened), datetime to `datetime64` in UTC, object and array (JSON) to Python dicts and
lists. pandas is an optional extra (`pip install 'insitu[analysis]'`).
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from app.kit import cells

if TYPE_CHECKING:
    import pandas as pd


def _reader(path: Path) -> Callable[[str], bytes]:
    if path.is_dir():
        return lambda name: (path / name).read_bytes()
    archive = zipfile.ZipFile(path)
    return archive.read


def _json(text: Any) -> Any:
    return None if text is None or text == "" else json.loads(text)


def _typed(frame: pd.DataFrame, fields: list[dict[str, Any]]) -> pd.DataFrame:
    import pandas as pd

    for f in fields:
        name, kind = f["name"], f["type"]
        column = frame[name]
        allowed = (f.get("constraints") or {}).get("enum")
        if kind == "integer":
            frame[name] = pd.to_numeric(column).astype("Int64")
        elif kind == "number":
            frame[name] = pd.to_numeric(column).astype("float64")
        elif kind == "boolean":
            values = column.map({"True": True, "true": True, "False": False, "false": False})
            frame[name] = values.astype("boolean")
        elif kind == "datetime":
            frame[name] = pd.to_datetime(column, utc=True, format="ISO8601")
        elif kind in ("object", "array"):
            frame[name] = column.map(_json).astype(object)
        elif allowed:
            frame[name] = pd.Categorical(column.map(_text), categories=allowed)
        else:
            frame[name] = column.map(_text).astype("string")
    return frame


def _text(cell: Any) -> Any:
    """A text cell as it was before the export kept spreadsheets from running it."""
    return cells.unescape(cell) if isinstance(cell, str) else cell


def load_bundle(path: str | Path) -> dict[str, pd.DataFrame]:
    """Every dataset of the bundle, by name, typed as its datapackage.json says."""
    import pandas as pd

    read = _reader(Path(path))
    package = json.loads(read("datapackage.json"))
    frames: dict[str, pd.DataFrame] = {}
    for resource in package["resources"]:
        fields = resource["schema"]["fields"]
        raw = pd.read_csv(
            io.BytesIO(read(resource["path"])),
            dtype=str,  # every cell as text first; the schema decides its type
            keep_default_na=False,
            na_values=[""],
        )
        raw = raw.astype(object).where(raw.notna(), None)
        frames[resource["name"]] = _typed(raw, fields)
    return frames


__all__ = ["load_bundle"]
