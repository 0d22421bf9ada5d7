"""`insitu bench learner`: the adapted KNN against Algorithm 3 run literally, in one process,
and the timing learner (issue 16) at the instances a whole study gives it.

Prints, per store size, the median and p99 of one `suggest` and one `add` for the vectorised
learner and for the plain-Python loop (`app.learning.literal`), their ratio, one dual decision
(style and action-type learners, each holding that many instances), memory per instance, and
the time to rebuild a dual learner from stored instances. Figures, never assertions.
"""

from __future__ import annotations

import random
import statistics
import time
from collections.abc import Callable, Iterator

import numpy as np

from app.learning.dual import DualLearner, StoredInstance
from app.learning.knn import INITIAL_THRESHOLD, WAIT, AdaptedKNN
from app.learning.literal import LiteralKNN
from app.learning.rewards import QUIET, Validation
from app.scenarios.c25k.actions import C25K_ACTIONS, STYLES
from app.scenarios.c25k.state import C25K_SCHEMA

N_FEATURES = 20
N_LABELS = 12
STATE_BYTES = N_FEATURES * 8  # the raw data: one float64 per feature
LITERAL_BUDGET_S = 4.0  # time allowed for the literal loop's timed calls per figure
DUAL_MAX = 100_000  # the dual decision target is stated at 10^5
REPLAY_MAX = 100_000  # larger stores are restored from a snapshot, not replayed


def _timings(call: Callable[[], object], count: int) -> tuple[float, float]:
    """Median and p99 of `count` calls, in milliseconds."""
    samples = []
    for _ in range(count):
        start = time.perf_counter()
        call()
        samples.append((time.perf_counter() - start) * 1e3)
    samples.sort()
    p99 = samples[min(len(samples) - 1, round(0.99 * (len(samples) - 1)))]
    return statistics.median(samples), p99


def _data(
    rng: np.random.Generator, n: int, labels: list[str]
) -> tuple[np.ndarray, list[str], list[int]]:
    states = rng.random((n, N_FEATURES))
    names = [labels[i] for i in rng.integers(0, len(labels), n)]
    rewards = rng.choice([-1, 0, 1], n, p=[0.2, 0.2, 0.6]).tolist()
    return states, names, rewards


def _queries(rng: np.random.Generator) -> Iterator[np.ndarray]:
    while True:
        yield rng.random(N_FEATURES)


def _fmt(pair: tuple[float, float]) -> str:
    return f"{pair[0]:9.3f} {pair[1]:9.3f}"


def bench_size(n: int, *, queries: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    labels = [f"label{i}" for i in range(N_LABELS - 1)] + [WAIT]
    states, names, rewards = _data(rng, n, labels)

    start = time.perf_counter()
    if n <= REPLAY_MAX:
        knn = AdaptedKNN(N_FEATURES)
        knn.extend(states, names, rewards)
        load = "replayed"
    else:
        # Replaying the threshold is O(n²/labels); past 10^5 restore a snapshot instead.
        knn = AdaptedKNN.restore(states, names, rewards, threshold=INITIAL_THRESHOLD)
        load = "restored"
    load = f"{load} in {time.perf_counter() - start:.2f} s"

    literal = LiteralKNN(N_FEATURES)
    # Filled directly: how the baseline got its instances does not change how long it takes.
    literal.instances = list(zip(states.tolist(), names, rewards, strict=True))
    literal.threshold = knn.threshold

    qs = _queries(rng)
    fast_suggest = _timings(lambda: knn.suggest(next(qs)), queries)
    probe = time.perf_counter()
    literal.suggest(next(qs).tolist())
    literal_calls = max(
        3, min(queries, int(LITERAL_BUDGET_S / max(time.perf_counter() - probe, 1e-9)))
    )
    slow_suggest = _timings(lambda: literal.suggest(next(qs).tolist()), literal_calls)

    label_cycle = iter(random.Random(seed).choices(labels, k=queries + literal_calls + 10))
    fast_add = _timings(lambda: knn.add(next(qs), next(label_cycle), 1), queries)
    slow_add = _timings(lambda: literal.add(next(qs).tolist(), next(label_cycle), 1), literal_calls)

    per_instance = knn.nbytes / len(knn)
    print(
        f"{n:>9,} | suggest {_fmt(fast_suggest)} | literal {_fmt(slow_suggest)} "
        f"| x{slow_suggest[0] / fast_suggest[0]:7.0f} | add {_fmt(fast_add)} | literal "
        f"{_fmt(slow_add)} | x{slow_add[0] / fast_add[0]:6.0f} | {per_instance:5.0f} B "
        f"({per_instance / STATE_BYTES:.2f}x) | {load}",
        flush=True,
    )


def _stored(rng: np.random.Generator, n: int) -> list[StoredInstance]:
    """n style and n action-type instances as the database would hand them back."""
    style_labels = [*STYLES, WAIT]
    action_labels = [*C25K_ACTIONS.social_types, WAIT]
    out = []
    for learner, labels in (("style", style_labels), ("action_type", action_labels)):
        states, names, rewards = _data(rng, n, labels)
        out += [
            StoredInstance(learner, label, r, tuple(s), C25K_SCHEMA.version)
            for s, label, r in zip(states.tolist(), names, rewards, strict=True)
        ]
    return out


def bench_dual(n: int, *, queries: int, seed: int) -> None:
    rng = np.random.default_rng(seed + 1)
    stored = _stored(rng, n)
    start = time.perf_counter()
    dual = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored)
    rebuild_s = time.perf_counter() - start
    qs = _queries(rng)
    decision = _timings(lambda: dual.decide(next(qs).tolist()), queries)
    print(
        f"{n:>9,} | dual decision {_fmt(decision)} ms | rebuild of {2 * n:,} instances "
        f"(threshold replayed) {rebuild_s:6.2f} s",
        flush=True,
    )


