"""Table II: every {action type, style} pairing of the C25K coach, and those that do not exist."""

from __future__ import annotations

import random

import pytest

from app.learning.actions import Action, UnknownAction
from app.scenarios.c25k.actions import C25K_ACTIONS

P, C, S, N = "positive", "challenging", "sympathetic", "neutral"

# Table II transcribed by hand: (action type) -> {style: concrete actions}; absent = "-".
TABLE_II = {
    "time": {P: {"time"}, C: {"time"}, S: {"time"}},
    "social": {P: {"humour"}, C: {"challenge"}, S: {"sympathise", "challenge"}},
    "performance": {P: {"maintain"}, C: {"speed_up"}, S: {"speed_down"}},
    "reward": {P: {"praise"}, S: {"praise"}},
    "check_user": {S: {"check_pre"}},
    "animation": {P: {"animation"}},
    "get_closer": {N: {"get_closer"}},
    "back_off": {N: {"back_off"}},
    "run": {P: {"run"}, C: {"run"}, S: {"run"}, N: {"run"}},
    "walk": {P: {"walk"}, C: {"walk"}, S: {"walk"}, N: {"walk"}},
}
ALL = [(t, s) for t in TABLE_II for s in (P, C, S, N)]


class TestTableII:
    @pytest.mark.parametrize(("action_type", "style"), ALL)
    def test_each_pairing_gives_what_the_table_says_or_nothing(self, action_type, style):
        expected = TABLE_II[action_type].get(style, set())
        assert C25K_ACTIONS.exists(action_type, style) == bool(expected)
        assert set(C25K_ACTIONS.choices(action_type, style)) == expected
        resolved = C25K_ACTIONS.resolve(action_type, style, random.Random(0))
        if expected:
            assert resolved is not None
            assert resolved.name in expected
            assert (resolved.action_type, resolved.style) == (action_type, style)
        else:
            assert resolved is None

    def test_there_are_23_pairings(self):
        # 3 time + 3 social + 3 performance + 2 reward + 1 check + 1 animation + 1 + 1 + 4 + 4.
        assert sum(C25K_ACTIONS.exists(t, s) for t, s in ALL) == 23

    def test_sympathetic_social_picks_sympathise_or_challenge_with_a_seeded_generator(self):
        draws = [C25K_ACTIONS.resolve("social", S, random.Random(seed)) for seed in range(40)]
        names = {d.name for d in draws if d is not None}
        assert names == {"sympathise", "challenge"}
        again = [C25K_ACTIONS.resolve("social", S, random.Random(seed)) for seed in range(40)]
        assert draws == again

    def test_run_and_walk_are_task_actions_and_the_rest_social_support(self):
        assert {t for t in TABLE_II if C25K_ACTIONS.is_task(t)} == {"run", "walk"}
        assert set(C25K_ACTIONS.social_types) == set(TABLE_II) - {"run", "walk"}

    def test_eye_colour_per_style(self):
        colours = {s: C25K_ACTIONS.eye_colour(s) for s in (P, C, S, N)}
        assert colours == {P: "green", C: "yellow", S: "blue", N: "white"}

    def test_an_action_names_its_pairing(self):
        assert C25K_ACTIONS.resolve("performance", C, random.Random(0)) == Action(
            "speed_up", "performance", C
        )


class TestUnknown:
    def test_an_unknown_action_type_raises_a_clear_error(self):
        with pytest.raises(UnknownAction, match="unknown action type 'dance'"):
            C25K_ACTIONS.exists("dance", P)

    def test_an_unknown_style_raises_a_clear_error(self):
        with pytest.raises(UnknownAction, match="unknown style 'angry'"):
            C25K_ACTIONS.choices("social", "angry")
        with pytest.raises(UnknownAction):
            C25K_ACTIONS.eye_colour("angry")
