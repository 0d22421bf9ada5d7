"""Done when: a bundle exported from a simulated study validates with `frictionless validate`,
loads with the loader, and the Fig. 4 computed from the loaded frames equals the server's."""

from __future__ import annotations

import asyncio
import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import httpx
import pandas as pd
import pytest
from frictionless import Package

from app.auth.models import Role
from app.research import imports, load_bundle
from app.research.datapackage import DATASETS, descriptor
from app.scenarios.c25k.state import C25K_SCHEMA
from tests.research.conftest import LEARNED, SURVEY
from tests.research.test_export import get
from tests.sessions.live import running_server

DOC = Path(__file__).parents[2] / "docs" / "research.md"
FRICTIONLESS = Path(sys.executable).parent / "frictionless"
TIMEOUT_S = 6.0  # APP_SESSION__TIMEOUT_S: an unanswered suggestion runs after 6 s


async def _export(study_url: str, folder: Path) -> dict:
    """The simulated study's bundle, written to `folder`, and what its server says of it."""
    async with running_server(study_url) as server:
        researcher = await server.token(Role.RESEARCHER)
        headers = {"Authorization": f"Bearer {researcher}"}
        async with httpx.AsyncClient(base_url=server.url, timeout=300) as http:
            answer = await http.get("/api/export/bundle", headers=headers)
        assert answer.status_code == 200
        (folder / "bundle.zip").write_bytes(answer.content)
        fig4 = (await get(server, "/api/research/distributions", researcher)).json()
        fig5 = await get(server, "/api/research/distributions", researcher, by="participant")
        fisher = await get(server, "/api/research/compare", researcher, a="S001", b="S002")
        tutor = await get(server, "/api/research/tutor", researcher)
    return {"fig4": fig4, "fig5": fig5.json(), "fisher": fisher.json(), "tutor": tutor.json()}


def _script() -> str:
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    (script,) = [b for b in blocks if "load_bundle(" in b]
    return script


async def test_the_bundle_validates_loads_and_gives_the_servers_figures(
    study_url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    server = await _export(study_url, tmp_path)
    bundle = tmp_path / "bundle.zip"
    unpacked = tmp_path / "bundle"
    with zipfile.ZipFile(bundle) as archive:
        archive.extractall(unpacked)

    validated = await asyncio.to_thread(
        subprocess.run,
        [str(FRICTIONLESS), "validate", "datapackage.json"],
        cwd=unpacked,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert validated.returncode == 0, validated.stdout[-3000:]
    for name in DATASETS:
        assert re.search(rf"{name}\s.*VALID", validated.stdout), name

    frames = load_bundle(bundle)
    assert set(frames) == set(DATASETS)
    states, decisions = frames["states"], frames["decisions"]
    assert list(states.columns[-20:]) == list(C25K_SCHEMA.names)
    assert str(states["seq"].dtype) == "Int64" and str(states["heart_rate"].dtype) == "float64"
    assert isinstance(decisions["outcome"].dtype, pd.CategoricalDtype)
    assert str(frames["sessions"]["started_at"].dtype).endswith("UTC]")
    assert frames["instances"]["revoked"].dtype == "boolean"

    # Table III: heart rate / (2 x resting), capped at 1, from the columns of two datasets.
    people = frames["participants"][["participant_code", "resting_heart_rate"]]
    joined = states.merge(people, on="participant_code")
    expected = (joined["heart_rate_bpm"] / (2 * joined["resting_heart_rate"])).clip(upper=1)
    assert (expected - joined["heart_rate"]).abs().max() < 1e-12
    # A passively accepted suggestion is answered by the 6 s timeout.
    passive = decisions[decisions["outcome"] == "passive_accepted"]
    assert len(passive) > 0 and (passive["latency_s"] == TIMEOUT_S).all()
    assert decisions.loc[decisions["outcome"] == "initiated", "latency_s"].isna().all()
    # Every decision event is a row, with its Algorithm 1 reward.
    events = frames["events"]
    assert len(decisions) == (events["type"] == "decision").sum()
    assert set(decisions["reward"].dropna()) <= {-1, 0, 1}
    # The companion user's Q-values, Eq. 3 by hand (conftest), and their survey.
    ratings = frames["ratings"].set_index("activity", drop=False)
    for activity, q in LEARNED.items():
        assert ratings.loc[activity, "q_value"] == pytest.approx(q)
    assert ratings["survey_rating"].dropna().to_dict() == SURVEY
    assert len(ratings) == 15
    # The tutor's supports: one row per support event of its log.
    kinds = {"support_given", "support_declined", "support_rewarded"}
    assert len(frames["supports"]) == events["type"].isin(kinds).sum() > 0
    assert len(frames["puzzles"]) == (events["type"] == "puzzle_solved").sum() > 0

    # The tutor's pre/post analysis of the exported puzzles CSV: the server's own per session.
    with (unpacked / "puzzles.csv").open(newline="") as lines:
        imported = imports.tutor(imports.read_puzzles(lines))["sessions"]
    keys = ("session_id", "participant_code", "condition", "pre_s", "post_s", "improvement_s")
    assert [{k: s[k] for k in keys} for s in imported] == [
        {k: s[k] for k in keys} for s in server["tutor"]
    ]
    assert imported[0]["pre_s"] is not None and imported[0]["improvement_s"] is not None

    # docs/research.md's script, run as the page says, on this bundle.
    monkeypatch.setenv("INSITU_BUNDLE", str(bundle))
    namespace: dict = {"__name__": "__main__"}
    exec(compile(_script(), str(DOC), "exec"), namespace)
    fig4 = namespace["fig4"]
    groups = server["fig4"]["groups"]
    assert set(fig4.index) == set(groups) == {"supervised", "autonomous"}
    for condition, group in groups.items():
        for label, share in group["distribution"].items():
            found = fig4.loc[condition, label] if label in fig4.columns else 0.0
            assert found == pytest.approx(share, abs=1e-12), (condition, label)
    for code, group in server["fig5"]["groups"].items():
        assert namespace["by_person"].loc[code].to_dict() == {
            label: group["counts"].get(label, 0) for label in namespace["by_person"].columns
        }
    assert server["fisher"]["method"] == "Fisher-Freeman-Halton exact test"
    assert namespace["p"] == pytest.approx(server["fisher"]["p_value"], rel=1e-6)


def test_a_feature_out_of_range_fails_validation(tmp_path: Path) -> None:
    """The schema's constraints bite: a Table III feature of 1.5 is refused."""
    columns = list(DATASETS["states"].columns)
    row = {c: "" for c in columns} | {
        "session_id": "1",
        "participant_code": "S001",
        "seq": "1",
        "at": "2026-01-05T09:00:00",
        "heart_rate": "1.5",
    }
    package = descriptor({})
    package["resources"] = [r for r in package["resources"] if r["name"] == "states"]
    package["resources"][0]["schema"]["foreignKeys"] = []
    (tmp_path / "states.csv").write_text(
        ",".join(columns) + "\n" + ",".join(row[c] for c in columns) + "\n"
    )
    (tmp_path / "datapackage.json").write_text(json.dumps(package))
    report = Package(str(tmp_path / "datapackage.json")).validate()
    assert not report.valid
    (error,) = report.flatten(["type", "fieldName"])
    assert error == ["constraint-error", "heart_rate"]
