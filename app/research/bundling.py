"""An export bundle: every dataset as CSV, its `datapackage.json`, the data dictionary (JSON and
Markdown) and each session's MCAP recording, in one zip; served by GET /api/export/bundle and
written by `insitu research bundle`.

Rows are written to the zip as they stream from the database, so memory stays flat however
large the study.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import zipfile
from pathlib import Path

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.research import datapackage, recording
from app.research.datapackage import DATASETS
from app.research.export import Filters, csv_lines, rows


async def write_bundle(
    sessionmaker: async_sessionmaker[AsyncSession], filters: Filters, path: Path
) -> None:
    """The bundle of the rows the filters choose, written to `path`."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, dataset in DATASETS.items():
            with archive.open(f"{name}.csv", "w") as member:
                records = rows(sessionmaker, dataset, filters)
                async for chunk in csv_lines(records, list(dataset.columns)):
                    member.write(chunk.encode())
        # One MCAP recording per session the filters chose (Foxglove opens them).
        async for row in rows(sessionmaker, DATASETS["sessions"], filters):
            with tempfile.TemporaryFile() as spool:  # MCAP seeks back; a zip member cannot
                await recording.write_session(sessionmaker, row["session_id"], spool)
                spool.seek(0)
                with archive.open(f"recordings/session-{row['session_id']}.mcap", "w") as member:
                    shutil.copyfileobj(spool, member)
        dictionary = {name: d.columns for name, d in DATASETS.items()}
        chosen = {k: str(v) for k, v in vars(filters).items() if v is not None}
        package = datapackage.descriptor(chosen)
        archive.writestr("datapackage.json", json.dumps(package, indent=2))
        archive.writestr("dictionary.json", json.dumps(dictionary, indent=2))
        archive.writestr("README.md", _readme(dictionary, filters))


def _readme(dictionary: dict[str, dict[str, str]], filters: Filters) -> str:
    lines = ["# insitu export", "", "Participants appear by code only; names are scrubbed.", ""]
    lines += [
        "A text cell that starts with =, +, - or @ (a formula to a spreadsheet) is written with",
        "an apostrophe before it ('-P01); `load_bundle` takes it off (docs/research.md).",
        "",
    ]
    lines += [
        "`datapackage.json` describes every CSV (Frictionless Table Schema: types, units,",
        "allowed values, primary and foreign keys); `app.research.load_bundle` reads it into",
        "pandas DataFrames with those types.",
        "",
    ]
    lines += [
        "`recordings/session-<id>.mcap`: each session's log as an MCAP recording (Foxglove",
        "opens it): a channel per kind of event, at the log's times.",
        "",
    ]
    chosen = {k: v for k, v in vars(filters).items() if v is not None}
    lines += [f"Filters: {chosen or 'none'}", ""]
    for name, columns in dictionary.items():
        lines += [f"## {name}.csv", "", "| column | meaning |", "|---|---|"]
        lines += [f"| `{column}` | {meaning} |" for column, meaning in columns.items()]
        lines.append("")
    return "\n".join(lines)
