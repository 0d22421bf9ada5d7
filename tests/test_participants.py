"""Participant CRUD: staff only, invalid input named, duplicates refused, nothing half-written."""

from __future__ import annotations

import asyncio
from typing import Any

import httpx
import pytest
from fastapi import FastAPI

from app.auth.models import Role
from app.participants.icons import ICONS
from app.sessions.kinds import Condition
from app.sessions.models import Session
from app.settings import ROOT
from tests.conftest import sign_in


def participant(**overrides: Any) -> dict[str, Any]:
    data: dict[str, Any] = {
        "code": "T01",
        "display_name": "Robin",
        "icon": "fox",
        "extroversion": 0.6,
        "agreeableness": 0.7,
        "conscientiousness": 0.5,
        "emotional_stability": 0.4,
        "openness": 0.8,
        "activity_level": 0.3,
        "elaboration_self": 0.5,
        "elaboration_expert": 0.6,
        "resting_heart_rate": 65,
    }
    if "code" in overrides and "icon" not in overrides:
        # Another code, another picture: two of the same picture and initial are refused
        # (issue 33, item 12); codes that differ in one character get different pictures.
        data["icon"] = ICONS[sum(map(ord, overrides["code"])) % len(ICONS)]
    data.update(overrides)
    return data


def error_fields(answer: httpx.Response) -> list[str]:
    return [str(e["loc"][-1]) for e in answer.json()["detail"]]


@pytest.fixture
async def instructor(client: httpx.AsyncClient) -> dict[str, str]:
    return await sign_in(client, Role.INSTRUCTOR)


class TestCrud:
    async def test_create_read_list_update_delete(self, client: httpx.AsyncClient):
        instructor = await sign_in(client, Role.INSTRUCTOR)
        created = await client.post("/api/participants", json=participant(), headers=instructor)
        assert created.status_code == 201
        body = created.json()
        assert body["code"] == "T01"
        assert body["runs_completed"] == 0
        assert body["time_on_programme_s"] == 0
        assert body["average_speed_kmh"] is None

        pid = body["id"]
        read = await client.get(f"/api/participants/{pid}", headers=instructor)
        assert read.json()["openness"] == 0.8

        listed = await client.get("/api/participants", headers=instructor)
        assert [p["code"] for p in listed.json()] == ["T01"]

        patched = await client.patch(
            f"/api/participants/{pid}",
            json={"display_name": "Robin B.", "resting_heart_rate": 61},
            headers=instructor,
        )
        assert patched.status_code == 200
        assert patched.json()["display_name"] == "Robin B."
        assert patched.json()["resting_heart_rate"] == 61
        assert patched.json()["openness"] == 0.8  # untouched fields stay

        admin = await sign_in(client, Role.ADMIN)
        deleted = await client.delete(f"/api/participants/{pid}", headers=admin)
        assert deleted.status_code == 204
        gone = await client.get(f"/api/participants/{pid}", headers=instructor)
        assert gone.status_code == 404

    async def test_unknown_participant_is_404(self, client, instructor):
        assert (await client.get("/api/participants/999", headers=instructor)).status_code == 404


class TestRoles:
    async def test_anonymous_requests_get_401(self, client: httpx.AsyncClient):
        assert (await client.get("/api/participants")).status_code == 401
        assert (await client.post("/api/participants", json=participant())).status_code == 401
        assert (await client.get("/api/participants/1")).status_code == 401

    async def test_a_researcher_reads_but_cannot_create(self, client: httpx.AsyncClient):
        researcher = await sign_in(client, Role.RESEARCHER)
        assert (await client.get("/api/participants", headers=researcher)).status_code == 200
        answer = await client.post("/api/participants", json=participant(), headers=researcher)
        assert answer.status_code == 403

    async def test_only_an_admin_deletes(self, client, instructor):
        pid = (
            await client.post("/api/participants", json=participant(), headers=instructor)
        ).json()["id"]
        refused = await client.delete(f"/api/participants/{pid}", headers=instructor)
        assert refused.status_code == 403
        assert (await client.get(f"/api/participants/{pid}", headers=instructor)).status_code == 200


