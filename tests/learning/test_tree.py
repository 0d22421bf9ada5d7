"""The tree learner (issue 16): *when* and the action type from a classification tree over
the binned state, counted online at the leaves, refitted on a schedule set by the count alone.

Expected numbers are worked by hand from `app/learning/tree.py`: codes 0 (missing) and
1 + ⌊40 x⌋; weighted Gini 1 − Σ p²; the first best (feature, threshold) wins.
"""

from __future__ import annotations

import itertools
import random

import numpy as np
import pytest

from app.learning import tree as tree_module
from app.learning.answers import RecentAnswers
from app.learning.dual import DualLearner, StoredInstance
from app.learning.knn import WAIT
from app.learning.rewards import QUIET, Validation
from app.learning.tree import Condition, TreeExplanation, TreeLearner, codes, fit, ranges
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA


def test_codes_are_a_fortieth_wide_with_missing_first():
    x = np.array([0.0, 0.0249, 0.025, 0.999, 1.0, 0.0])
    present = np.array([1, 1, 1, 1, 1, 0], dtype=bool)
    assert codes(x, present).tolist() == [1, 1, 2, 40, 40, 0]


def test_the_split_with_the_most_gini_gain_goes_next_to_the_side_that_acts():
    # One feature: still at 0.1 and 0.2 (codes 5, 9), class 1 at 0.8 and 0.9 (33, 37).
    # Root Gini 1 − (½² + ½²) = ½; any threshold from 9 to 32 leaves both sides pure: gain ½.
    # No row lies in codes 10-32: the split goes next to the acting side (issue 32, third stop),
    # "≤ 32", so it acts from 0.8 (code 33's lower edge), where it was seen to act, not from
    # 0.225 (the lowest of the equal thresholds, until then).
    b = np.array([[5], [9], [33], [37]])
    tree = fit(b, np.array([0, 0, 1, 1]), np.ones(4), 2)
    assert tree.feature.tolist() == [0, -1, -1]
    assert tree.threshold[0] == 32
    # The mirror: acting at 0.1 and 0.2, still at 0.8 and 0.9: "≤ 9", next to the acting side
    mirror = fit(b, np.array([1, 1, 0, 0]), np.ones(4), 2)
    assert mirror.threshold[0] == 9
    # Both sides alike in doing nothing (two action types apart, no still weight): the lowest
    apart = fit(b, np.array([1, 1, 2, 2]), np.ones(4), 3)
    assert apart.threshold[0] == 9


def test_a_window_seen_only_from_inside_acts_only_where_it_was_seen():
    # Issue 32, third stop: a walk's window opens at 0.31 of the walk (code 13). Still moments
    # were seen up to 0.1 (code 5) and after 0.6 (code 25); the instructor acted at 0.31-0.5
    # (codes 13-21); nothing at 0.1-0.3, where the gap explained every quiet tick. At 0.2
    # (code 9), where week 2's longer walks first reach the gap, the learner does not act.
    learner = TreeLearner(1)
    for v in (0.05, 0.1, 0.6, 0.7, 0.8, 0.9):
        for _ in range(5):
            learner.add([v], QUIET, 0.0)
    for v in (0.31, 0.35, 0.4, 0.45, 0.5):
        learner.add([v], "time", 1.0)
    learner.refit()
    assert learner.explain([0.2]).suggestion is None
    assert learner.explain([0.3]).suggestion == "time"  # code 13: 0.3-0.325, where 0.31 was
    assert learner.explain([0.31]).suggestion == "time"
    assert learner.explain([0.55]).suggestion is None  # code 23: from 0.55, the still side


def test_a_not_now_weighs_twice_in_the_split():
    # Still: one not-now (weight 2) at code 5; class 1: one at 9 and one at 33. Splitting at 5
    # leaves {2 still} | {1, 1 of class 1}: gain = (1 − (½² + ½²)) − 0 = ½. Splitting at 9:
    # {2 still, 1} (Gini 1 − (2/3)² − (1/3)² = 4/9, weight 3) | {1}: gain ½ − ¾ · 4/9 = 1/6.
    # (Codes 6-8 hold no row: the split goes next to the acting side, "≤ 8".)
    tree = fit(np.array([[5], [9], [33]]), np.array([0, 1, 1]), np.array([2.0, 1.0, 1.0]), 2)
    assert tree.threshold[0] == 8


