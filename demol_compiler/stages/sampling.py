"""Lowering pass: sample every line of the qubit on a common legal grid (see
`demol_compiler.pulses.sampling`): IF-band check, normalisation to full scale, clipping
check, mixer pre-correction, DAC quantisation, padding to granularity and minimum length."""

from __future__ import annotations

from ..errors import LegalisationError
from ..pipeline.hookspecs import PassRegistration, hookimpl
from ..pulses.envelopes import flat_top_erf
from ..pulses.sampling import common_duration, sample_line

#: Largest envelope value at a block edge, relative to the amplitude, before the erf tail
#: cut by the block window counts as a step the AWG would play.
EDGE_TOLERANCE = 1e-3


def check_block_edges(schedule) -> None:
    for block in schedule.blocks:
        for p in block.pulses:
            e = p.envelope
            edges = flat_top_erf(0.0, 1.0, e.t0, e.t1, e.t_rise), flat_top_erf(block.duration, 1.0, e.t0, e.t1, e.t_rise)
            if max(abs(v) for v in edges) > EDGE_TOLERANCE:
                raise LegalisationError(
                    f"stage {block.name}: tone '{p.label}' is cut at its block edge "
                    f"({max(edges):.2g} of its amplitude); keep its flat top >= 3 t_rise inside the block"
                )


def build(ctx):
    schedule = ctx.schedule
    check_block_edges(schedule)
    lines = ctx.qubit.lines
    total = common_duration(schedule.duration, lines, ctx.instruction.max_duration)
    return tuple(
        sample_line(schedule, name, spec, total, allow_clipping=ctx.allow_clipping) for name, spec in lines.items()
    )


@hookimpl
def demol_register_passes():
    return [
        PassRegistration(
            name="sampling",
            kind="lowering",
            build=build,
            description="I/Q sampling and legalisation per line",
        )
    ]