class TestBadInput:
    @pytest.mark.parametrize(
        ("field", "value"),
        [
            ("extroversion", 1.2),
            ("openness", -0.1),
            ("activity_level", "lots"),
            ("resting_heart_rate", 300),
            ("resting_heart_rate", 10),
            ("code", "has spaces"),
            ("code", ""),
            ("display_name", ""),
            ("icon", "<script>"),
        ],
    )
    async def test_an_invalid_field_is_422_naming_it(self, client, instructor, field, value):
        answer = await client.post(
            "/api/participants", json=participant(**{field: value}), headers=instructor
        )
        assert answer.status_code == 422
        assert error_fields(answer) == [field]

    async def test_a_missing_field_is_422_naming_it(self, client, instructor):
        data = participant()
        del data["agreeableness"]
        answer = await client.post("/api/participants", json=data, headers=instructor)
        assert answer.status_code == 422
        assert error_fields(answer) == ["agreeableness"]

    async def test_an_unknown_field_is_422(self, client, instructor):
        answer = await client.post(
            "/api/participants", json=participant(runs_completed=12), headers=instructor
        )
        assert answer.status_code == 422
        assert error_fields(answer) == ["runs_completed"]

    async def test_malformed_json_is_422(self, client, instructor):
        answer = await client.post(
            "/api/participants",
            content=b'{"code": "T01",',
            headers={**instructor, "Content-Type": "application/json"},
        )
        assert answer.status_code == 422

    async def test_setting_a_name_to_null_is_422_and_changes_nothing(self, client, instructor):
        pid = (
            await client.post("/api/participants", json=participant(), headers=instructor)
        ).json()["id"]
        answer = await client.patch(
            f"/api/participants/{pid}",
            json={"display_name": None, "openness": 0.1},
            headers=instructor,
        )
        assert answer.status_code == 422
        assert error_fields(answer) == ["display_name"]
        kept = (await client.get(f"/api/participants/{pid}", headers=instructor)).json()
        assert kept["display_name"] == "Robin"
        assert kept["openness"] == 0.8


class TestNotKnown:
    """Issue 33, item 12: a score or the resting heart rate may be "not known" (null)."""

    async def test_enrolment_takes_null_for_what_is_not_known(self, client, instructor):
        record = participant(resting_heart_rate=None, elaboration_self=None, openness=None)
        answer = await client.post("/api/participants", json=record, headers=instructor)
        assert answer.status_code == 201, answer.text
        body = answer.json()
        assert body["resting_heart_rate"] is None and body["elaboration_self"] is None
        assert body["openness"] is None and body["extroversion"] == 0.6

    async def test_a_known_score_can_become_not_known(self, client, instructor):
        pid = (
            await client.post("/api/participants", json=participant(), headers=instructor)
        ).json()["id"]
        answer = await client.patch(
            f"/api/participants/{pid}", json={"openness": None}, headers=instructor
        )
        assert answer.status_code == 200
        assert answer.json()["openness"] is None

    async def test_leaving_a_score_out_is_still_422(self, client, instructor):
        record = participant()
        del record["openness"]
        answer = await client.post("/api/participants", json=record, headers=instructor)
        assert answer.status_code == 422
        assert error_fields(answer) == ["openness"]


class TestKioskTiles:
    """Issue 33, item 12: the kiosk shows a picture and an initial, so no two people share both."""

    async def test_the_same_picture_and_initial_is_409_naming_who_has_it(self, client, instructor):
        assert (
            await client.post("/api/participants", json=participant(), headers=instructor)
        ).status_code == 201
        again = await client.post(
            "/api/participants",
            json=participant(code="T02", display_name="Rita", icon="fox"),
            headers=instructor,
        )
        assert again.status_code == 409
        assert again.json()["detail"] == (
            "participant T01 already has the fox with the initial R: the kiosk could not tell"
            " them apart, so pick another picture"
        )
        listed = (await client.get("/api/participants", headers=instructor)).json()
        assert [p["code"] for p in listed] == ["T01"]

    async def test_another_initial_or_picture_is_taken(self, client, instructor):
        for code, name, icon in (
            ("T01", "Robin", "fox"),
            ("T02", "Sam", "fox"),
            ("T03", "Rita", "owl"),
        ):
            answer = await client.post(
                "/api/participants",
                json=participant(code=code, display_name=name, icon=icon),
                headers=instructor,
            )
            assert answer.status_code == 201, answer.text

    async def test_changing_to_a_taken_picture_is_409_and_keeps_the_old(self, client, instructor):
        await client.post("/api/participants", json=participant(), headers=instructor)
        other = await client.post(
            "/api/participants",
            json=participant(code="T02", display_name="Rita", icon="owl"),
            headers=instructor,
        )
        pid = other.json()["id"]
        answer = await client.patch(
            f"/api/participants/{pid}", json={"icon": "fox"}, headers=instructor
        )
        assert answer.status_code == 409
        renamed = await client.patch(
            f"/api/participants/{pid}", json={"display_name": "Sam"}, headers=instructor
        )
        assert renamed.status_code == 200
        assert (
            await client.patch(f"/api/participants/{pid}", json={"icon": "fox"}, headers=instructor)
        ).status_code == 200


