"""Dialogues and the behaviour manager: the next unheard utterance, placeholders, robot commands."""

from __future__ import annotations

import pytest

from app.behaviour.dialogues import Dialogues, spoken_duration
from app.behaviour.manager import BehaviourManager
from app.scenarios.c25k.actions import C25K_ACTIONS

SPOKEN = {
    "time",
    "humour",
    "challenge",
    "sympathise",
    "maintain",
    "speed_up",
    "speed_down",
    "praise",
    "check_pre",
    "animation",
    "run",
    "walk",
}


class TestDialogues:
    def test_every_spoken_pairing_has_a_file_of_at_least_five_utterances(self):
        dialogues = Dialogues()
        for (_, style), actions in C25K_ACTIONS.pairings.items():
            for action in actions:
                if action in SPOKEN:
                    assert len(dialogues.lines(action, style)) >= 5, (action, style)

    def test_the_next_entry_follows_the_last_heard_and_wraps_round(self):
        dialogues = Dialogues()
        lines = dialogues.lines("praise", "positive")
        first = dialogues.next("praise", "positive", last_index=None, name="Sam")
        assert (first.index, first.text) == (0, lines[0].format(name="Sam"))
        assert dialogues.next("praise", "positive", last_index=0, name="Sam").index == 1
        wrapped = dialogues.next("praise", "positive", last_index=len(lines) - 1, name="Sam")
        assert wrapped.index == 0

    def test_the_line_just_offered_or_said_is_not_offered_again_next(self):
        # Issue 32: the next unheard entry is skipped when it is the very words this person
        # was told or offered last (from any dialogue), while the file has another.
        dialogues = Dialogues()
        lines = dialogues.lines("praise", "positive")
        last = lines[0].format(name="Sam")
        after = dialogues.next("praise", "positive", last_index=None, avoid=last, name="Sam")
        assert (after.index, after.text) == (1, lines[1].format(name="Sam"))
        wrapped = dialogues.next(
            "praise", "positive", last_index=len(lines) - 1, avoid=last, name="Sam"
        )
        assert wrapped.index == 1

    @pytest.mark.parametrize(
        ("seconds", "said"),
        [
            (45, "45 seconds"),
            (60, "1 minute"),
            (90, "a minute and a half"),
            (300, "5 minutes"),
            (150, "2 and a half minutes"),
            (212, "3 minutes and 32 seconds"),
        ],
    )
    def test_durations_as_spoken(self, seconds, said):
        assert spoken_duration(seconds) == said


class TestBehaviourManager:
    def test_a_run_sets_eye_colour_then_says_its_length(self):
        manager = BehaviourManager(C25K_ACTIONS, Dialogues())
        plan = manager.plan(
            action="run", style="challenging", last_index=None, name="Jo", duration_s=300
        )
        assert plan.commands[0] == ("eye_colour", "yellow")
        assert plan.commands[1][0] == "say"
        assert "5 minutes" in plan.commands[1][1]
        assert plan.speaking_s > 2

    def test_the_time_left_names_the_warm_up(self):
        manager = BehaviourManager(C25K_ACTIONS, Dialogues())
        plan = manager.plan(
            action="time",
            style="positive",
            last_index=None,
            name="Jo",
            remaining_s=216,
            segment_kind="warmup",
        )
        assert plan.commands[-1] == (
            "say",
            "You're doing great, only 3 minutes and 36 seconds of this warm-up to go!",
        )

    def test_get_closer_leans_forward_without_a_word(self):
        manager = BehaviourManager(C25K_ACTIONS, Dialogues())
        plan = manager.plan(action="get_closer", style="neutral", last_index=None, name="Jo")
        assert plan.commands == (("eye_colour", "white"), ("lean", "forward"))
        assert plan.utterance is None and plan.speaking_s == 0

    def test_an_animation_plays_and_exclaims(self):
        manager = BehaviourManager(C25K_ACTIONS, Dialogues())
        plan = manager.plan(action="animation", style="positive", last_index=None, name="Jo")
        assert [c[0] for c in plan.commands] == ["eye_colour", "animate", "say"]
