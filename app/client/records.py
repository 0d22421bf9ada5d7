"""The Python client's HTTP side for a study script: participants enrolled and updated, a study
made, a kiosk paired, exports, bundles and recordings downloaded (docs/client.md)."""

from __future__ import annotations

import json
from datetime import datetime
from pathlib import Path
from typing import Any

import httpx

TIMEOUT_S = 10.0  # for one HTTP request
DOWNLOAD_TIMEOUT_S = 600.0  # a study's bundle streams for minutes on a large database
Record = dict[str, Any]  # a participant, a study, an export's row: times as datetimes


def _dated(record: dict[str, Any]) -> Record:
    """A record with its times (`at`, `*_at`) as datetimes."""
    for key, value in record.items():
        if (key == "at" or key.endswith("_at")) and isinstance(value, str) and value:
            record[key] = datetime.fromisoformat(value)
    return record


class StudyRecords:
    """HTTP methods of AsyncClient: signed in as its staff token."""

    url: str
    token: str | None
    _http: httpx.AsyncClient

    # -- a study's records, over HTTP (httpx.HTTPStatusError if refused: its body says why) ----

    async def _request(
        self, method: str, path: str, *, wait_s: float = TIMEOUT_S, **options: Any
    ) -> httpx.Response:
        headers = {} if self.token is None else {"Authorization": f"Bearer {self.token}"}
        answer = await self._http.request(
            method, f"{self.url}{path}", headers=headers, timeout=wait_s, **options
        )
        answer.raise_for_status()
        return answer

    async def enrol(self, code: str, display_name: str, icon: str, **record: Any) -> Record:
        """A new participant: their code, name, icon and Table III's static record (the eight
        0-1 traits and `resting_heart_rate`); the participant as stored, with its `id`."""
        body = {"code": code, "display_name": display_name, "icon": icon, **record}
        return _dated((await self._request("POST", "/api/participants", json=body)).json())

    async def update_participant(self, participant_id: int, **fields: Any) -> Record:
        """Change some of a participant's fields (the others stay); the participant now."""
        path = f"/api/participants/{participant_id}"
        return _dated((await self._request("PATCH", path, json=fields)).json())

    async def participant(self, participant_id: int) -> Record:
        return _dated((await self._request("GET", f"/api/participants/{participant_id}")).json())

    async def create_study(self, name: str, description: str = "") -> Record:
        """A study (researcher or admin); its `id`, name, description, `created_at`."""
        body = {"name": name, "description": description}
        return _dated((await self._request("POST", "/api/studies", json=body)).json())

    async def enrol_in_study(self, study_id: int, participant_id: int, **schedule: Any) -> Any:
        """Put a participant in a study: paper 000's protocol (the default) or a `schedule`."""
        path = f"/api/studies/{study_id}/participants/{participant_id}"
        return (await self._request("PUT", path, json=schedule)).json()

    async def pair(self, name: str, *, role: str = "kiosk") -> Record:
        """Pair a kiosk (or a robot page) in one step, as staff typing the code on it would:
        its `name`, `role` and `token` (give the token to `AsyncClient(url, device_token=...)`).
        Sensors are added with `insitu device add`, which prints their token."""
        issued = await self._request(
            "POST", "/api/devices/pairing", json={"name": name, "role": role}
        )
        code = issued.json()["code"]
        paired = await self._http.post(f"{self.url}/api/devices/pair", json={"code": code})
        paired.raise_for_status()
        return dict(paired.json())

    async def export(self, dataset: str, **filters: Any) -> list[Record]:
        """One export dataset's rows (`sessions`, `events`, ..., docs/research.md), with times
        as datetimes; `filters`: participant, condition, since, until, study."""
        params = {"format": "jsonl", **{k: v for k, v in filters.items() if v is not None}}
        answer = await self._request(
            "GET", f"/api/export/{dataset}", params=params, wait_s=DOWNLOAD_TIMEOUT_S
        )
        return [_dated(json.loads(line)) for line in answer.text.splitlines() if line]

    async def download_bundle(self, path: str | Path, **filters: Any) -> Path:
        """The research bundle (every dataset, datapackage.json, the recordings) into `path`."""
        params = {k: v for k, v in filters.items() if v is not None}
        return await self._download("/api/export/bundle", Path(path), params)

    async def download_recording(self, session_id: int, path: str | Path) -> Path:
        """One session's MCAP recording into `path` (Foxglove opens it)."""
        return await self._download(f"/api/export/sessions/{session_id}/mcap", Path(path), {})

    async def _download(self, where: str, path: Path, params: dict[str, Any]) -> Path:
        headers = {} if self.token is None else {"Authorization": f"Bearer {self.token}"}
        request = self._http.stream(
            "GET", f"{self.url}{where}", params=params, headers=headers, timeout=DOWNLOAD_TIMEOUT_S
        )
        async with request as answer:
            answer.raise_for_status()
            with path.open("wb") as output:
                async for chunk in answer.aiter_bytes():
                    output.write(chunk)
        return path