def window(n: int = 400, seed: int = 0) -> TreeLearner:
    """Acts (`social`) where feature 0 is in [0.45, 0.6) and feature 1 ≥ 0.5; else quiet."""
    learner = TreeLearner(3)
    rng = random.Random(seed)
    for _ in range(n):
        x = [rng.random() for _ in range(3)]
        if 0.45 <= x[0] < 0.6 and x[1] >= 0.5:
            learner.add(x, "social", 1)
        else:
            learner.add(x, QUIET, 0)
    return learner


class TestWhen:
    def test_it_finds_the_instructors_edges(self):
        learner = window()
        assert learner.suggest([0.5, 0.7, 0.3]) == "social"
        assert learner.suggest([0.40, 0.7, 0.3]) is None
        assert learner.suggest([0.62, 0.7, 0.3]) is None
        assert learner.suggest([0.5, 0.45, 0.3]) is None
        why = learner.explain([0.5, 0.7, 0.3])
        assert isinstance(why, TreeExplanation)
        assert ranges(why.path, ["progress", "since", "noise"]) == [
            "since ≥ 0.500",
            "progress 0.450-0.600",
        ]
        assert why.leaf_still == 0 and why.leaf_acted > 5

    def test_missing_is_a_bin_of_its_own(self):
        learner = TreeLearner(2)
        rng = random.Random(2)
        for i in range(60):
            if i % 3 == 0:  # no answer yet (missing): the instructor asks
                learner.add([float("nan"), rng.random()], "check_user", 1)
            else:
                learner.add([rng.random(), rng.random()], QUIET, 0)
        assert learner.suggest([float("nan"), 0.5]) == "check_user"
        assert learner.suggest([0.3, 0.5]) is None
        why = learner.explain([float("nan"), 0.5])
        assert isinstance(why, TreeExplanation)
        assert ranges(why.path, ["motivation", "x"]) == ["motivation missing"]

    def test_refusals_count_against_their_label_at_the_leaf(self):
        learner = window()
        acted = learner.explain([0.5, 0.7, 0.3])
        assert isinstance(acted, TreeExplanation)
        for _ in range(int(acted.leaf_acted)):
            learner.add([0.5, 0.7, 0.3], "social", -1)
        assert learner.suggest([0.5, 0.7, 0.3]) is None

    def test_without_quiet_evidence_it_answers_what_only(self):
        learner = TreeLearner(1)
        learner.add([0.5], "positive", 1)
        assert learner.suggest([0.5]) == "positive"  # a style learner: `timing`'s *what*


