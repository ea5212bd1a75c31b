"""Instructions the compiler accepts: a `kind`-tagged union (room for more later)."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field

from .base import FrozenModel

__all__ = ["DemolitionMeasure", "Instruction"]


class DemolitionMeasure(FrozenModel):
    """Measure `qubit`, then reset its resonator, remove leakage and reset it to |g>.
    `max_duration` (ns) bounds the whole legalised schedule."""

    kind: Literal["demolition_measure"] = "demolition_measure"
    qubit: str = Field(min_length=1)
    max_duration: float = Field(default=1100.0, gt=0.0, description="upper bound (ns)")


Instruction = Annotated[Union[DemolitionMeasure], Field(discriminator="kind")]