class TestConflicts:
    async def test_a_duplicate_code_is_409_and_nothing_is_written(self, client, instructor):
        assert (
            await client.post("/api/participants", json=participant(), headers=instructor)
        ).status_code == 201
        again = await client.post(
            "/api/participants", json=participant(display_name="Other"), headers=instructor
        )
        assert again.status_code == 409
        assert "T01" in again.json()["detail"]
        listed = (await client.get("/api/participants", headers=instructor)).json()
        assert [(p["code"], p["display_name"]) for p in listed] == [("T01", "Robin")]

    async def test_one_code_sent_at_once_is_one_201_and_the_rest_409(self, client, instructor):
        # each found the code free, then inserted it: the later ones were 500s on both databases
        answers = await asyncio.gather(
            *(
                client.post("/api/participants", json=participant(code="R9"), headers=instructor)
                for _ in range(4)
            )
        )
        assert sorted(a.status_code for a in answers) == [201, 409, 409, 409]
        listed = (await client.get("/api/participants", headers=instructor)).json()
        assert [p["code"] for p in listed] == ["R9"]

    async def test_renaming_to_a_taken_code_is_409_and_leaves_the_record(self, client, instructor):
        await client.post("/api/participants", json=participant(code="A1"), headers=instructor)
        second = await client.post(
            "/api/participants", json=participant(code="B2"), headers=instructor
        )
        pid = second.json()["id"]
        answer = await client.patch(
            f"/api/participants/{pid}",
            json={"display_name": "Changed", "code": "A1"},
            headers=instructor,
        )
        assert answer.status_code == 409
        kept = (await client.get(f"/api/participants/{pid}", headers=instructor)).json()
        assert (kept["code"], kept["display_name"]) == ("B2", "Robin")

    async def test_a_participant_with_sessions_cannot_be_deleted(self, app: FastAPI, client):
        instructor = await sign_in(client, Role.INSTRUCTOR)
        pid = (
            await client.post("/api/participants", json=participant(), headers=instructor)
        ).json()["id"]
        async with app.state.sessionmaker() as db, db.begin():
            db.add(Session(participant_id=pid, programme_run_id=1, condition=Condition.SUPERVISED))
        admin = await sign_in(client, Role.ADMIN)
        answer = await client.delete(f"/api/participants/{pid}", headers=admin)
        assert answer.status_code == 409
        assert (await client.get(f"/api/participants/{pid}", headers=admin)).status_code == 200


class TestPictures:
    async def test_staff_read_the_pictures_the_picker_offers(self, client: httpx.AsyncClient):
        researcher = await sign_in(client, Role.RESEARCHER)
        answer = await client.get("/api/participants/icons", headers=researcher)
        assert answer.status_code == 200
        icons = answer.json()
        assert len(icons) == 25 and len(set(icons)) == 25  # issue 23, item 9: 25 animals
        assert icons[0] == "fox" and icons[-1] == "otter"
        vendored = ROOT / "frontend" / "vendor" / "twemoji"
        assert all((vendored / f"{icon}.svg").is_file() for icon in icons)
        assert (await client.get("/api/participants/icons")).status_code == 401

    async def test_a_picture_not_offered_is_refused(self, client, instructor):
        pid = (
            await client.post("/api/participants", json=participant(), headers=instructor)
        ).json()["id"]
        bad = await client.patch(
            f"/api/participants/{pid}", json={"icon": "unicorn"}, headers=instructor
        )
        assert bad.status_code == 422 and error_fields(bad) == ["icon"]
        good = await client.patch(
            f"/api/participants/{pid}", json={"icon": "owl"}, headers=instructor
        )
        assert good.json()["icon"] == "owl"