class TestContract:
    def test_an_answer_counts_at_once_the_next_decision_knows(self):
        learner = window(n=320)  # refitted at 320; the next fit is at 336
        fits = learner._next_fit
        why = learner.explain([0.5, 0.7, 0.3])
        assert isinstance(why, TreeExplanation) and why.suggestion == "social"
        not_nows = int(why.leaf_acted // 2) + 1  # each weighs 2: now more still than acted
        assert learner._size + not_nows < fits  # no refit on the way: the counts alone
        for _ in range(not_nows):
            learner.add([0.5, 0.7, 0.3], WAIT, 1)
        assert learner.suggest([0.5, 0.7, 0.3]) is None

    def test_the_refit_schedule_is_set_by_the_count(self):
        learner = TreeLearner(1)
        learner.add([0.1], QUIET, 0)
        seen = []
        for i in range(300):
            before = learner._fitted
            learner.add(
                [0.9 if i % 5 == 0 else 0.2], "a" if i % 5 == 0 else QUIET, 0 if i % 5 else 1
            )
            if learner._fitted != before:
                seen.append(learner._fitted)
        # Each of the first 32 actions refits at once (issue 32's cold start): the action of
        # i = 0, 5, 10, ... makes the memory 2, 7, 12, ... 157; then 16 new instances at least,
        # or 10 % of the memory: 173, 191, ...
        eager = [2 + 5 * k for k in range(tree_module.EAGER_ACTIONS)]
        assert seen[:33] == [*eager, 173]
        after = seen[len(eager) :]
        assert all(b - a == max(16, -(-a * 10 // 100)) for a, b in itertools.pairwise(after))

    def test_forget_last_before_a_refit_gives_back_the_learner_that_never_had_it(self):
        rng = random.Random(5)
        states = [[rng.random() for _ in range(3)] for _ in range(100)]
        labels = [rng.choice(["a", "b", QUIET, QUIET, WAIT]) for _ in states]
        live, never = TreeLearner(3), TreeLearner(3)
        for i, (x, label) in enumerate(zip(states, labels, strict=True)):
            live.add(x, label, 0 if label == QUIET else 1)
            if i < 99:
                never.add(x, label, 0 if label == QUIET else 1)
        assert live._fitted <= 99  # the newest came after the last refit
        assert live.forget_last(labels[99])
        for q in [[rng.random() for _ in range(3)] for _ in range(40)]:
            assert live.explain(q) == never.explain(q)

    def test_after_a_refit_forget_last_asks_for_a_rebuild(self):
        learner = window(n=64)
        assert learner._fitted == 64 or learner._fitted > 0
        oldest = learner.labels[0]
        rows = learner._rows[oldest].view()
        if int(rows[-1]) < learner._fitted:
            assert not learner.forget_last(oldest)

    def test_the_same_instances_give_the_same_learner(self):
        one, two = window(seed=4), window(seed=4)
        rng = random.Random(3)
        for q in [[rng.random() for _ in range(3)] for _ in range(60)]:
            assert one.explain(q) == two.explain(q)


def test_a_rebuilt_dual_tree_learner_decides_as_the_live_one():
    rng = random.Random(1)
    live = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="tree")
    stored: list[StoredInstance] = []
    probes = []
    for tick in range(800):
        state: list[float | None] = [round(rng.random(), 3) for _ in range(20)]
        if tick % 7 == 0:
            state[9] = None
        probes.append(state)
        progress = state[3]
        assert progress is not None
        if progress > 0.8:
            examples = live.learn(
                action_type="social",
                style="challenging",
                state=state,
                validation=Validation.EXPERT_INITIATED,
            )
        elif progress > 0.75:
            examples = live.learn(
                action_type="time", style="positive", state=state, validation=Validation.NOT_NOW
            )
        elif tick % 3 == 0:
            examples = live.learn_quiet(state)
        else:
            continue
        stored += [
            StoredInstance(e.learner, e.label, e.reward, list(state), C25K_SCHEMA.version)
            for e in examples
        ]
    rebuilt = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored, classifier="tree")
    acted = 0
    for state in probes[::3]:
        a = live.decide(state, rng=random.Random(0))
        b = rebuilt.decide(state, rng=random.Random(0))
        assert (a.action, a.reason) == (b.action, b.reason)
        acted += a.action is not None
    assert 0 < acted < len(probes[::3])
    state = [0.5] * 20
    state[3] = 0.9
    decision = live.decide(state, rng=random.Random(0))
    assert decision.action is not None
    assert "when: acts: here the instructor acted" in decision.reason
    assert "action_progress ≥ 0.8" in decision.reason


def test_the_path_reads_as_ranges():
    path = (
        Condition(0, 20, below=False),
        Condition(1, 0, below=True),
        Condition(0, 24, below=True),
        Condition(2, 36, below=True),
    )
    assert ranges(path, ["progress", "motivation", "hr"]) == [
        "progress 0.500-0.600",
        "motivation missing",
        "hr < 0.900",
    ]
    assert tree_module.edge(0) == -1.0


@pytest.mark.parametrize("n", [1, 15])
def test_the_first_action_refits_at_once(n):
    # Before, a first action among fewer than 16 instances waited at the root for the 16th.
    learner = TreeLearner(1)
    for i in range(n):
        learner.add([0.1 * (i % 10)], QUIET, 0)
    learner.add([0.95], "a", 1)
    assert learner._fitted == n + 1


class TestTheMix:
    """Issue 32: the suggestions follow the mix of what the instructor did, not its most common
    label (ten suggestions of praise in a row from one who had also initiated humour, time and
    "keep it up")."""

    def test_where_two_labels_share_a_leaf_each_moment_gets_its_own(self):
        # Quiet where feature 0 < 0.5; acted at 0.7: six praises at feature 2 = 0.600-0.605
        # and four social remarks at 0.620-0.623, all in one bin (0.600-0.625: code 25), so no
        # split can part them and one leaf holds 6 against 4. A head count (the old rule: the
        # most weight at the leaf) says "reward" at all ten; each label's three nearest say
        # each moment's own.
        learner = TreeLearner(3)
        for i in range(40):
            learner.add([0.01 * i, 0.5, 0.5], QUIET, 0)
        moments = [(0.600 + 0.001 * i, "reward") for i in range(6)]
        moments += [(0.620 + 0.001 * i, "social") for i in range(4)]
        for x2, label in moments:
            learner.add([0.7, 0.5, x2], label, 1)
        said = [learner.suggest([0.7, 0.5, x2]) for x2, _ in moments]
        assert said == [label for _, label in moments]

    def test_the_style_is_this_persons_not_the_most_common(self):
        # The style learner for `social`: six challenging for an extrovert (feature 1 = 0.8),
        # two sympathetic for someone less stable (0.2). The seven nearest counted heads: 6
        # challenging of 7 for either person (measured: the refused challenge came back
        # three runs in a row). Per label, the two sympathetic are this person's nearest.
        learner = TreeLearner(2)
        for i in range(6):
            learner.add([0.4 + 0.02 * i, 0.8], "challenging", 1, context="social")
        for i in range(2):
            learner.add([0.4 + 0.02 * i, 0.2], "sympathetic", 1, context="social")
        assert learner.explain([0.45, 0.2], context="social").suggestion == "sympathetic"
        assert learner.explain([0.45, 0.8], context="social").suggestion == "challenging"

    def test_a_refusal_turns_its_label_down_where_it_was_given(self):
        # Three challenges for this person at feature 0 = 0.6, 0.7, 0.8, then one refused at
        # 0.4. No label has information yet: weights ½, ½. At 0.4 the refusal is at d = 0, the
        # others at d = ½ · 0.2² = 0.02 and ½ · 0.3² = 0.045: likeness 1, 0.01 / 0.03 = 1/3
        # and 0.01 / 0.055 = 2/11, so challenging scores (−1 + 1/3 + 2/11) / 3 = −16/99: no
        # suggestion there. The seven nearest counted heads: (3 − 1) / 7 > 0, and the
        # challenge came again.
        learner = TreeLearner(2)
        for i in range(3):
            learner.add([0.6 + 0.1 * i, 0.8], "challenging", 1, context="social")
        assert learner.explain([0.4, 0.8], context="social").suggestion == "challenging"
        learner.add([0.4, 0.8], "challenging", -1, context="social")
        why = learner.explain([0.4, 0.8], context="social")
        assert why.scores["challenging"] == pytest.approx(-16 / 99, abs=1e-5)
        assert why.suggestion is None


class TestColdStart:
    """Issue 32: a fresh learner made no suggestion in its first two minutes. Two moments
    alike are enough (N = 2: a leaf needs 2 weight, `MIN_LEAF`: one moment alone is not a
    rule); before, the memory waited for its 16th instance and then 10 % more to refit."""

    def quiet_then(self, moments: int) -> DualLearner:
        learner = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="tree")
        progress = C25K_SCHEMA.active.index("action_progress")
        base = [0.5] * len(C25K_SCHEMA.active)
        for i in range(20):  # the first three minutes' quiet ticks, early in each run
            state = list(base)
            state[progress] = 0.02 * i
            learner.learn_quiet(tuple(state))
        for i in range(moments):  # then the instructor acts halfway through a run
            state = list(base)
            state[progress] = 0.5 + 0.02 * i
            learner.learn(
                action_type="social",
                style="challenging",
                state=tuple(state),
                validation=Validation.EXPERT_INITIATED,
            )
        return learner

    def moment(self) -> tuple[float, ...]:
        state = [0.5] * len(C25K_SCHEMA.active)
        state[C25K_SCHEMA.active.index("action_progress")] = 0.51
        return tuple(state)

    def test_after_two_initiated_moments_the_next_alike_gets_a_suggestion(self):
        learner = self.quiet_then(2)
        assert not learner.needs_examples
        decision = learner.decide(self.moment())
        assert decision.action is not None and decision.action.name == "challenge"

    def test_one_moment_is_not_yet_a_rule_and_the_tablet_is_told(self):
        learner = self.quiet_then(1)
        assert learner.needs_examples
        assert learner.decide(self.moment()).action is None


class TestTurnedDown:
    def test_decide_never_offers_a_pairing_turned_down_but_the_next_style(self):
        learner = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="tree")
        state = tuple([0.5] * len(C25K_SCHEMA.active))
        for style in ("challenging", "challenging", "sympathetic"):
            learner.learn(
                action_type="social",
                style=style,
                state=state,
                validation=Validation.EXPERT_INITIATED,
            )
        assert learner.decide(state).action.name == "challenge"  # type: ignore[union-attr]
        other = learner.decide(state, avoid={("social", "challenging")})
        assert other.action is not None and other.action.style == "sympathetic"
        none = learner.decide(state, avoid={("social", "challenging"), ("social", "sympathetic")})
        assert none.action is None and "just turned down" in none.reason

    def test_an_answer_holds_for_the_gap_in_the_same_moment_only(self):
        answers = RecentAnswers()
        answers.turned_down(
            10.0, action_type="reward", style="positive", state=(0.2,), not_now=False
        )

        def same(a: tuple[float | None, ...], b: tuple[float | None, ...]) -> bool:
            return a[0] == b[0]

        assert [a.action_type for a in answers.holding(39.9, (0.2,), gap_s=30.0, same=same)] == [
            "reward"
        ]
        assert answers.holding(40.0, (0.2,), gap_s=30.0, same=same) == []  # the gap is over
        assert answers.holding(20.0, (0.9,), gap_s=30.0, same=same) == []  # another moment

    def test_the_same_moment_is_the_same_leaf(self):
        learner = TestColdStart().quiet_then(2)
        early, halfway = [0.5] * len(C25K_SCHEMA.active), TestColdStart().moment()
        progress = C25K_SCHEMA.active.index("action_progress")
        early[progress] = 0.05
        later = list(halfway)
        later[progress] = 0.53
        assert learner.same_moment(halfway, tuple(later))
        assert not learner.same_moment(halfway, tuple(early))


