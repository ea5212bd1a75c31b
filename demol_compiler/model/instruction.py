"""The instruction the compiler accepts: `demolition_measure` (its `kind` tag leaves room for more)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .base import FrozenModel

__all__ = ["DemolitionMeasure"]


class DemolitionMeasure(FrozenModel):
    """Measure `qubit`, then reset its resonator, remove leakage and reset it to |g>.
    `max_duration` (ns) bounds the whole legalised schedule."""

    kind: Literal["demolition_measure"] = "demolition_measure"
    qubit: str = Field(min_length=1)
    max_duration: float = Field(default=1100.0, gt=0.0, description="upper bound (ns)")

