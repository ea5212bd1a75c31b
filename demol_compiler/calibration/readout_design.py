"""Stage I designs (paper Sec. III A) besides the conditional displacement of `conditional`: the
dispersive readout with its active resonator reset, the ef shelving pulse both designs start
with, the default drive of the conditional readout, the selection of a measured design from the
store (option min_snr) and the conditional design with its optional optimal control.
Units: ns, GHz (frequencies), rad/ns (amplitudes).

Dispersive design, from the linear dispersive cavity model: a readout tone QR at the midpoint of the
dressed resonator frequencies fills the resonator to about `photons` photons; two reset
tones in the second part of the window, RR_g at the dressed resonator frequency with the
qubit in g and RR_e at the one with the qubit in e, whose
complex amplitudes solve the weighted (w_g > w_e, as the paper's Phi_reset), lightly
regularised least-squares problem that empties the cavity for both qubit states at the end
of the window, bring both pointer states back to the origin. Cavity model of <a_r> in the frame of the drive:
d beta/dt = -(i D_s + kappa/2 + gamma/4) beta - i c*/2 (the dephasing damps <a_r> too). With a
Purcell filter on the readout line, kappa/2 is half the dressed linewidth
(`physics.linewidths`) and the resonator is driven by T(w) c*/2 (`physics.filter_response`).

Shelving (option `shelve`, default 1): an ef pi pulse on the transmon line at the start of
the window moves e to f before the pointer states separate, so the readout compares the
resonator frequencies with the transmon in g and in f (2 chi_gf = 7.8 MHz on the paper
device against 2 chi_ge = 3.1 MHz). Under the resonator dephasing of Table 1 the
integrated-signal noise grows with the pointer amplitude, and the SNR is set by the angle
between the pointer states rather than by the photon number (docs/readout.md), so the larger
shift is worth about 2.5x in SNR. This is a demolition measurement: the shelved population
is removed by Stage II's f0 -> g1 sideband, which the protocol runs anyway.
"""

from __future__ import annotations

import math

import numpy as np

from ..conventions import TWO_PI
from ..errors import PipelineError
from ..physics.filter_response import readout_transfer
from ..physics.linewidths import resonator_field_damping
from ..pulses.builders import flat_top_tone

__all__ = ["DEFAULT_PHOTONS", "DEFAULT_READOUT_FRACTION", "DEFAULT_SHELVE_DURATION", "CONTROL_VERSION",
           "default_conditional_drive", "shelve_tone", "design_dispersive_readout", "design_conditional_stage",
           "select_measured"]

#: Steady-state photon number of the QR tone and the fraction of the window it is on. The
#: resonator dephasing of Table 1 makes qubit transitions grow with the photon number (g -> e
#: 1.6 / 3.0 / 4.3 % at 2 / 4 / 6 photons, QR on for half the window), so the reset fidelity
#: from g trades against the pointer separation. Scan at 5 x 15 (docs/calibration.md):
#: (4, 0.6) gave F_g/F_e 0.889/0.799 and d_max 0.42; (6, 0.5) gives 0.923/0.835 at d_max 0.41.
DEFAULT_PHOTONS = 6.0
DEFAULT_READOUT_FRACTION = 0.5
#: Transmon tone of the conditional-displacement readout on the paper device (rad/ns; the
#: option conditional_drive 0 selects the dispersive design). Lab-frame scan at 5 x 15 from
#: |g,0> and |f,0> (benchmarks/conditional_displacement.py): 1 / 2 / 3 / 4 rad/ns give a pointer
#: separation of 0.41 / 0.81 / 1.06 / 1.01 and leak 0.9 / 3.2 / 17 / 22 % of f into the third
#: excited level; 2 rad/ns is the strongest tone before the leakage runs away.
PAPER_CONDITIONAL_DRIVE = 2.0
#: Another device's default drive keeps the ratio of the tone's f -> level-3 Rabi coupling
#: sqrt(3) E to that transition's detuning from the tone (bare Duffing) that 2 rad/ns has on
#: the paper device (f_q 7.86, anharmonicity -0.264, tone 6.0057 GHz): 0.4157.
LINEAR_DRIVE_RATIO = PAPER_CONDITIONAL_DRIVE * math.sqrt(3.0) / (TWO_PI * (7.86 - 2 * 0.264 - 6.005715210263847))


def default_conditional_drive(qubit, transitions) -> float:
    """Transmon-tone amplitude (rad/ns) of the conditional readout derived from the device's
    own spectrum: LINEAR_DRIVE_RATIO |w_fh - w_d| / sqrt(3) at the g/f midpoint w_d, capped at
    half the transmon line's full scale. 2.00 rad/ns on the paper device."""
    w_fh = qubit.transmon.omega + 2.0 * qubit.transmon.delta
    w_d = TWO_PI * 0.5 * (transitions.resonator_g + transitions.resonator_f)
    amplitude = LINEAR_DRIVE_RATIO * abs(w_fh - w_d) / math.sqrt(3.0)
    cap = 0.5 * qubit.lines[qubit.line_for("transmon")[0]].full_scale
    return round(min(amplitude, cap), 2)

