"""The user model's rules, the decision tree and the tutoring protocol (paper 001, Sections 3-4)."""

from __future__ import annotations

import pytest

from app.scenarios.nonogram.policies import Policy, credit
from app.scenarios.nonogram.puzzles import FILLED, UNKNOWN
from app.scenarios.nonogram.simulation import compare
from app.scenarios.nonogram.support import CATEGORIES, Moment, appropriate
from app.scenarios.nonogram.tutor import Phase, Tutor, TutorCondition, TutorError, TutorSettings
from app.scenarios.nonogram.user_model import Rules, UserModel

# The paper's policy: these tests pin Exp3 and its reward exactly (issue 25 keeps them).
SMALL = TutorSettings(
    pre_level="easy", interaction=("easy", "easy"), post_level="easy", policy=Policy.EXP3
)


def model(**rules: float) -> UserModel:
    m = UserModel(Rules(**rules))  # type: ignore[arg-type]
    m.start(0.0)
    return m


class TestUserModel:
    def test_indicators(self) -> None:
        m = model(set_n=3)
        for at, correct in [(2.0, True), (5.0, True), (11.0, False), (12.0, True)]:
            m.record(at=at, correct=correct)
        assert m.time_last_move() == 1.0  # 12 - 11
        assert m.time_last_set_of_moves() == 10.0  # the last 3 moves took 3 + 6 + 1 s
        assert m.correct_move() is True

    def test_no_move_for_longer_than_t_is_difficulty(self) -> None:
        m = model(move_s=20)
        m.record(at=3.0, correct=True)
        assert m.difficulty(23.0) is None  # 20 s: not longer than T
        assert m.difficulty(23.5) == "no_move"

    def test_a_wrong_move_is_difficulty_when_it_is_made(self) -> None:
        m = model()
        m.record(at=4.0, correct=False)
        assert m.difficulty(4.0) == "mistake"
        assert m.difficulty(4.5) is None  # judged once, as it happens

    def test_a_slow_set_of_moves_is_difficulty(self) -> None:
        m = model(set_n=3, set_s=30, move_s=25)
        for at in (12.0, 24.0, 35.0):
            m.record(at=at, correct=True)
        assert m.difficulty(35.0) == "slow_set"  # 35 s for the last 3 moves

    def test_a_slow_single_move_is_difficulty(self) -> None:
        m = model(move_s=10)
        m.record(at=12.0, correct=True)
        assert m.difficulty(12.0) == "slow_move"

    def test_the_robot_waits_after_it_acts(self) -> None:
        m = model(move_s=20, calm_s=20)
        m.supported(21.0)
        m.record(at=22.0, correct=False)
        assert m.difficulty(22.0) is None  # within the calm time
        assert m.difficulty(41.5) is None  # the pause is counted from the support: 19.5 s
        assert m.difficulty(42.5) == "no_move"


def moment(**overrides: object) -> Moment:
    values: dict[str, object] = {
        "rule": "no_move",
        "puzzles_solved": 0,
        "moves": 10,
        "mistakes": 0,
        "progress": 0.3,
        "given": {},
        "since_last": {},
        "next_cell": (0, 1),
    }
    values.update(overrides)
    return Moment(**values)  # type: ignore[arg-type]


class TestDecisionTree:
    def test_no_rules_for_an_experienced_players_first_mistake(self) -> None:
        fits, reason = appropriate(
            "information", moment(rule="mistake", puzzles_solved=3, mistakes=1)
        )
        assert not fits and "experienced" in (reason or "")
        assert appropriate("information", moment(rule="mistake", puzzles_solved=0, mistakes=1))[0]
        assert appropriate("information", moment(rule="mistake", puzzles_solved=3, mistakes=2))[0]

    def test_tangible_support_needs_a_cell_and_stops_short_of_solving(self) -> None:
        assert appropriate("tangible", moment())[0]
        assert not appropriate("tangible", moment(next_cell=None))[0]
        assert not appropriate("tangible", moment(given={"tangible": 3}))[0]
        assert not appropriate("tangible", moment(progress=0.95))[0]

    def test_esteem_and_comfort_are_not_repeated_within_a_minute(self) -> None:
        assert not appropriate("esteem", moment(since_last={"esteem": 30.0}))[0]
        assert appropriate("emotional", moment(since_last={"emotional": 61.0}))[0]


def solve(tutor: Tutor, now: float, *, step: float = 1.0) -> float:
    """Fill the open puzzle's black cells in reading order, one a `step` apart."""
    index = tutor.index
    puzzle = tutor.puzzle
    for r, row in enumerate(puzzle.solution):
        for c, black in enumerate(row):
            if black and tutor.index == index and tutor.board[r][c] != FILLED:
                now += step
                tutor.move(now, row=r, column=c, mark="fill")
    return now


