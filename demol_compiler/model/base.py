"""Shared pydantic base: frozen, `extra="forbid"`, strict types (no "7.86" for 7.86)."""

from pydantic import BaseModel, ConfigDict

__all__ = ["FrozenModel"]


class FrozenModel(BaseModel):
    """Immutable model that rejects unknown fields and silent type coercion."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True)
