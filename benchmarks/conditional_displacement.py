"""Qubit-state-dependent resonator drive through a transmon tone (issue 12's open route).

A flat-top tone of amplitude A_q (rad/ns) at f_d on the transmon line drives the resonator
through g (a_q + a_q^dag)(a_r + a_r^dag) with an amplitude that depends on the transmon
state; a resonator tone at f_d cancels the part common to g and f (calibrated here by two
linear-response runs at 5 x 10). Initial states |g,0> and |f,0> (ideal shelving). Printed:
the pointer states at mid-plateau (frame of f_d), the largest separation, photon numbers,
populations at the end of the 100 ns window, and the white-noise SNR bound
sqrt(2 kappa int |alpha_f - alpha_g|^2 dt) (heterodyne, eta = 1; excess noise and decay of
the shelved state only lower it). Lab frame, no RWA, 5 x 15.

    python benchmarks/conditional_displacement.py 6.0057 1 2 3
"""

from __future__ import annotations

import sys

import numpy as np

from demol_compiler.model.device import load_device
from demol_compiler.pulses.builders import flat_top_tone
from demol_compiler.pulses.tones import pack_pulses
from demol_compiler.simulation import build_model, simulate

WINDOW, START, STOP, RISE = 100.0, 16.0, 88.0, 4.0
OBSERVE = 2.0


def run(model, device, a_q: float, f_d: float, c_r: float, phase_r: float, states):
    tq = [(0.0, WINDOW, flat_top_tone("q0.xy", "CD", a_q, WINDOW, f_d, RISE, start=START, stop=STOP))] if a_q else []
    tr = [(0.0, WINDOW, flat_top_tone("q0.ro", "C", c_r, WINDOW, f_d, RISE, start=START, stop=STOP, phase=phase_r))] if c_r else []
    r = simulate(model, {"transmon": pack_pulses(tq) if tq else None, "resonator": pack_pulses(tr) if tr else None},
                 list(states), WINDOW, progress=False, observe_every=OBSERVE, error_estimate=False)
    f_r = device.qubit("q0").resonator.frequency
    alpha = (r.alpha_re + 1j * r.alpha_im) * np.exp(1j * 2 * np.pi * (f_d - f_r) * r.times)[None, :]
    k = int(np.argmin(abs(r.times - 0.5 * (START + STOP))))
    return alpha, r, k


def cancel_tone(device, a_q: float, f_d: float, levels=(5, 10)):
    """(amplitude, phase) of the resonator tone that cancels the g/f-averaged pointer at mid-plateau."""
    model = build_model(device, "q0", levels)
    a, _, k = run(model, device, a_q, f_d, 0.0, 0.0, ("g", "f"))
    unit = 0.05
    b, _, _ = run(model, device, 0.0, f_d, unit, 0.0, ("g", "f"))
    z = -a[:, k].mean() / (b[:, k].mean() / unit)  # response to c* = A e^{-i phi}
    return float(abs(z)), float(-np.angle(z))


def main() -> None:
    f_d = float(sys.argv[1])
    device = load_device("paper")
    kappa = device.qubit("q0").resonator.kappa
    model = build_model(device, "q0", (5, 15))
    for a_q in (float(x) for x in sys.argv[2:]):
        c_r, phase_r = cancel_tone(device, a_q, f_d)
        a, r, k = run(model, device, a_q, f_d, c_r, phase_r, ("g", "f"))
        sep = np.abs(a[1] - a[0])
        white = np.sqrt(2.0 * kappa * np.sum(sep[1:] ** 2) * OBSERVE)
        print(f"A_q {a_q} rad/ns, f_d {f_d} GHz, cancel {c_r:.4f} rad/ns at {phase_r:.3f} rad: "
              f"alpha_mid g {a[0, k]:.3f} f {a[1, k]:.3f}; max |dalpha| {sep.max():.3f}; "
              f"n_max g/f {r.photon_number[0].max():.2f}/{r.photon_number[1].max():.2f}; "
              f"end n g/f {r.photon_number[0, -1]:.3f}/{r.photon_number[1, -1]:.3f}; "
              f"end P(g,e,f,3) from g {np.round(r.populations[0, -1, :4], 4).tolist()} "
              f"from f {np.round(r.populations[1, -1, :4], 4).tolist()}; white-noise SNR bound {white:.2f}", flush=True)


if __name__ == "__main__":
    main()
