"""The plugin contract. A plugin is any module registered under the entry-point group
`demol_compiler.plugins` that implements `demol_register_passes` and returns pass
registration records. The host (not pluggy's call order) decides the pass order from the
records' `after` anchors: stage passes form a chain, lowering passes run after it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Literal

import pluggy

if TYPE_CHECKING:
    from ..model.schedule import SampledLine, StageBlock
    from .context import CompileContext

__all__ = ["PROJECT", "ENTRY_POINT_GROUP", "hookspec", "hookimpl", "PassRegistration", "DemolSpecs"]

PROJECT = "demol_compiler"
ENTRY_POINT_GROUP = "demol_compiler.plugins"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@dataclass(frozen=True)
class PassRegistration:
    """One pass a plugin offers.

    name: the stage slot it fills (e.g. 'readout_reset', 'gap1', or a new name).
    kind: 'stage' passes return a StageBlock appended to the schedule;
          'lowering' passes return the sampled lines of the whole schedule.
    after: the slot this pass follows (None: first stage). A new slot anchored on an
          existing one is inserted directly after it.
    build: `build(ctx) -> StageBlock` for stage passes, `build(ctx) -> tuple[SampledLine, ...]`
          for lowering passes.
    group: a name several passes share so `--disable GROUP` removes them together.
    """

    name: str
    kind: Literal["stage", "lowering"]
    build: Callable[["CompileContext"], "StageBlock | tuple[SampledLine, ...]"]
    after: str | None = None
    group: str | None = None
    description: str = ""
    option_names: tuple[str, ...] = field(default_factory=tuple)


class DemolSpecs:
    """Hook specifications."""

    @hookspec
    def demol_register_passes(self) -> list[PassRegistration]:
        """Return the passes this plugin provides."""
