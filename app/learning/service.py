"""Persisting training instances, and rebuilding a dual learner from them alone."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from typing import Any

from sqlalchemy import Select, select, update
from sqlalchemy.ext.asyncio import AsyncSession

from app.learning.actions import ActionSpace
from app.learning.dual import DualLearner, StoredInstance
from app.learning.features import FeatureSchema
from app.learning.models import TrainingInstance
from app.learning.rewards import TrainingExample


def _json_state(state: Sequence[float]) -> list[float | None]:
    # JSON has no NaN: a missing feature is stored as null.
    return [None if v != v else float(v) for v in state]


def instance_rows(
    examples: Sequence[TrainingExample],
    *,
    feature_schema_version: int,
    session_id: int | None,
    event_id: int | None,
    at: datetime,
) -> list[dict[str, Any]]:
    """The examples as `training_instance` rows, for a Core insert."""
    return [
        {
            "session_id": session_id,
            "event_id": event_id,
            "learner": example.learner,
            "label": example.label,
            "reward": example.reward,
            "state": _json_state(example.state),
            "feature_schema_version": feature_schema_version,
            "created_at": at,
            "revoked": False,
        }
        for example in examples
    ]


async def store_examples(
    session: AsyncSession,
    *,
    examples: Sequence[TrainingExample],
    feature_schema_version: int,
    session_id: int | None = None,
    event_id: int | None = None,
) -> list[TrainingInstance]:
    """Store the examples a validated action gave, in order."""
    rows = [
        TrainingInstance(
            session_id=session_id,
            event_id=event_id,
            learner=example.learner,
            label=example.label,
            reward=example.reward,
            state=_json_state(example.state),
            feature_schema_version=feature_schema_version,
        )
        for example in examples
    ]
    session.add_all(rows)
    await session.flush()
    return rows


def standing_instances(
    feature_schema_version: int,
) -> Select[str, str, int, list[float | None], int]:
    """Every stored instance of that schema version not undone, in the order it was stored."""
    return (
        select(
            TrainingInstance.learner,
            TrainingInstance.label,
            TrainingInstance.reward,
            TrainingInstance.state,
            TrainingInstance.feature_schema_version,
        )
        .where(
            TrainingInstance.feature_schema_version == feature_schema_version,
            TrainingInstance.revoked.is_(False),
        )
        .order_by(TrainingInstance.id)
    )


async def load_instances(
    session: AsyncSession, *, feature_schema_version: int
) -> list[StoredInstance]:
    """Every stored instance of that schema version not undone, in the order it was stored."""
    rows = await session.execute(standing_instances(feature_schema_version))
    return [StoredInstance(*row) for row in rows]


async def rebuild(
    session: AsyncSession,
    *,
    space: ActionSpace,
    schema: FeatureSchema,
    classifier: str = "knn",
    seed: int = 0,
) -> DualLearner:
    """The dual learner the stored instances make, with the schema's features switched off."""
    instances = await load_instances(session, feature_schema_version=schema.version)
    return DualLearner.rebuild(space, schema, instances, classifier=classifier, seed=seed)


async def revoke(session: AsyncSession, *, event_id: int) -> int:
    """Mark the instances a decision gave as undone; how many there were."""
    result = await session.execute(
        update(TrainingInstance)
        .where(TrainingInstance.event_id == event_id, TrainingInstance.revoked.is_(False))
        .values(revoked=True)
    )
    return int(result.rowcount or 0)  # type: ignore[attr-defined]