#: Version of the optimal-control step of the calibration (part of the calibration key).
CONTROL_VERSION = 1
#: The ef pi pulse: a flat-top erf tone of this length (ns) and rise time at the start of the window.
DEFAULT_SHELVE_DURATION = 24.0
SHELVE_RISE = 2.0
QR_START_FRACTION = 0.5


def _cavity_response(envelope: np.ndarray, dt: float, detuning, damping: float) -> complex:
    """beta(T) for d beta/dt = -(i D(t) + damping) beta - i E(t)/2, exact for piecewise-linear E
    and D constant on each step. `detuning` (rad/ns) is a number or an array on the grid;
    `damping` is the decay rate of <a_r>: kappa/2 + gamma/4 (the (gamma/2) D[n] dephasing
    damps the coherent amplitude at gamma/4)."""
    detuning = np.broadcast_to(np.asarray(detuning, dtype=float), envelope.shape)
    lam = -(1j * detuning[:-1] + damping)
    decay = np.exp(lam * dt)
    # exact one-step propagation with E linear on each step
    phi1 = (decay - 1.0) / lam
    phi2 = (decay - 1.0 - lam * dt) / (lam * lam * dt)
    beta = 0.0 + 0.0j
    for k in range(envelope.shape[0] - 1):
        e0, e1 = envelope[k], envelope[k + 1]
        beta = decay[k] * beta - 0.5j * (e0 * phi1[k] + (e1 - e0) * phi2[k])
    return beta


def shelve_tone(line: str, transitions, duration: float):
    """ef pi pulse (flat-top erf on [0, duration] ns): area of E over the ef element of the
    dressed basis = pi (RWA Rabi rate E |<f|X_q|e>|)."""
    unit = flat_top_tone(line, "shelve_ef", 1.0, duration, transitions.ef, SHELVE_RISE)
    area = unit.envelope.t1 - unit.envelope.t0  # integral of the unit flat-top erf (ns)
    amplitude = math.pi / (transitions.ef_element * area)
    return unit.model_copy(update={"envelope": unit.envelope.model_copy(update={"amplitude": amplitude})})


def design_dispersive_readout(qubit, transitions, *, window: float, photons: float, t_rise: float, split: float,
                              w_g: float,
           shelve: bool = True, shelve_duration: float = DEFAULT_SHELVE_DURATION, regularisation: float = 1e-3):
    """QR, RR_g, RR_e tones on the resonator line (see module docstring), preceded by the ef
    shelving pulse on the transmon line when `shelve`; returns PulseEvents."""
    damping = resonator_field_damping(qubit)
    f_bright = transitions.resonator_f if shelve else transitions.resonator_e
    f_drive = 0.5 * (transitions.resonator_g + f_bright)
    line = qubit.line_for("readout")[0]
    through = qubit.purcell_filter is not None and qubit.readout_target == "filter"
    shelving = (shelve_tone(qubit.line_for("transmon")[0], transitions, shelve_duration),) if shelve else ()
    qr_start = QR_START_FRACTION * shelve_duration if shelve else 0.0
    # QR amplitude from the steady state |beta| = E / (2 |i D + damping|): `photons` = |beta|^2
    amp_qr = 2.0 * math.sqrt(photons) * abs(complex(damping, TWO_PI * (transitions.resonator_g - f_drive)))
    if through:  # the line drives the filter: the resonator sees T(w) of it
        amp_qr = amp_qr / abs(readout_transfer(qubit, f_drive))
    split_time = split * window
    qr = flat_top_tone(line, "QR", amp_qr, window, f_drive, t_rise, start=qr_start, stop=split_time)
    rr_units = (
        flat_top_tone(line, "RR_g", 1.0, window, transitions.resonator_g, t_rise, start=split_time),
        flat_top_tone(line, "RR_e", 1.0, window, f_bright, t_rise, start=split_time),
    )
    dt = 0.05
    t = np.arange(0.0, window + 0.5 * dt, dt)
    # the bright pointer follows e until the middle of the shelving pulse, then f
    f_e_of_t = np.where(t < 0.5 * shelve_duration, transitions.resonator_e, f_bright) if shelve else f_bright
    detunings = {"g": TWO_PI * (transitions.resonator_g - f_drive), "e": TWO_PI * (f_e_of_t - f_drive)}

    def response(pulse, s: str) -> complex:
        """beta_s(T) in the frame of f_drive for a tone at pulse.frequency (its offset from
        f_drive is a slow phase on the envelope)."""
        env = pulse.envelope.value_at(t)
        offset = TWO_PI * (pulse.frequency - f_drive)
        beta = _cavity_response(env * np.exp(-1j * offset * t), dt, detunings[s], damping)
        return beta * readout_transfer(qubit, pulse.frequency) if through else beta

    states = ("g", "e")
    weights = np.sqrt(np.array([w_g, 1.0 - w_g]))
    # beta_s(T) = r_qr[s] + sum_k r_rr[s, k] x_k, x_k = conj(c_RRk): weighted, regularised least squares
    a = np.array([[response(rr, s) for rr in rr_units] for s in states]) * weights[:, None]
    b = -np.array([response(qr, s) for s in states]) * weights
    lam = regularisation * np.linalg.norm(a) ** 2
    x = np.linalg.solve(a.conj().T @ a + lam * np.eye(2), a.conj().T @ b)
    rr = tuple(
        unit.model_copy(update={
            "envelope": unit.envelope.model_copy(update={"amplitude": float(abs(xk))}),
            "phase": float(-np.angle(xk)),
        })
        for unit, xk in zip(rr_units, x)
    )
    return shelving + (qr,) + rr




