"""The stage the installed-plugin test plugins (zz_probe_plugin, odd_kind_plugin, loop_plugin)
register: a weak 30 ns g-e tone on the transmon line."""

from demol_compiler.plugin import StageBlock, flat_top_tone


def build(ctx):
    tone = flat_top_tone(ctx.line_name("transmon"), "probe", 0.05, 30.0, ctx.transitions.ge, 2.0)
    return StageBlock(name=ctx.current_pass, duration=30.0, pulses=(tone,))
