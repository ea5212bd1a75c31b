"""Heralding stage for demol-compiler (the plugin-authoring guide's worked example).

After the qubit reset, a short, weak readout tone lets an experiment herald that the reset
worked: shots whose herald reads |e> are discarded. The pass adds a stage 'herald' after
'qubit_reset' with one flat-top tone on the readout line at the dressed readout frequency
(through a Purcell filter where the line drives one).
Options (pipeline.options.herald in the device spec): duration (ns), photons, t_rise (ns).
"""

from demol_compiler.plugin import PassRegistration, StageBlock, drive_for_photons, flat_top_tone, hookimpl

__version__ = "0.1.0"


def build(ctx) -> StageBlock:
    duration = ctx.option("duration", 80.0)
    photons = ctx.option("photons", 1.0)
    t_rise = ctx.option("t_rise", 4.0)
    tr = ctx.transitions  # dressed frequencies (GHz) of this qubit
    # the steady state of the driven, damped resonator (through a Purcell filter where the
    # readout line drives one): |alpha|^2 = photons
    amplitude = drive_for_photons(ctx.qubit, tr.readout, tr.resonator_g, photons)
    tone = flat_top_tone(ctx.line_name("readout"), "herald", amplitude, duration, tr.readout, t_rise)
    return StageBlock(name="herald", plugin="", start=0.0, duration=duration, pulses=(tone,))


@hookimpl
def demol_register_passes():
    return [
        PassRegistration(
            name="herald",
            kind="stage",
            build=build,
            after="qubit_reset",
            description="heralding readout tone after the reset",
            option_names=("duration", "photons", "t_rise"),
        )
    ]
