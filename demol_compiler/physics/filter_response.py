"""The readout line's drive as the resonator sees it through a Purcell filter (numpy only).

A tone Omega(t) = Re[c e^{i w t}] on the filter's X_f gives, in the frame of w and with the
RWA of J X_r X_f, the linear pair

    d alpha_f/dt = -(i D_f + kappa_f/2) alpha_f - i J alpha_r - i c*/2,   D_f = w_f - w,
    d alpha_r/dt = -(i D_r + ...) alpha_r - i J alpha_f.

In steady state (or for envelopes slow against 1/kappa_f) the filter follows, and the
resonator is driven by T c*/2 with the transfer

    T(w) = -J / (D_f - i kappa_f/2),

|T| = 2 J / kappa_f at w = w_f (0.375 on paper_purcell: the line needs 2.7x the amplitude of a
direct drive) and arg T = -pi/2 there. A tone meant to reach the resonator as (A, phi) of a
direct drive is therefore played on the filter as c_f = A e^{i phi} / conj(T) (the resonator
responds to c* = A e^{-i phi}). T = 1 when the readout line drives the resonator (no filter,
or a filter with the line on the resonator). The filter's back-action on the resonator (its
linewidth and a small pull) is `physics.linewidths`. Units: GHz (frequencies), rad/ns.
"""

from __future__ import annotations

import cmath

from ..conventions import TWO_PI

__all__ = ["readout_transfer", "through_filter", "drive_for_photons"]


def readout_transfer(qubit, frequency: float) -> complex:
    """T(w) (module docstring) of a QubitSpec's readout line at `frequency` (GHz): the
    resonator's drive per unit line drive, both as c*/2 in the frame of the tone."""
    filt = qubit.purcell_filter
    if filt is None or qubit.readout_target != "filter":
        return 1.0 + 0.0j
    detuning = filt.omega - TWO_PI * frequency
    return -filt.j / complex(detuning, -0.5 * filt.kappa)


def through_filter(qubit, frequency: float, amplitude: float, phase: float) -> tuple[float, float]:
    """(amplitude, phase) of the readout-line tone at `frequency` (GHz) that drives the
    resonator as a direct tone (amplitude rad/ns, phase rad) would: c_f = c_r / conj(T).
    Unchanged (the same floats) without a filter on the readout line."""
    transfer = readout_transfer(qubit, frequency)
    if transfer == 1.0:
        return amplitude, phase
    c = amplitude * cmath.exp(1j * phase) / transfer.conjugate()
    return abs(c), cmath.phase(c)


def drive_for_photons(qubit, frequency: float, resonator_frequency: float, photons: float) -> float:
    """Amplitude (rad/ns) of a readout-line tone at `frequency` (GHz) that holds `photons` in the
    resonator (dressed frequency `resonator_frequency`, GHz) in steady state. Without a filter on
    the line: 2 sqrt(n) |i D_r + kappa_r/2| (the driven damped cavity). Through a filter, the
    exact steady state of the linear pair (module docstring, with the resonator's own loss
    kappa_r): |alpha_r| = (|c|/2) / |(i D_f + kappa_f/2)(i D_r + kappa_r/2)/J + J|. The filter's
    back-action sets the steady state, not the dressed linewidth of `physics.linewidths`, which
    governs the ring-down (on paper_purcell: 4 J^2/kappa_f = 8.4 MHz against 10.0 MHz)."""
    w = TWO_PI * frequency
    resonator = complex(0.5 * qubit.resonator.kappa, TWO_PI * (resonator_frequency - frequency))
    filt = qubit.purcell_filter
    if filt is None or qubit.readout_target != "filter":
        return 2.0 * photons ** 0.5 * abs(resonator)
    pair = complex(0.5 * filt.kappa, filt.omega - w) * resonator / filt.j + filt.j
    return 2.0 * photons ** 0.5 * abs(pair)
