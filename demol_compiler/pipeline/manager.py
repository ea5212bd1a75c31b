"""The pass manager: picks one provider per slot, applies disable/replace, orders the
passes from their declared anchors, runs them and records provenance.

Ordering rule: stage passes form a chain starting at the one pass with `after=None`;
a pass anchored on slot S is placed after S (passes sharing an anchor keep name order,
each after the previous). Disabling a slot re-anchors its followers on its own anchor.
Lowering passes (exactly one) run after the chain.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import DemolError, PipelineError, PluginError
from ..model.schedule import PassRecord, SampledLine, StageBlock
from .context import CompileContext
from .hookspecs import PassRegistration
from .registry import LoadedPlugin

__all__ = ["PlannedPass", "plan_pipeline", "run_stage", "run_lowering"]


@dataclass(frozen=True)
class PlannedPass:
    """A pass chosen to run, with the plugin that provides it."""

    registration: PassRegistration
    plugin: LoadedPlugin

    @property
    def name(self) -> str:
        return self.registration.name

    def record(self) -> PassRecord:
        return PassRecord(
            name=self.plugin.name,
            stage=self.registration.name,
            distribution=self.plugin.distribution,
            version=self.plugin.version,
        )


PASS_KINDS = ("stage", "lowering")


def _providers(plugins: list[LoadedPlugin]) -> dict[str, list[PlannedPass]]:
    slots: dict[str, list[PlannedPass]] = {}
    for plugin in plugins:
        for reg in plugin.passes:
            if reg.kind not in PASS_KINDS:
                raise PluginError(f"plugin {plugin.label}: pass '{reg.name}' has kind {reg.kind!r}; "
                                  f"a pass is one of: {', '.join(PASS_KINDS)}")
            slots.setdefault(reg.name, []).append(PlannedPass(reg, plugin))
    return slots


def _choose(slots: dict[str, list[PlannedPass]], replace: dict[str, str]) -> dict[str, PlannedPass]:
    for slot, wanted in replace.items():
        if slot not in slots:
            raise PipelineError(f"cannot replace '{slot}': no plugin provides that stage (stages: {', '.join(sorted(slots))})")
        if wanted not in {p.plugin.name for p in slots[slot]} | {p.plugin.distribution for p in slots[slot]}:
            offered = ", ".join(p.plugin.label for p in slots[slot])
            raise PipelineError(f"cannot replace '{slot}' with '{wanted}': it does not provide that stage (providers: {offered})")
    chosen: dict[str, PlannedPass] = {}
    for slot, providers in slots.items():
        if slot in replace:
            providers = [p for p in providers if replace[slot] in (p.plugin.name, p.plugin.distribution)]
        if len(providers) > 1:
            names = " and ".join(p.plugin.label for p in providers)
            raise PluginError(
                f"stage '{slot}' is provided by both {names}; choose one with --replace {slot}=PLUGIN"
            )
        chosen[slot] = providers[0]
    return chosen


def _expand_disable(chosen: dict[str, PlannedPass], disable: set[str]) -> set[str]:
    groups: dict[str, set[str]] = {}
    for slot, p in chosen.items():
        if p.registration.group:
            groups.setdefault(p.registration.group, set()).add(slot)
    out: set[str] = set()
    for name in disable:
        if name in chosen:
            out.add(name)
        elif name in groups:
            out |= groups[name]
        else:
            known = ", ".join(sorted(set(chosen) | set(groups)))
            raise PipelineError(f"cannot disable '{name}': no such stage (stages: {known})")
    return out


def plan_pipeline(
    plugins: list[LoadedPlugin], disable: tuple[str, ...] = (), replace: dict[str, str] | None = None
) -> tuple[list[PlannedPass], PlannedPass]:
    """The ordered stage passes and the lowering pass to run."""
    chosen = _choose(_providers(plugins), dict(replace or {}))
    off = _expand_disable(chosen, set(disable))
    lowering = [p for s, p in chosen.items() if p.registration.kind == "lowering"]
    stages = {s: p for s, p in chosen.items() if p.registration.kind == "stage"}
    if [p for p in lowering if p.name in off]:
        raise PipelineError(f"cannot disable '{lowering[0].name}': a schedule needs its lowering pass")
    if len(lowering) != 1:
        found = ", ".join(p.name for p in lowering) or "none"
        raise PluginError(f"exactly one lowering (sampling) pass must be installed, found: {found}")

    def anchor(slot: str) -> str | None:
        a = stages[slot].registration.after
        while a is not None and a in off:
            a = stages[a].registration.after if a in stages else None
        return a

    for slot, p in stages.items():
        a = p.registration.after
        if a is not None and a not in stages:
            raise PluginError(f"plugin {p.plugin.label}: pass '{slot}' runs after '{a}', which no plugin provides")
    active = sorted(s for s in stages if s not in off)
    roots = [s for s in active if anchor(s) is None]
    if len(roots) > 1:
        raise PluginError(f"several passes claim to run first: {', '.join(roots)}")
    order: list[str] = []

    def place(after: str | None) -> None:
        for slot in [s for s in active if anchor(s) == after]:
            order.append(slot)
            place(slot)

    place(None)
    stranded = [s for s in active if s not in order]
    if stranded:  # anchored on each other in a loop: no chain from the first pass reaches them
        chains = "; ".join(f"'{s}' ({stages[s].plugin.label}) after '{stages[s].registration.after}'" for s in stranded)
        raise PluginError(f"passes that never run, their anchors form a cycle: {chains}")
    return [stages[s] for s in order], lowering[0]


def _plugin_failure(p: PlannedPass, exc: Exception) -> PluginError:
    detail = " ".join(str(exc).split())
    return PluginError(f"pass '{p.name}' of plugin {p.plugin.label} failed: {type(exc).__name__}: {detail}")


def _build(p: PlannedPass, ctx: CompileContext):
    """Call the pass; a plugin's own exception becomes a PluginError naming it."""
    try:
        return p.registration.build(ctx)
    except DemolError:
        raise
    except Exception as exc:
        raise _plugin_failure(p, exc) from None


def run_stage(p: PlannedPass, ctx: CompileContext) -> StageBlock:
    """Run one stage pass; its block is checked and named after its slot."""
    ctx.current_pass = p.name
    unknown = set(ctx.options.get(p.name, {})) - set(p.registration.option_names)
    if unknown:
        raise PipelineError(
            f"unknown option(s) for stage '{p.name}': {', '.join(sorted(unknown))} "
            f"(known: {', '.join(p.registration.option_names) or 'none'})"
        )
    block = _build(p, ctx)
    if not isinstance(block, StageBlock):
        raise PluginError(f"pass '{p.name}' of plugin {p.plugin.label} returned {type(block).__name__}, not a StageBlock")
    lines = set(ctx.qubit.lines)
    for pulse in block.pulses:
        if pulse.line not in lines:
            raise PluginError(f"pass '{p.name}' of plugin {p.plugin.label}: pulse '{pulse.label}' is on unknown line '{pulse.line}'")
    return block.model_copy(update={"name": p.name, "plugin": f"{p.plugin.distribution}:{p.plugin.module}"})


def run_lowering(p: PlannedPass, ctx: CompileContext) -> tuple[SampledLine, ...]:
    """Run the lowering pass over the finished timed schedule."""
    ctx.current_pass = p.name
    lines = _build(p, ctx)
    if not isinstance(lines, tuple) or not all(isinstance(x, SampledLine) for x in lines):
        raise PluginError(f"lowering pass '{p.name}' of plugin {p.plugin.label} must return a tuple of SampledLine")
    return lines
