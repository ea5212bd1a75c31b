"""Stage I: combined qubit readout and resonator reset (paper Sec. III A).

Initial (uncalibrated) design from the linear dispersive cavity model: a readout tone QR
at the midpoint of the dressed resonator frequencies fills the resonator to about
`photons` photons, then a reset tone RR at the same frequency, whose complex amplitude is
the weighted least-squares solution that empties the cavity for both qubit states
(weights w_g > w_e as in the paper's Phi_reset), brings both pointer states back to the
origin. Cavity model in the frame of the drive: d beta/dt = -(i D_s + kappa/2) beta - i c*/2.
"""

from __future__ import annotations

import math

import numpy as np

from ..conventions import TWO_PI
from ..model.schedule import StageBlock
from ..pipeline.hookspecs import PassRegistration, hookimpl
from .common import flat_top_tone
from ..pulses.envelopes import flat_top_erf

OPTIONS = ("duration", "photons", "t_rise", "readout_fraction", "w_g")


def _cavity_response(envelope: np.ndarray, dt: float, detuning: float, kappa: float) -> complex:
    """beta(T) for d beta/dt = -(i D + kappa/2) beta - i E(t)/2, exact for piecewise-linear E."""
    lam = -(1j * detuning + 0.5 * kappa)
    decay = np.exp(lam * dt)
    # exact one-step propagation with E linear on each step
    phi1 = (decay - 1.0) / lam
    phi2 = (decay - 1.0 - lam * dt) / (lam * lam * dt)
    beta = 0.0 + 0.0j
    for k in range(envelope.shape[0] - 1):
        e0, e1 = envelope[k], envelope[k + 1]
        beta = decay * beta - 0.5j * (e0 * phi1 + (e1 - e0) * phi2)
    return beta


def build(ctx) -> StageBlock:
    window = ctx.option("duration", 100.0)
    photons = ctx.option("photons", 4.0)
    t_rise = ctx.option("t_rise", 4.0)
    split = ctx.option("readout_fraction", 0.6)
    w_g = ctx.option("w_g", 0.7)
    tr = ctx.transitions
    res = ctx.qubit.resonator
    kappa = res.kappa
    f_drive = tr.readout
    line = ctx.line_name("resonator")
    detunings = {"g": TWO_PI * (tr.resonator_g - f_drive), "e": TWO_PI * (tr.resonator_e - f_drive)}
    # QR amplitude from the steady state |beta| = E / (2 |i chi + kappa/2|)
    amp_qr = 2.0 * math.sqrt(photons) * abs(complex(0.5 * kappa, detunings["g"]))
    split_time = split * window
    qr = flat_top_tone(line, "QR", amp_qr, window, f_drive, t_rise, stop=split_time)
    rr_unit = flat_top_tone(line, "RR", 1.0, window, f_drive, t_rise, start=split_time)
    dt = 0.05
    t = np.arange(0.0, window + 0.5 * dt, dt)

    def response(pulse, s: str) -> complex:
        env = flat_top_erf(t, pulse.envelope.amplitude, pulse.envelope.t0, pulse.envelope.t1, pulse.envelope.t_rise)
        return _cavity_response(env, dt, detunings[s], kappa)

    weights = {"g": w_g, "e": 1.0 - w_g}
    r_qr = {s: response(qr, s) for s in weights}
    r_rr = {s: response(rr_unit, s) for s in weights}
    # beta_s(T) = r_qr[s] + r_rr[s] * x with x = conj(c_RR); weighted least squares for x
    num = sum(weights[s] * np.conj(r_rr[s]) * r_qr[s] for s in weights)
    den = sum(weights[s] * abs(r_rr[s]) ** 2 for s in weights)
    x = -num / den
    rr = rr_unit.model_copy(
        update={
            "envelope": rr_unit.envelope.model_copy(update={"amplitude": float(abs(x))}),
            "phase": float(-np.angle(x)),
        }
    )
    return StageBlock(name="readout_reset", plugin="", start=0.0, duration=window, pulses=(qr, rr))


@hookimpl
def demol_register_passes():
    return [
        PassRegistration(
            name="readout_reset",
            kind="stage",
            build=build,
            after=None,
            description="Stage I: readout tone + active resonator reset (about 1 tau_r)",
            option_names=OPTIONS,
        )
    ]