class TestProtocol:
    def test_pre_interaction_and_post_puzzles_in_order(self) -> None:
        tutor = Tutor(condition=TutorCondition.PERSONALISED, settings=SMALL, seed=1)
        events = tutor.start(0.0)
        assert [k for k, _ in events] == ["puzzle_started"]
        assert events[0][1]["phase"] == "pre" and events[0][1]["of"] == 4
        phases = []
        now = 0.0
        while not tutor.done:
            phases.append(tutor.phase)
            now = solve(tutor, now)
        assert phases == [Phase.PRE, Phase.INTERACTION, Phase.INTERACTION, Phase.POST]
        summary = tutor.summary()
        assert [p["phase"] for p in summary["puzzles"]] == [
            "pre",
            "interaction",
            "interaction",
            "post",
        ]
        assert summary["improvement_s"] == summary["pre_s"] - summary["post_s"]
        assert len({p["puzzle_id"] for p in summary["puzzles"]}) == 4  # no puzzle twice

    def test_moves_undo_and_bad_moves(self) -> None:
        tutor = Tutor(condition=TutorCondition.RANDOM, settings=SMALL, seed=2)
        tutor.start(0.0)
        puzzle = tutor.puzzle
        r, c = next((r, c) for r in range(5) for c in range(5) if not puzzle.solution[r][c])
        (kind, move), *_ = tutor.move(1.0, row=r, column=c, mark="fill")
        assert kind == "move" and move["correct"] is False
        (_, undone), *_ = tutor.undo(2.0)
        assert undone["mark"] == "clear" and undone["correct"] is True
        assert tutor.board[r][c] == UNKNOWN
        with pytest.raises(TutorError):
            tutor.move(3.0, row=5, column=0, mark="fill")
        with pytest.raises(TutorError):
            tutor.move(3.0, row=0, column=0, mark="paint")
        assert not tutor.history
        with pytest.raises(TutorError):
            tutor.undo(3.0)  # nothing left to take back
        assert tutor.mistakes == 1

    def test_no_robot_before_or_after_the_interaction(self) -> None:
        tutor = Tutor(condition=TutorCondition.PERSONALISED, settings=SMALL, seed=3)
        tutor.start(0.0)
        assert tutor.tick(500.0) == []  # a long pause in the pre-interaction puzzle: alone

    def test_a_pause_brings_support_and_the_reward_follows_eq_1(self) -> None:
        tutor = Tutor(condition=TutorCondition.PERSONALISED, settings=SMALL, seed=4)
        tutor.start(0.0)
        now = solve(tutor, 0.0, step=2.0)  # pre-interaction: 2 s per correct move
        baseline = tutor.baseline_pace
        assert baseline == pytest.approx(2.0)
        events = tutor.tick(now + 21.0)  # 21 s without a move: longer than T = 20 s
        kinds = [k for k, _ in events]
        assert kinds[0] == "difficulty" and events[0][1]["rule"] == "no_move"
        chosen = events[1][1]
        assert chosen["probabilities"] == pytest.approx([0.25] * 4)
        assert kinds[1] == "support_given"  # seed 4 draws a category that fits
        given_at = now + 21.0
        moves_before = tutor.correct_moves
        end = solve(tutor, given_at, step=1.0)  # then 1 s per move: twice as fast
        solved = next(s for s in tutor.solved if s["phase"] == "interaction")
        moves_after = solved["correct_moves"] - moves_before
        pace = (end - given_at) / moves_after
        reward = max(0.0, 1 - pace / (2 * baseline))
        arm = CATEGORIES.index(chosen["category"])
        # Eq. 1 with x_hat = r / p = r / 0.25: log w_arm = 0.1 * 4 r / 4 = 0.1 r
        assert tutor.learner.log_weights[arm] - min(tutor.learner.log_weights) == pytest.approx(
            0.1 * reward
        )

    def test_the_random_condition_does_not_learn(self) -> None:
        tutor = Tutor(condition=TutorCondition.RANDOM, settings=SMALL, seed=5)
        tutor.start(0.0)
        now = solve(tutor, 0.0)
        tutor.tick(now + 25.0)
        solve(tutor, now + 25.0)
        assert tutor.learner.rounds == 0
        assert tutor.learner.probabilities() == pytest.approx([0.25] * 4)


class TestSimulation:
    def test_exp3_beats_random_on_the_best_category_over_many_people(self) -> None:
        report = compare(
            seeds=20, settings=TutorSettings(interaction=("easy",) * 14, policy=Policy.EXP3)
        )
        personalised, random_ = report["personalised"], report["random"]
        assert personalised["exp3_rounds"] > 0
        assert random_["exp3_rounds"] == 0
        assert personalised["p_best_final"] > 0.25 > random_["p_best_final"] - 1e-9


class TestThompsonPolicy:
    def test_a_support_is_credited_with_the_median_gap_of_the_moves_after_it(self) -> None:
        # Support at 10 s; moves at 12, 13, 45 (a stall), 47; the next support at 50 s.
        # Gaps 2, 1, 32, 2: median 2 s against a baseline gap of 4 s: 1 − 2/(2·4) = 0.75.
        reward, pace, baseline = credit(
            Policy.THOMPSON,
            at=10.0,
            end=50.0,
            correct_moves=4,
            moves=[5.0, 12.0, 13.0, 45.0, 47.0, 60.0],
            baseline_pace_s=3.0,
            baseline_gap_s=4.0,
        )
        assert (reward, pace, baseline) == (0.75, 2.0, 4.0)
        # Exp3 (the paper's) over the same stretch: 40 s / 4 correct moves = 10 s a move,
        # against 2·3 s: max(0, 1 − 10/6) = 0.
        assert credit(
            Policy.EXP3,
            at=10.0,
            end=50.0,
            correct_moves=4,
            moves=[],
            baseline_pace_s=3.0,
            baseline_gap_s=4.0,
        ) == (0.0, 10.0, 3.0)

    def test_it_finds_the_best_category_more_often_than_exp3_and_never_beats_the_oracle(
        self,
    ) -> None:
        report = compare(seeds=30, policies=(Policy.THOMPSON, Policy.EXP3))
        table = report["policies"]
        thompson, exp3, oracle = table["thompson"], table["exp3"], table["oracle"]
        assert report["personalised"] == thompson  # the first policy's keys, as before
        assert thompson["p_best_final"] > exp3["p_best_final"] + 0.2
        assert thompson["ranked_first_share"] > exp3["ranked_first_share"]
        saved = {n: r["time_saved_vs_random_s"]["mean"] for n, r in table.items()}
        assert saved["exp3"] < saved["thompson"] < saved["oracle"]
        assert oracle["p_best_final"] == 1.0