# A study as the paper's (27 sessions for each of 9 participants), every session supervised
# (the most the learner can be given), each as `insitu simulate` measured it for `timing` with
# the coach (30 supervised sessions: 159 quiet ticks, 13 actions, 2 not-nows, 13 runs and walks
# a session): about 42,500 action-type and 6,300 style instances in all.
STUDY_SESSIONS = 27 * 9
QUIET_PER_SESSION = 160
ACTIONS_PER_SESSION = 13  # initiated or answered social-support actions: style + action type
NOT_NOW_PER_SESSION = 2  # action type only (wait)
TASKS_PER_SESSION = 13  # runs and walks: style only


def _study(rng: np.random.Generator, sessions: int) -> list[StoredInstance]:
    """Stored instances of `sessions` supervised sessions, in a session's order of arrival."""
    out = []
    social = [t for t in C25K_ACTIONS.social_types]
    per = QUIET_PER_SESSION + ACTIONS_PER_SESSION + NOT_NOW_PER_SESSION + TASKS_PER_SESSION
    kinds = np.array(
        ["quiet"] * QUIET_PER_SESSION
        + ["action"] * ACTIONS_PER_SESSION
        + ["wait"] * NOT_NOW_PER_SESSION
        + ["task"] * TASKS_PER_SESSION
    )
    version = C25K_SCHEMA.version
    for _ in range(sessions):
        for kind in kinds[rng.permutation(per)].tolist():
            state = tuple(rng.random(N_FEATURES).tolist())
            if kind == "quiet":
                out.append(StoredInstance("action_type", QUIET, 0, state, version))
            elif kind == "wait":
                out.append(StoredInstance("action_type", WAIT, 1, state, version))
            elif kind == "task":
                style = STYLES[int(rng.integers(len(STYLES)))]
                out.append(StoredInstance("style", style, 1, state, version))
            else:
                action = social[int(rng.integers(len(social)))]
                styles = [s for s in STYLES if C25K_ACTIONS.exists(action, s)]
                style = styles[int(rng.integers(len(styles)))]
                r = int(rng.choice([1, 1, 1, 0, -1]))
                out.append(StoredInstance("style", style, r, state, version))
                out.append(StoredInstance("action_type", action, r, state, version))
    return out


def bench_timing(*, queries: int, seed: int, sessions: int = STUDY_SESSIONS) -> None:
    """The timing learner at a whole study's instances: rebuild, one decision, one answer."""
    rng = np.random.default_rng(seed + 2)
    stored = _study(rng, sessions)
    start = time.perf_counter()
    dual = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored, classifier="timing")
    rebuild_s = time.perf_counter() - start
    qs = _queries(rng)
    decision = _timings(lambda: dual.decide(next(qs).tolist()), queries)
    pairs = [(t, st) for t in C25K_ACTIONS.social_types for st in STYLES]
    pairs = [(t, st) for t, st in pairs if C25K_ACTIONS.exists(t, st)]

    def answer() -> None:
        action, style = pairs[int(rng.integers(len(pairs)))]
        dual.learn(
            action_type=action,
            style=style,
            state=next(qs).tolist(),
            validation=Validation.ACCEPTED,
        )

    learned = _timings(answer, queries)
    quiet = _timings(lambda: dual.learn_quiet(next(qs).tolist()), queries)
    print(
        f"timing learner, {sessions} supervised sessions (27 x 9, the paper's study): "
        f"{len(dual.action_type):,} action-type + {len(dual.style):,} style instances "
        f"({QUIET_PER_SESSION} quiet ticks, {ACTIONS_PER_SESSION} actions, "
        f"{NOT_NOW_PER_SESSION} not-nows, {TASKS_PER_SESSION} runs/walks a session)\n"
        f"  dual decision {_fmt(decision)} ms | one answer learned {_fmt(learned)} ms | "
        f"one quiet tick {_fmt(quiet)} ms | rebuild from storage {rebuild_s:6.2f} s",
        flush=True,
    )


def main(*, sizes: list[int], queries: int, seed: int) -> None:
    print(
        f"adapted KNN, {N_FEATURES} features, {N_LABELS} labels; times in ms (median p99); "
        "literal = Algorithm 3 as plain-Python loops; x = literal / vectorised (medians); "
        f"memory per instance against the {STATE_BYTES}-byte state",
        flush=True,
    )
    print(
        "instances |           vectorised    |            literal      |  ratio  "
        "|     vectorised      |       literal       |  ratio |   memory        | store",
        flush=True,
    )
    for n in sizes:
        bench_size(n, queries=queries, seed=seed)
    print("\ndual learner (style + action type, each holding n instances)", flush=True)
    for n in sizes:
        if n <= DUAL_MAX:
            bench_dual(n, queries=queries, seed=seed)
    print()
    bench_timing(queries=queries, seed=seed)