def test_the_gap_is_read_off_the_instructors_last_twenty_actions():
    # Issue 32: an instructor whose gap drifts. Twenty +1 actions at since = 0.5 (code 21), then
    # twenty at 0.75 (code 31): read off all forty, the 5 % quantile (2 of 40) would still be
    # 0.5; read off the last 20 it is 0.75 (code 31's lower edge, 30/40). One mistake among
    # those at 0.25 (code 11) moves nothing: the quantile is the 2nd lowest of 20 (⌊0.05·20⌋ = 1).
    learner = TreeLearner(2)
    learner.gap_feature = 1
    for _ in range(20):
        learner.add([0.1, 0.5], "praise", 1.0)
    assert learner.gap() == 0.5
    for k in range(20):
        learner.add([0.1, 0.75], "praise", 1.0)
        # 0.5 while two of the last 20 are at 0.5 (k + 1 = 18 added); one alone is an outlier
        assert learner.gap() == (0.5 if k < 18 else 0.75)
    learner.add([0.1, 0.25], "praise", 1.0)
    assert learner.gap() == 0.75
    learner.add([0.1, 0.25], "praise", 1.0)  # two: now the 2nd lowest of the last 20
    assert learner.gap() == 0.25
    # A refusal or a quiet tick is no action of its own: the window is unchanged.
    learner.add([0.1, 0.9], "praise", -1.0)
    learner.add([0.1, 0.9], QUIET, 0.0)
    assert learner.gap() == 0.25