def design_conditional_stage(device, qubit: str, transitions, *, window: float, amplitude: float | None,
                             frequency: float | None, t_rise: float, shelve: bool, shelve_duration: float,
                             optimise: bool, w_g: float, reset_weight: float, checkpoint=None, progress: bool = False,
                             calibrate: bool = True, drift_window=None):
    """Stage I tones of the conditional-displacement readout and its figures (`conditional`):
    shelving pulse (if `shelve`) and CD tones from 2/3 of the shelving pulse on. `amplitude` None:
    `default_conditional_drive`. Calibrated (`calibrate`; about 1 min on 2 cores): the cancel tone
    by linear response, then, with `optimise`, L-BFGS-B of C_I on the SNR estimate
    (`readout_control`; `reset_weight` and `w_g` weigh the resonator reset against the readout),
    resuming from `checkpoint` (a path, removed once done); with a `drift_window`, of the mean C_I over
    its ensemble (`ensemble`; the cancel tone stays the nominal chip's). Uncalibrated: the analytic
    cancel tone."""
    from .conditional import design_conditional_readout

    q = device.qubit(qubit)
    amplitude = default_conditional_drive(q, transitions) if amplitude is None else amplitude
    pulse = shelve_tone(q.line_for("transmon")[0], transitions, shelve_duration) if shelve else None
    start = (2.0 / 3.0) * shelve_duration if shelve else 0.0
    pulses, info = design_conditional_readout(device, qubit, transitions, window=window, amplitude=amplitude,
                                              frequency=frequency, t_rise=t_rise, start=start, shelve_pulse=pulse,
                                              calibrate=calibrate)
    if not (calibrate and optimise):
        return pulses, info
    from .readout_control import initial_tones, optimise_readout

    initial = initial_tones(pulses, transitions, q.line_for("readout")[0], window, t_rise=t_rise)
    # an interrupted calibration resumes from its checkpoint (removed once the record is saved)
    checkpoint.parent.mkdir(parents=True, exist_ok=True)
    pulses, control = optimise_readout(device, qubit, initial, window, w_g=w_g, reset_weight=reset_weight,
                                       drive_max=max(amplitude, 1e-9), progress=progress, checkpoint=checkpoint,
                                       drift_window=drift_window)
    checkpoint.unlink(missing_ok=True)
    return pulses, {**info, "control": control}


def select_measured(store, device_hash: str, qubit: str, min_snr: float, duration: float | None):
    """The `min_snr` knob: among the Stage I records of this device (physics hash) in the
    calibration store (each with its SME-measured SNR and Lindblad resonator reset, written by
    benchmarks/stage1_front.py), the one with the best mean resonator reset whose SNR is at
    least min_snr; only records of `duration` (ns) if given. A clear error naming the measured
    SNRs when none qualifies."""
    records = [r for r in store.records(device_hash, qubit, "readout_reset")
               if "snr" in r.figures and (duration is None or abs(r.duration - duration) < 1e-9)]
    if not records:
        raise PipelineError(
            "readout_reset.min_snr: no measured Stage I designs for this device in the calibration store"
            + ("" if duration is None else f" with duration {duration:g} ns")
            + "; measure a front with benchmarks/stage1_front.py --store DIR, or drop min_snr")
    eligible = [r for r in records if r.figures["snr"] >= min_snr]
    if not eligible:
        have = ", ".join(f"{r.figures['snr']:.3f}" for r in sorted(records, key=lambda r: r.figures["snr"]))
        raise PipelineError(f"readout_reset.min_snr = {min_snr:g}: no measured design reaches it "
                            f"(measured SNRs: {have})")

    def reset(r):
        f = r.figures["resonator_reset_fidelity"]
        return 0.5 * (f["g"] + f["e"])

    return max(eligible, key=lambda r: (reset(r), r.figures["snr"]))
