"""A versioned feature schema: names in order, and which features are switched off."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class Feature:
    name: str
    description: str


@dataclass(frozen=True)
class FeatureSchema:
    """The layout of a stored state (`version`) and the features a learner uses."""

    version: int
    features: tuple[Feature, ...]
    disabled: frozenset[str] = field(default_factory=frozenset)

    def __post_init__(self) -> None:
        names = [f.name for f in self.features]
        if len(set(names)) != len(names):
            raise ValueError("feature names must be unique")
        unknown = self.disabled - set(names)
        if unknown:
            raise ValueError(f"unknown features: {', '.join(sorted(unknown))}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.features)

    @property
    def active(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.features if f.name not in self.disabled)

    @cached_property
    def active_indices(self) -> NDArray[np.intp]:
        """Read at every tick (`project`): made once per schema, which is frozen."""
        indices = np.array([i for i, f in enumerate(self.features) if f.name not in self.disabled])
        indices.flags.writeable = False
        return indices

    @cached_property
    def _all_active(self) -> bool:
        return not self.disabled

    def without(self, names: Iterable[str]) -> FeatureSchema:
        """The same layout with more features switched off."""
        return FeatureSchema(self.version, self.features, self.disabled | frozenset(names))

    def project(self, state: Sequence[float | None]) -> NDArray[np.float64]:
        """A full stored state cut down to the active features (None becomes NaN: missing)."""
        if len(state) != len(self.features):
            raise ValueError(
                f"schema v{self.version} has {len(self.features)} features, the state {len(state)}"
            )
        full = np.array([np.nan if v is None else v for v in state], dtype=np.float64)
        return full if self._all_active else full[self.active_indices]