def test_the_gap_is_the_time_the_instructor_acted_at_not_its_bins_lower_edge():
    # Issue 32, third stop: an instructor whose gap is 47.3 s acts at the first tick after it,
    # 47.5 s since the robot's last action (since = 47.5 / 60 = 0.7917, code 32 of 40: bin
    # 0.775-0.8, 46.5-48 s). Its bin's lower edge, 0.775, let the learner suggest at 46.5 s; an
    # instructor answering 0.7 s later, at 47.2 s, was still within its gap: "not now". The gap
    # is now the value itself: 47.0 s waits (and a quiet tick there is the gap's), 47.5 s acts.
    learner = TreeLearner(2)
    learner.gap_feature = 0
    for _ in range(12):
        learner.add([47.5 / 60, 0.5], "praise", 1.0)
    for _ in range(30):
        learner.add([0.9, 0.1], QUIET, 0.0)
    learner.refit()
    assert learner.gap() == pytest.approx(47.5 / 60, abs=1e-6)  # as the store rounds it
    assert learner.gap() > 0.775
    waits = learner.explain([47.0 / 60, 0.5])
    assert waits.suggestion is None and waits.within_gap  # type: ignore[attr-defined]
    assert learner.explain([47.5 / 60, 0.5]).suggestion == "praise"
    learner.add([47.0 / 60, 0.5], QUIET, 0.0)  # sooner than the gap, in its bin: not counted
    assert learner._soon[learner._size - 1]
    learner.add([48.0 / 60, 0.5], QUIET, 0.0)  # after it: counted
    assert not learner._soon[learner._size - 1]


