"""Issue 35: the serving process's garbage collector (app/kit/collector.py)."""

from __future__ import annotations

import gc

import pytest

from app.kit.collector import THRESHOLDS, Collector


@pytest.fixture
def collector():
    made = Collector()
    made.start()
    try:
        yield made
    finally:
        made.stop()


def _hold(objects: int) -> list[list[int]]:
    """`objects` containers kept alive: each counts as an allocation the collector tracks."""
    return [[n] for n in range(objects)]


def _fulls_while_holding(objects: int) -> tuple[int, int]:
    """The full and the young collections CPython ran by itself while `objects` were made."""
    seen = {0: 0, 2: 0}

    def count(phase: str, info: dict[str, int]) -> None:
        if phase == "stop" and info["generation"] in seen:
            seen[info["generation"]] += 1

    gc.callbacks.append(count)
    try:
        held = _hold(objects)
    finally:
        gc.callbacks.remove(count)
    del held
    return seen[2], seen[0]


def test_serving_sets_the_thresholds_and_freezes_what_exists_then_gives_both_back():
    before = gc.get_threshold()
    made = Collector()
    made.start()
    try:
        assert gc.get_threshold() == THRESHOLDS == (700, 5, 200)
        assert gc.get_freeze_count() > 0  # what the process made so far is out of sight
    finally:
        made.stop()
    assert gc.get_threshold() == before
    assert gc.get_freeze_count() == 0
    assert made._seen not in gc.callbacks


def test_every_collection_is_timed_by_its_generation(collector: Collector):
    young, middle, full = collector.pauses
    counts = young.count, middle.count, full.count
    gc.collect(0)
    gc.collect(1)
    gc.collect(2)
    assert young.count >= counts[0] + 1
    assert middle.count >= counts[1] + 1
    assert full.count == counts[2] + 1  # none of its own in between: it waits for 200 middle
    assert full.seconds >= full.longest_s > 0
    assert young.seconds >= young.longest_s > 0


def test_a_full_collection_waits_for_a_thousand_young_ones(collector: Collector):
    # 300,000 containers kept: ~430 young collections, ~86 middle ones
    fulls, young = _fulls_while_holding(300_000)
    assert young >= 300  # they did run
    assert fulls == 0
    gc.set_threshold(700, 10, 10)  # CPython's own: a full collection after 100 young ones
    try:
        fulls_by_default, _ = _fulls_while_holding(300_000)
    finally:
        gc.set_threshold(*THRESHOLDS)
    assert fulls_by_default >= 1
