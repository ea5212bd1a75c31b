"""A stage plugin outside the package (installed-plugin tests): two passes anchored on each other."""

from demol_compiler.plugin import PassRegistration, StageBlock, flat_top_tone, hookimpl


def build(ctx):
    tone = flat_top_tone(ctx.line_name("transmon"), "probe", 0.05, 30.0, ctx.transitions.ge, 2.0)
    return StageBlock(name=ctx.current_pass, duration=30.0, pulses=(tone,))


@hookimpl
def demol_register_passes():
    return [PassRegistration(name="loop_a", kind="stage", build=build, after="loop_b"),
            PassRegistration(name="loop_b", kind="stage", build=build, after="loop_a")]