def test_a_leaf_acts_on_two_moments_worth_not_one_and_a_half():
    # Three quiet ticks at 0.1 and, at 0.9, one initiated praise (1), one passively accepted
    # (½) and one quiet tick: the split between them leaves 1.5 acted against 1 quiet at 0.9.
    # More than the quiet, but under ACT_SUPPORT = 2 (one moment and a half is not a rule yet).
    learner = TreeLearner(1)
    for _ in range(3):
        learner.add([0.1], QUIET, 0.0)
    learner.add([0.9], QUIET, 0.0)
    learner.add([0.9], "praise", 1.0)
    learner.add([0.9], "praise", 0.0)
    learner.refit()
    why = learner.explain([0.9])
    assert isinstance(why, TreeExplanation)
    assert (why.leaf_acted, why.leaf_still) == (1.5, 1.0) and why.suggestion is None
    assert not learner.acts_anywhere()
    learner.add([0.9], "praise", 0.0)  # another passive acceptance: 2 against 1
    why = learner.explain([0.9])
    assert (why.leaf_acted, why.leaf_still) == (2.0, 1.0) and why.suggestion == "praise"
    assert learner.acts_anywhere() and learner.explain([0.1]).suggestion is None


class TestTheGapAlone:
    """Issue 32's finding (b): *how soon after the last action* is the learned gap's alone.

    Twelve +1 praises at since = 0.5 (code 21) give a gap of 0.5 (the lowest of 12 at
    ⌊0.05·12⌋ = 0), so from 12 actions on every still moment with since < 0.5 is one the gap
    explains: it weighs `SOON_WEIGHT` = 0.1 of its weight (third stop; nothing before)."""

    def learner(self) -> TreeLearner:
        # feature 0: since the last action (the gap's), feature 1: where in the run
        learner = TreeLearner(2)
        learner.gap_feature = 0
        for _ in range(12):
            learner.add([0.5, 0.5], "praise", 1.0)
        return learner

    def test_still_moments_within_the_gap_are_left_out_of_the_tree(self):
        learner = self.learner()
        for _ in range(30):  # the rest of the run's window, too soon after the praise
            learner.add([0.2, 0.5], QUIET, 0.0)
        for _ in range(30):  # long after it, outside the window
            learner.add([0.9, 0.1], QUIET, 0.0)
        learner.refit()
        # The 30 at since 0.2 weigh 0.1 each: the leaf of the window holds 12 praises against
        # 3 (counted in full it would be 12 against 30, and the window would never act).
        why = learner.explain([0.6, 0.5])
        assert isinstance(why, TreeExplanation)
        assert why.leaf_acted == 12.0 and why.leaf_still == pytest.approx(3.0)
        assert why.suggestion == "praise"
        assert float(learner._tree.still[0]) == pytest.approx(33.0)  # the root: 30 + 30 · 0.1
        # Within the gap the window waits, the gap says so (not the tree's split)
        soon = learner.explain([0.2, 0.5])
        assert isinstance(soon, TreeExplanation)
        assert soon.within_gap and soon.suggestion is None

    def test_a_quiet_tick_within_the_gap_counts_a_tenth_between_refits_too(self):
        learner = self.learner()
        learner.add([0.9, 0.1], QUIET, 0.0)
        learner.refit()
        learner.add([0.2, 0.5], QUIET, 0.0)  # no refit: counted online, at 0.1
        assert learner._fitted == 13
        assert float(learner._tree.still[0]) == pytest.approx(1.1)

    def test_a_moment_only_ever_seen_within_the_gap_is_not_one_to_act_in(self):
        # Issue 32, third stop: feature 1 is where in a walk. Week 1's rhythm let the gap pass
        # only from 0.28 of a walk; the instructor acted at 0.31-0.5 and the ticks at 0.0-0.25
        # were all sooner than the gap. Left out (finding (b)), nothing told the tree of 0.0-0.25
        # and it acted at 0.21 when week 2's longer walks first passed the gap there (seed 2's
        # p2-01: 22 of its 26 actions alone wanted by nobody). At a tenth each, 40 of them
        # (weight 4) and no action: that moment does not act; the window does.
        learner = self.learner()  # 12 praises at since 0.5, walk 0.5
        for k in range(40):
            learner.add([0.3, 0.025 * (k % 10)], QUIET, 0.0)  # 0.0-0.225, within the gap
        learner.refit()
        assert learner.explain([0.7, 0.2]).suggestion is None
        assert learner.explain([0.7, 0.5]).suggestion == "praise"

    def test_once_there_is_a_gap_the_tree_never_splits_on_the_time_since(self):
        # Praises at since 0.5 in the window (0.5), quiet at since 0.9 outside it (0.1): both
        # features part them alike (gain ½ on either, 12 against 30), and a tie goes to the
        # first feature, the time since. With the gap read, the split is the window's.
        learner = self.learner()
        for _ in range(30):
            learner.add([0.9, 0.1], QUIET, 0.0)
        learner.refit()
        assert {c.feature for c in learner.explain([0.9, 0.5]).path} == {1}  # type: ignore[attr-defined]
        before = TreeLearner(2)  # the same, without a gap feature: the first feature wins
        for _ in range(12):
            before.add([0.5, 0.5], "praise", 1.0)
        for _ in range(30):
            before.add([0.9, 0.1], QUIET, 0.0)
        before.refit()
        assert {c.feature for c in before.explain([0.9, 0.5]).path} == {0}  # type: ignore[attr-defined]

    def test_it_acts_from_the_gap_on(self):
        # gap 0.5 (code 21's lower edge): 0.5 acts, 0.4875 (code 20) waits
        learner = self.learner()
        for _ in range(30):
            learner.add([0.9, 0.1], QUIET, 0.0)
        learner.refit()
        assert learner.explain([0.5, 0.5]).suggestion == "praise"
        waits = learner.explain([0.4875, 0.5])
        assert waits.suggestion is None and waits.within_gap  # type: ignore[attr-defined]

    def test_forgetting_an_action_the_gap_was_read_with_asks_for_a_rebuild(self):
        # A quiet tick, then past the eager refits (32 actions: the last at 33 instances, the
        # next at 33 + 16 = 49) a praise (row 41) and a quiet tick counted with the gap it set.
        learner = TreeLearner(2)
        learner.gap_feature = 0
        learner.add([0.9, 0.1], QUIET, 0.0)
        for _ in range(41):
            learner.add([0.5, 0.5], "praise", 1.0)
        learner.add([0.9, 0.1], QUIET, 0.0)
        assert learner._fitted == 33 and learner._size == 43
        assert not learner.forget_last("praise")
        learner.add([0.5, 0.5], "praise", 1.0)  # the newest row: nothing came after it
        assert learner.forget_last("praise")
