"""A stage plugin outside the package (installed-plugin tests): a pass after gap2 whose name sorts after qubit_reset."""

from demol_compiler.plugin import PassRegistration, StageBlock, flat_top_tone, hookimpl


def build(ctx):
    tone = flat_top_tone(ctx.line_name("transmon"), "probe", 0.05, 30.0, ctx.transitions.ge, 2.0)
    return StageBlock(name=ctx.current_pass, duration=30.0, pulses=(tone,))


@hookimpl
def demol_register_passes():
    return [PassRegistration(name="zz_probe", kind="stage", build=build, after="gap2")]
