"""Who the bench's sessions are: one participant per session, registered over the API as the
instructor would, and one sensor device per treadmill (app/bench/load.py drives them)."""

from __future__ import annotations

import random
from typing import Any

import httpx

from app.participants.icons import ICONS

STAFF = ("instructor@insitu.local", "instructor-demo")  # the development demo account


# A kiosk tile is a picture and an initial, and no two people may share one (issue 33): the
# bench's people take the tiles nobody has, 25 pictures x 36 initials, 900 a database.
INITIALS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"


def free_tiles(taken: set[tuple[str, str]]) -> list[tuple[str, str]]:
    """Every (picture, initial) not in `taken`, a picture a letter before the next letter."""
    return [(i, a) for a in INITIALS for i in ICONS if (i, a) not in taken]


def participant(n: int, rng: random.Random) -> dict[str, Any]:
    units = (
        *("extroversion", "agreeableness", "conscientiousness", "emotional_stability"),
        *("openness", "activity_level", "elaboration_self", "elaboration_expert"),
    )
    return {
        "code": f"B{n:04d}",
        "display_name": f"Bench {n}",
        "icon": "hare",
        "resting_heart_rate": rng.randint(55, 80),
        **{u: round(rng.uniform(0.1, 0.9), 2) for u in units},
    }


async def sensors(url: str, count: int) -> list[str]:
    """Tokens of `count` more sensor devices, registered straight in the bench's database."""
    from app.db import create_engine, create_sessionmaker, transaction
    from app.sensors import service as sensors

    engine = create_engine(url)
    try:
        async with transaction(create_sessionmaker(engine)) as db:
            made = [await sensors.add_device(db, name=f"bench-{n + 2}") for n in range(count)]
    finally:
        await engine.dispose()
    return [token for _, token in made]


def people(
    url: str, *, sessions: int, seed: int, staff: tuple[str, str] = STAFF
) -> tuple[str, list[int]]:
    """Sign in as an instructor (the demo one by default) and register one participant per
    session."""
    with httpx.Client(base_url=url) as http:
        answer = http.post("/api/auth/login", data={"username": staff[0], "password": staff[1]})
        answer.raise_for_status()
        token = answer.json()["access_token"]
        auth = {"Authorization": f"Bearer {token}"}
        rng = random.Random(seed)
        people = []
        suffix = random.Random().randrange(10**6)  # several runs against one database
        listed = http.get("/api/participants", headers=auth)
        listed.raise_for_status()
        taken = {(p["icon"], p["display_name"][:1].upper()) for p in listed.json()}
        tiles = free_tiles(taken)
        if len(tiles) < sessions:
            raise RuntimeError(
                f"{len(tiles)} pictures and initials are free for {sessions} people: bench a"
                " fresh database"
            )
        for n in range(sessions):
            icon, letter = tiles[n]
            record = {
                **participant(n, rng),
                "code": f"B{suffix:06d}{n:04d}"[:32],
                "display_name": f"{letter} Bench {n}",
                "icon": icon,
            }
            answer = http.post("/api/participants", json=record, headers=auth)
            answer.raise_for_status()
            people.append(int(answer.json()["id"]))
    return str(token), people
